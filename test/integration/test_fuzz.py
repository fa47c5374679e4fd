"""Fuzz every subscribed topic of every node in a live realtime flight, over real DDS.

A seeded slice of ``scripts/fuzz_nodes.py`` (the full 10,000 messages per topic: docs/reliability.md):
1,000 generated messages on each of the 11 topics the nodes subscribe to, mixed into a 2-UAV
flight of real processes (simulator, cellular node, a policy node, a policy container). No node
may crash or print a traceback, the flight must finish without a collision while commands keep
coming, every node must have refused input on each of its topics, and the refusals must be
logged throttled: a bounded number of lines, not one per message. The same fuzz goes into a flight
of the MAVLink backend (emulated vehicles), for the nodes only it runs: the referee and the bridges.
The fuzzer is not a UAV's commander, so the simulator and the bridges refuse its ``cmd_vel`` at
the command gate (``cmd0-refused``, ``cmd_vel-refused``).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytest.importorskip("rclpy")

from ros_support import ROOT  # noqa: E402

PER_TOPIC = 1000
SUBSCRIBED = {  # throttle keys each node reports its refusals under, one per topic it reads
    "sim": {"cmd0", "cmd1"},
    "cellular": {"odom0", "odom1", "origin0"},
    "uav0": {"uav0/odom", "uav1/odom", "goal", "sinr", "gbs", "outcomes", "origin0"},
    "uav1": {"uav0/odom", "uav1/odom", "sinr", "gbs", "outcomes"},
}
USE_SIM_TIME = ("cellular", "uav0", "uav1")  # their time sources read /clock


def run_fuzz(run_dir, *options: str) -> dict:
    """``scripts/fuzz_nodes.py`` as a user runs it, seeded; its findings (``--json``)."""
    out = run_dir / "findings.json"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "fuzz_nodes.py"), "--per-topic", str(PER_TOPIC),
                    "--seed", "0", "--duration", "8", "--policy", "rltcw-sp", "--run-dir", str(run_dir),
                    "--json", str(out), *options], capture_output=True, timeout=600, cwd=ROOT)
    assert out.is_file(), f"fuzz_nodes.py wrote no findings; see {run_dir}"
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def findings(tmp_path_factory):
    return run_fuzz(tmp_path_factory.mktemp("fuzz"), "--rate-hz", "4")


def test_no_node_crashes_or_prints_a_traceback(findings):
    assert findings["tracebacks"] == {name: 0 for name in SUBSCRIBED}, findings
    assert all(findings["alive_after_fuzz"].values()), findings["alive_after_fuzz"]
    assert findings["exit_codes"] == {name: 0 for name in ("sim", "uav0", "uav1", "cellular")}


def test_every_topic_got_its_share_of_every_kind(findings):
    assert findings["sent_total"] == {topic: PER_TOPIC for topic in findings["topics"]}
    for topic, kinds in findings["sent"].items():
        assert len(kinds) >= 2 and min(kinds.values()) >= 10, (topic, kinds)


def test_the_flight_goes_on_and_ends_without_collision(findings):
    outcomes = findings["outcomes"]
    assert outcomes and "flying" not in outcomes and "collision" not in outcomes, outcomes
    # the simulator had a fresh command (a decision or a hold) for most steps of each UAV
    assert max(findings["held_steps"]) <= findings["steps"] / 2, (findings["held_steps"], findings["steps"])


def assert_refused_and_throttled(findings: dict, subscribed: dict[str, set[str]],
                                 use_sim_time: tuple[str, ...]) -> None:
    """Each node refused input under each of its keys, and logged it throttled."""
    reports, lines = findings["reports_at_exit"], findings["refusal_log_lines"]
    for name, keys in subscribed.items():
        # a key, or a key with its kind of refusal (the command gate's ``cmd0-refused``)
        assert all(any(k.split("-")[0] == key for k in reports[name]) for key in keys), (name, reports[name])
        # stale, reordered and duplicated copies are dropped unreported, best effort drops some
        refused = sum(n for k, n in reports[name].items() if k.split("-")[0] in keys)
        assert refused >= 0.25 * PER_TOPIC * len(keys), (name, reports[name])
        # at most one line per key per 5 s period, plus the /clock guard's: bounded, not thousands
        bound = (len(reports[name]) + 1) * (findings["total_wall_s"] / 5 + 2)
        assert lines[name] <= bound and lines[name] * 20 < refused, (name, lines[name], refused)
    for name in use_sim_time:  # the guarded time source refused the /clock it cannot represent
        assert 1 <= findings["clock_guard_lines"][name] <= findings["total_wall_s"] / 5 + 2


def test_each_node_refuses_input_on_each_topic_and_logs_it_throttled(findings):
    assert_refused_and_throttled(findings, SUBSCRIBED, USE_SIM_TIME)


MAVLINK_SUBSCRIBED = {  # the nodes only the MAVLink backend runs, and their keys
    "referee_node": {"odom0", "odom1", "origin0", "sinr0", "sinr1"},
    "bridge_uav0": {"cmd_vel"},
    "bridge_uav1": {"cmd_vel"},
}


@pytest.fixture(scope="module")
def mavlink_findings(tmp_path_factory):
    return run_fuzz(tmp_path_factory.mktemp("fuzz_mavlink"), "--backend", "mavlink")


def test_the_referee_and_the_mavlink_bridges_survive_the_fuzz_and_the_flight_ends(mavlink_findings):
    """Before: an odometry or SINR stamped far ahead made the referee judge every step at once on
    its extrapolation (both UAVs judged 'stuck', at 51 and 63 s of flight time, 8 s of wall time
    after the start); each garbled frame id made a new throttle key, and so a log line, in a
    bridge."""
    found = mavlink_findings
    assert not any(found["tracebacks"].values()), found["tracebacks"]
    assert found["exit_codes"] == {"uav-launch": 0}, found
    assert found["sent_total"] == {topic: PER_TOPIC for topic in found["topics"]}
    outcomes = found["outcomes"]
    assert outcomes and "flying" not in outcomes and "collision" not in outcomes, outcomes
    # the bridges run use_sim_time on the referee's /clock
    assert_refused_and_throttled(found, MAVLINK_SUBSCRIBED, ("bridge_uav0", "bridge_uav1"))
