"""Lost and late messages and dying nodes: the policy's core logic, and real processes over DDS.

- core (FleetView, the node's filterpy velocity filter): a neighbour silent for 1-5 s stops being
  observed and waited for, and is observed again when it reports; its velocity track continues
  across gaps up to the filter timeout (2 s) and restarts after longer ones; duplicated,
  reordered and one-step-early peer odometry change nothing / are extrapolated;
- a real policy node fed by this test over DDS: a fake peer ``/uav9/odom`` that goes silent for
  3 s and resumes (every own step still answered; the silence and the re-acquisition show on
  /diagnostics), and stale, duplicated and far-future own odometry (a hold, the same command,
  a hold);
- a realtime flight whose cellular node is stalled (SIGSTOP) and then killed (SIGKILL): the
  flight completes and each policy says once per outage that it flies on its SINR prediction,
  and that measurements are back after the stall;
- a realtime flight whose simulator is killed: every policy stops commanding and says so once.
"""

from __future__ import annotations

import os
import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from uav_msgs_py.scenario import load_scenario
from uav_msgs_py.odometry import OdomState
from uav_nav_policy.node.fleet_view import FleetView
from uav_nav_policy.policies.velocity_filter import FilterConfig, NeighbourTracker

DT = 0.5
PEER = 9


# --- core ----------------------------------------------------------------------------------

def _view() -> FleetView:
    view = FleetView(0, load_scenario("paper"), 100.0, neighbour_timeout_s=0.25, peer_timeout_s=1.0)
    view.goal = np.array([390.0, 100.0])
    return view


def _peer(t: float) -> OdomState:
    return OdomState(t, np.array([130.0 + 2.0 * t, 100.0]), np.array([2.0, 0.0]), 0.0)


@pytest.mark.parametrize("gap_s", [1.0, 2.0, 3.0, 4.0, 5.0])
def test_a_silent_neighbour_times_out_and_is_reacquired(gap_s):
    view, tracker = _view(), NeighbourTracker(FilterConfig())
    t = 0.0
    for t in np.arange(0.0, 2.0 + 1e-9, DT):           # the peer reports every step
        view.set_own(OdomState(t, np.array([100.0, 100.0]), np.zeros(2), 0.0))
        view.set_peer(PEER, _peer(t))
        assert [j for j, _ in view.observed_peers(t)] == [PEER]
        tracker.update(PEER, _peer(t).position, _peer(t).velocity, t)
    last, given_up = t, False
    for t in np.arange(last + DT, last + gap_s + 1e-9, DT):  # silent: not observed, waited once
        view.set_own(OdomState(t, np.array([100.0, 100.0]), np.zeros(2), 0.0))
        assert view.observed_peers(t) == []
        waited = PEER in view.waiting_for(t)
        assert waited == (not given_up and t - last <= view.peer_timeout_s + 1e-9)
        if waited:
            view.give_up({PEER})                      # the node's deadline passes
            given_up = True
    resumed = last + gap_s + DT
    view.set_own(OdomState(resumed, np.array([100.0, 100.0]), np.zeros(2), 0.0))
    new = OdomState(resumed, _peer(resumed).position, np.array([5.0, 0.0]), 0.0)  # it sped up
    view.set_peer(PEER, new)
    assert [j for j, _ in view.observed_peers(resumed)] == [PEER]
    assert PEER not in view.silent
    velocity = tracker.update(PEER, new.position, new.velocity, resumed)
    if resumed - last > FilterConfig().timeout_s:     # the track timed out: restarted from the fix
        np.testing.assert_array_equal(velocity, [5.0, 0.0])
    else:                                             # the track went on: filtered, not the fix
        assert 2.0 < velocity[0] < 5.0
    tracker.prune(resumed + FilterConfig().timeout_s + DT)
    assert tracker.tracks == {}


def test_duplicated_reordered_and_early_peer_odometry():
    view = _view()
    view.set_own(OdomState(5.0, np.array([100.0, 100.0]), np.zeros(2), 0.0))
    view.set_peer(PEER, _peer(5.0))
    once = view.observation()
    view.set_peer(PEER, _peer(5.0))                    # duplicated: the same observation
    np.testing.assert_array_equal(view.observation().neighbour_position, once.neighbour_position)
    view.set_peer(PEER, _peer(4.0))                    # reordered: the older one is not kept
    assert view.peers[PEER].stamp_s == 5.0
    view.set_own(OdomState(4.5, np.array([100.0, 100.0]), np.zeros(2), 0.0))  # the peer a step early
    obs = view.observation()
    assert obs.neighbour_mask[0, 0, 0]
    np.testing.assert_allclose(obs.neighbour_position[0, 0, 0], _peer(4.5).position)  # extrapolated back
    view.set_own(OdomState(3.5, np.array([100.0, 100.0]), np.zeros(2), 0.0))  # three steps early: not seen
    assert view.observed_peers(3.5) == []


# --- over DDS ------------------------------------------------------------------------------

class RosNode:
    """An rclpy node in its own context on the test's domain, with an executor to spin it."""

    def __init__(self, domain_id: int, name: str):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def _commands(node: RosNode, uavs) -> dict[int, list[tuple[float, float, float, float]]]:
    """(wall time, stamp, vx, vy) of every command each UAV's policy publishes."""
    from geometry_msgs.msg import TwistStamped

    from uav_msgs_py import incoming, qos

    got: dict[int, list] = {j: [] for j in uavs}
    for j in uavs:
        node.node.create_subscription(
            TwistStamped, f"/uav{j}/cmd_vel",
            lambda m, j=j: got[j].append((time.monotonic(), incoming.from_stamp(m.header.stamp),
                                          m.twist.linear.x, m.twist.linear.y)), qos.COMMAND)
    return got


def test_policy_node_over_dds_silent_peer_and_stale_own_odometry(tmp_path):
    pytest.importorskip("rclpy")
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock

    from ros_support import Domain, stop
    from uav_msgs_py import outgoing, qos

    domain = Domain()
    log = tmp_path / "uav0.log"
    proc = domain.node("uav_nav_policy", "policy_node", [
        "-r", "__ns:=/uav0", "-p", "use_sim_time:=true", "-p", "variant:=rltcw-sp",
        "-p", "diagnostics_period:=0.2"], log)
    sim = RosNode(domain.id, "fake_sim")
    try:
        pub = {"clock": sim.node.create_publisher(Clock, "/clock", qos.CLOCK_PUB),
               "own": sim.node.create_publisher(Odometry, "/uav0/odom", qos.SENSOR_PUB),
               "peer": sim.node.create_publisher(Odometry, f"/uav{PEER}/odom", qos.SENSOR_PUB),
               "goal": sim.node.create_publisher(PoseStamped, "/uav0/goal", qos.LATCHED)}
        commands = _commands(sim, [0])[0]
        health: list[tuple[float, dict[str, str]]] = []
        sim.node.create_subscription(
            DiagnosticArray, "/diagnostics",
            lambda m: health.append((time.monotonic(), {kv.key: kv.value for kv in m.status[0].values}))
            if m.status and m.status[0].hardware_id == "uav0" else None, qos.COMMAND)
        pub["goal"].publish(outgoing.goal_msg(0.0, (390.0, 100.0), 50.0))

        def own(t: float, x: float | None = None):
            return outgoing.to_msg(outgoing.odometry("uav0", t, (100.0 + 2.0 * t if x is None else x, 100.0),
                                            50.0, 0.0, (2.0, 0.0)))

        def step(k: int, peer: bool) -> float:
            t = k * DT
            pub["clock"].publish(outgoing.clock_msg(t))
            sim.spin(0.02)
            if peer:
                pub["peer"].publish(outgoing.to_msg(outgoing.odometry(f"uav{PEER}", t, (130.0 + 2.0 * t, 100.0),
                                                             50.0, 0.0, (2.0, 0.0))))
            pub["own"].publish(own(t))
            sim.spin(0.23)
            return t

        deadline = time.monotonic() + 60            # the node is up and has found the peer
        while time.monotonic() < deadline and not (commands and health and
                                                   health[-1][1]["peers_known"] == "1"):
            step(0, True)
        assert commands, f"the policy node never answered: {log.read_text()[-3000:]}"
        phases: dict[str, tuple[float, float]] = {}
        stamps: list[float] = []
        for name, count, peer in (("before", 8, True), ("silent", 12, False), ("after", 10, True)):
            start = time.monotonic()
            for _ in range(count):
                stamps.append(step(len(stamps) + 1, peer))
            phases[name] = (start, time.monotonic())
        sim.spin(0.3)
        answered = {c[1] for c in commands}
        assert set(stamps) <= answered, sorted(set(stamps) - answered)  # no own step left unanswered

        def tracked(phase: str, settle_s: float = 0.6) -> set[str]:
            start, end = phases[phase]
            return {h["peers_tracked"] for w, h in health if start + settle_s <= w <= end}

        assert tracked("before") == {"1"}
        assert tracked("silent") == {"0"}                   # timed out ...
        assert tracked("after") == {"1"}                    # ... and re-acquired
        start, end = phases["silent"]
        assert {h["peers_silent"] for w, h in health if start + 1.0 <= w <= end} == {"1"}

        # the own odometry: a repeated stamp gets the same command, stale or far-future ones a hold
        t = stamps[-1]
        last = [c for c in commands if c[1] == t][-1]
        before = len(commands)
        pub["own"].publish(own(t))
        sim.spin(0.4)
        assert [c[1:] for c in commands[before:]] == [last[1:]]
        for stamp in (t - 5.0, t + 50.0):
            before = len(commands)
            pub["own"].publish(own(stamp))
            sim.spin(0.4)
            assert [c[1:] for c in commands[before:]] == [(t, 0.0, 0.0)], (stamp, commands[before:])
    finally:
        sim.close()
        code = stop(proc)
        domain.close()
    text = log.read_text()
    assert "without data from uav9" in text                 # the deadline, logged throttled
    assert text.count("without data from uav9") <= 3
    assert "is 5.000 s old" in text                          # the future one: the same key, throttled
    assert re.search(r"throttled reports at exit: .*uav0/odom 2\b", text)   # both counted
    assert "Traceback" not in text and code == 0, text[-3000:]


def _flight(domain, tmp_path: Path, cellular: bool, policy: str = "rltcw-sp") -> dict:
    """A realtime 2-UAV flight of real processes (sim at 4 Hz), started, not yet waited for."""
    seed = "2000006"
    sim_args = ["-p", "uavs:=2", "-p", "case:=swap", "-p", f"seed:={seed}", "-p", "rate_hz:=4.0",
                "-p", f"expect_subscribers:={3 if cellular else 2}", "-p", f"record:={tmp_path / 'record.json'}"]
    procs = {"sim": domain.node("uav_sim_world", "sim_world_node", sim_args, tmp_path / "sim.log")}
    if cellular:
        procs["cellular"] = domain.node("uav_cellular_model", "cellular_node",
                                        ["-p", "use_sim_time:=true", "-p", f"seed:={seed}"],
                                        tmp_path / "cellular.log")
    for j in range(2):
        procs[f"uav{j}"] = domain.node("uav_nav_policy", "policy_node", [
            "-r", f"__ns:=/uav{j}", "-p", "use_sim_time:=true", "-p", f"variant:={policy}"],
            tmp_path / f"uav{j}.log")
    return procs


def _wait_for_clock(node: RosNode, minimum_s: float, timeout_s: float = 60.0) -> list[float]:
    from rosgraph_msgs.msg import Clock

    from uav_msgs_py import incoming, qos

    clock = [0.0]
    node.node.create_subscription(Clock, "/clock", lambda m: clock.__setitem__(0, incoming.from_stamp(m.clock)),
                                  qos.SENSOR_SUB)
    deadline = time.monotonic() + timeout_s
    while clock[0] < minimum_s and time.monotonic() < deadline:
        node.spin(0.1)
    assert clock[0] >= minimum_s, "the flight never started"
    return clock


FALLBACK = "falling back to the SINR prediction"
BACK = "are back"


def test_cellular_node_stalls_then_dies_and_the_flight_completes(tmp_path):
    pytest.importorskip("rclpy")
    from ros_support import Domain, stop

    domain = Domain()
    procs = _flight(domain, tmp_path, cellular=True)
    watcher = RosNode(domain.id, "watcher")
    marks: dict[str, dict[str, int]] = {}

    def mark(name: str) -> None:
        marks[name] = {j: len((tmp_path / f"{j}.log").read_text()) for j in ("uav0", "uav1")}

    def measured() -> bool:  # every policy flies on measured SINR (a start-up fallback is over)
        texts = [(tmp_path / f"{j}.log").read_text() for j in ("uav0", "uav1")]
        return all(t.count(BACK) == t.count(FALLBACK) and "variant" in t for t in texts)

    try:
        _wait_for_clock(watcher, 2.0)
        deadline = time.monotonic() + 20
        while not measured() and time.monotonic() < deadline:
            watcher.spin(0.1)
        assert measured(), "the policies never got measured SINR"
        cellular = procs["cellular"]
        mark("stall")
        os.killpg(cellular.pid, signal.SIGSTOP)
        watcher.spin(3.0)
        os.killpg(cellular.pid, signal.SIGCONT)
        watcher.spin(2.0)
        mark("kill")
        os.killpg(cellular.pid, signal.SIGKILL)
        cellular.wait(10)
        sim_rc = procs["sim"].wait(120)
    finally:
        watcher.close()
        codes = {name: stop(p) for name, p in procs.items()}
        domain.close()
    import json

    record = json.loads((tmp_path / "record.json").read_text())
    assert sim_rc == 0 and "flying" not in record["outcomes"], record["outcomes"]
    assert "collision" not in record["outcomes"], record["outcomes"]
    for j in ("uav0", "uav1"):
        text = (tmp_path / f"{j}.log").read_text()
        stall = text[marks["stall"][j]:marks["kill"][j]]
        after_kill = text[marks["kill"][j]:]
        assert stall.count(FALLBACK) == 1 and stall.count(BACK) == 1, stall[-3000:]  # once, then back
        assert after_kill.count(FALLBACK) == 1 and after_kill.count(BACK) == 0, after_kill[-3000:]
        assert "Traceback" not in text
        assert codes[j] == 0
    assert codes["cellular"] == -signal.SIGKILL


def test_simulator_dies_and_every_policy_stops_commanding_and_says_so(tmp_path):
    pytest.importorskip("rclpy")
    from ros_support import Domain, stop

    domain = Domain()
    procs = _flight(domain, tmp_path, cellular=False, policy="orca")
    watcher = RosNode(domain.id, "watcher")
    try:
        commands = _commands(watcher, [0, 1])
        _wait_for_clock(watcher, 2.0)
        deadline = time.monotonic() + 20             # both policies are heard commanding
        while not all(commands.values()) and time.monotonic() < deadline:
            watcher.spin(0.1)
        os.killpg(procs["sim"].pid, signal.SIGKILL)
        killed = time.monotonic()
        procs["sim"].wait(10)
        watcher.spin(4.0)                                   # odom_timeout 2 s, checked every 0.5 s
        alive = {j: procs[f"uav{j}"].poll() is None for j in (0, 1)}
    finally:
        watcher.close()
        codes = {name: stop(p) for name, p in procs.items()}
        domain.close()
    for j in (0, 1):
        assert alive[j]
        assert commands[j] and commands[j][0][0] < killed
        assert all(wall <= killed + 0.5 for wall, *_ in commands[j]), "commanding after the simulator died"
        text = (tmp_path / f"uav{j}.log").read_text()
        assert text.count(f"no odometry on /uav{j}/odom") == 1, text[-3000:]
        assert "Traceback" not in text and codes[f"uav{j}"] == 0
