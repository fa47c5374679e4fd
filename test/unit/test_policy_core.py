"""The policy node's decision loop without ROS (``PolicyCore`` driven through a recording port):
it decides once every peer that counts has reported, or at the deadline without the silent ones;
repeats the answer for a re-sent stamp; holds on bad odometry; waits for a goal; stops for its
own outcome; forgets a mission on a new goal or a restarted clock; and reports lost odometry."""

from __future__ import annotations

import numpy as np
import pytest

from uav_msgs_py.node_main import ScanBackoff
from uav_msgs_py.odometry import OdomState
from uav_msgs_py.outcomes import Outcome, OutcomeRow
from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.node.decider import Decider
from uav_nav_policy.node.decision_inputs import Refused
from uav_nav_policy.node.policy_core import PolicyCore
from uav_nav_policy.node.policy_params import PolicyParams


class Port:
    """A node's side of the core, recorded: commands sent, log lines by severity, the deadline."""

    def __init__(self):
        self.now = 0.0
        self.sent: list[tuple[float, tuple[float, float]]] = []
        self.resent: list[bytes] = []
        self.lines: dict[str, list[str]] = {"info": [], "warning": [], "error": [], "report": []}
        self.deadline = False

    def now_s(self) -> float:
        return self.now

    def send(self, stamp_s, velocity) -> bytes:
        self.sent.append((stamp_s, tuple(float(v) for v in velocity)))
        return repr(self.sent[-1]).encode()

    def resend(self, command: bytes) -> None:
        self.resent.append(command)

    def arm_deadline(self) -> None:
        self.deadline = True

    def disarm_deadline(self) -> None:
        self.deadline = False

    def info(self, text):
        self.lines["info"].append(text)

    def warning(self, text):
        self.lines["warning"].append(text)

    def error(self, text):
        self.lines["error"].append(text)

    def report(self, key, text):
        self.lines["report"].append(text)


class Wall:
    def __init__(self):
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def rig():
    """UAV 0 of a 2-UAV paper world, with its peer UAV 1 known and a goal; flown by ORCA."""
    sc = load_scenario("paper")
    params = PolicyParams(sc, "orca", "", 2, "", sc.uav.sensing_range_m, False, 0.25, 1.0, 1.0, 0.05,
                          False, 1.0, 5.0, ScanBackoff(0.5, 0.5), 1.0, 2.0, 1, "numpy")
    port, wall = Port(), Wall()
    core = PolicyCore(0, params, Decider("orca", None, sc, ""), port, wall=wall)
    core.view.add_known(1)
    core.on_goal(np.array([300.0, 150.0]))
    return core, port, wall


def state(t: float, x: float, y: float, vx: float = 0.0) -> OdomState:
    return OdomState(t, np.array([x, y]), np.array([vx, 0.0]), 0.0)


def test_decides_once_the_peer_reports_and_repeats_the_answer_for_a_resent_stamp(rig):
    core, port, _ = rig
    core.on_own_state(state(1.0, 100.0, 150.0))
    assert port.sent == [] and port.deadline, "waits for uav1, deadline armed"
    core.on_peer_state(1, state(1.0, 150.0, 150.0))
    assert [s for s, _ in port.sent] == [1.0] and not port.deadline
    assert np.hypot(*port.sent[0][1]) > 0.0
    core.on_own_state(state(1.0, 100.0, 150.0))  # the lockstep simulator re-sends the step
    assert port.resent == [repr(port.sent[0]).encode()] and len(port.sent) == 1
    assert not core.owes(1.0) and core.owes(1.5)
    assert any("first decided command" in line for line in port.lines["info"])


def test_the_deadline_decides_without_a_silent_peer_and_says_so(rig):
    core, port, _ = rig
    core.on_own_state(state(1.0, 100.0, 150.0))
    core.on_deadline()
    assert [s for s, _ in port.sent] == [1.0]
    assert port.lines["report"] == ["decided at t = 1.00 s without data from uav1"]


def test_bad_odometry_holds_and_an_unknown_origin_only_skips(rig):
    core, port, _ = rig
    port.now = 3.0
    core.on_own_state(Refused.NO_ORIGIN)
    assert port.sent == []
    core.on_own_state(Refused.BAD)
    assert port.sent == [(3.0, (0.0, 0.0))]


def test_no_decision_without_a_goal(rig):
    core, port, _ = rig
    core.restart()
    core.view.goal = None
    core.on_own_state(state(1.0, 100.0, 150.0))
    core.on_peer_state(1, state(1.0, 150.0, 150.0))
    assert port.sent == [] and set(port.lines["report"]) == {"no goal on uav0/goal yet: holding"}
    core.on_goal(np.array([300.0, 150.0]))
    assert [s for s, _ in port.sent] == [1.0]


def test_its_own_outcome_ends_the_decisions_and_a_departed_peer_is_not_waited_for(rig):
    core, port, _ = rig
    port.now = 2.0
    core.on_own_state(state(1.0, 100.0, 150.0))
    core.on_outcome_table(1.0, {0: OutcomeRow(0, Outcome.FLYING, float("nan"), 20.0),
                                1: OutcomeRow(1, Outcome.SUCCESS, 0.5, 20.0)})
    assert [s for s, _ in port.sent] == [1.0], "uav1 departed: nothing left to wait for"
    core.on_outcome_table(1.5, {0: OutcomeRow(0, Outcome.SUCCESS, 1.5, 20.0)})
    assert core.own_outcome is Outcome.SUCCESS and not core.owes(2.0)
    core.on_outcome_table(1.2, {0: OutcomeRow(0, Outcome.FLYING, float("nan"), 20.0)})  # reordered
    assert core.own_outcome is Outcome.SUCCESS and "older than the one held" in port.lines["report"][-1]


def test_a_new_goal_or_a_restarted_clock_forgets_the_mission(rig):
    core, port, _ = rig
    core.on_own_state(state(10.0, 100.0, 150.0))
    core.on_deadline()
    core.on_goal(np.array([50.0, 50.0]))
    assert core.sync.last is None and "a new mission" in port.lines["info"][-1]
    core.on_own_state(state(10.5, 100.0, 150.0))
    core.on_deadline()
    port.now = 1.0
    core.on_own_state(state(1.0, 100.0, 150.0))  # far older than the answer, and the clock is too
    assert port.lines["warning"] == ["clock went back from 10.50 s: restarting"]
    assert core.sync.pending == 1.0


def test_lost_odometry_is_reported_once_and_drops_the_pending_decision(rig):
    core, port, wall = rig
    core.on_own_state(state(1.0, 100.0, 150.0))
    wall.t += 2.5
    core.check_odometry()
    core.check_odometry()
    assert len(port.lines["error"]) == 1 and "no odometry on /uav0/odom for 2.5 s" in port.lines["error"][0]
    assert core.sync.pending is None and not core.owes(1.5)
    wall.t += 1.0
    core.on_own_state(state(4.0, 100.0, 150.0))
    assert "is back after" in port.lines["warning"][-1]


def test_the_process_age_is_read_for_first_inputs_only(rig):
    """Reading the process age is a /proc read: done per message it cost a 64-UAV container 120 ms
    a step (issue 22's ROS run); only an input's first arrival before the first command reads it."""
    core, port, _ = rig
    reads = []
    core.process_age = lambda: reads.append(1) or 1.0
    core.on_own_state(state(1.0, 100.0, 150.0))
    core.on_peer_state(1, state(1.0, 150.0, 150.0))   # the first command
    before = len(reads)
    for k in range(1, 49):
        core.on_own_state(state(1.0 + 0.5 * k, 100.0, 150.0))
        core.on_peer_state(1, state(1.0 + 0.5 * k, 150.0, 150.0))
    assert len(port.sent) == 49 and len(reads) == before
