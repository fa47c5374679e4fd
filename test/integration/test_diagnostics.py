"""Per-UAV navigation status on ``/diagnostics``: the pure health report, and a 3-UAV run over DDS."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from uav_msgs_py.outcomes import Outcome
from uav_msgs_py.scenario import load_scenario
from uav_msgs_py.odometry import OdomState
from uav_nav_policy.node.fleet_view import FleetView
from uav_nav_policy.node.health import ERROR, OK, STALE, WARN, NavigationHealth

KEYS = {"outcome", "variant", "link", "sinr_db", "sinr_source", "peers_known", "peers_tracked",
        "peers_silent", "own_odometry_age_s", "decisions", "decision_latency_p50_ms",
        "decision_latency_max_ms"}


def _view() -> FleetView:
    view = FleetView(0, load_scenario("paper"), 50.0)
    view.set_own(OdomState(10.0, np.array([100.0, 100.0]), np.zeros(2), 0.0))
    return view


def test_health_levels_follow_link_outcome_and_staleness():
    view = _view()
    health = NavigationHealth(view)
    threshold_db, marginal_db = health.levels.edges_db[:2]
    view.set_sinr(10.0, marginal_db + 3.0)
    health.decided(0.002)
    report = health.report(10.1, Outcome.FLYING, "orca", sinr_predicted=False)
    assert report.level == OK and set(report.values) == KEYS
    assert report.values["decision_latency_p50_ms"] == "2.00" and report.values["decisions"] == "1"
    view.set_sinr(10.0, (threshold_db + marginal_db) / 2)
    assert health.report(10.1, Outcome.FLYING, "orca", False).level == WARN
    view.set_sinr(10.0, threshold_db - 1.0)
    assert health.report(10.1, Outcome.FLYING, "orca", False).level == ERROR
    assert health.report(10.1, Outcome.SUCCESS, "orca", False).level == OK   # the link no longer matters
    assert health.report(10.1, Outcome.COLLISION, "orca", False).level == ERROR
    stale = health.report(10.0 + 5.0, Outcome.FLYING, "orca", False)
    assert stale.level == STALE and "no recent own odometry" in stale.message


def test_silent_peers_and_predicted_sinr_are_reported():
    view = _view()
    view.add_known(1)
    view.give_up({1})
    view.set_sinr(10.0, 20.0)
    report = NavigationHealth(view).report(10.0, Outcome.FLYING, "rltcw-sp", sinr_predicted=True)
    assert report.level == WARN and "1 peer(s) silent" in report.message
    assert report.values["sinr_source"] == "predicted" and report.values["peers_known"] == "1"


def test_every_uav_reports_on_diagnostics_once_a_second(tmp_path):
    pytest.importorskip("rclpy")
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from ros_support import Domain, stop
    from uav_msgs_py import qos, topics

    domain = Domain()
    procs = []
    context = rclpy.Context()
    try:
        procs.append(domain.node("uav_sim_world", "sim_world_node", [
            "-p", "uavs:=3", "-p", "rate_hz:=5.0", "-p", "step_mode:=realtime", "-p", "case:=circle",
            "-p", "expect_subscribers:=1", "-p", "disconnection_ends_flight:=false",
            "-p", "exit_when_done:=false"], tmp_path / "sim.log"))
        procs.append(domain.node("uav_nav_policy", "policy_container", [
            "-p", "uavs:=[0, 1, 2]", "-p", "use_sim_time:=true", "-p", "variant:=orca"],
            tmp_path / "policy.log"))
        rclpy.init(context=context, domain_id=domain.id)
        node = rclpy.create_node("diagnostics_listener", context=context)
        seen: dict[str, list[tuple[float, object]]] = {}

        def on_diagnostics(msg: DiagnosticArray) -> None:
            for status in msg.status:
                seen.setdefault(status.hardware_id, []).append((time.monotonic(), status))

        node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, on_diagnostics, qos.COMMAND)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not all(len(seen.get(f"uav{i}", [])) >= 4 for i in range(3)):
            executor.spin_once(timeout_sec=0.1)
        assert sorted(seen) == ["uav0", "uav1", "uav2"], (sorted(seen), (tmp_path / "policy.log").read_text()[-2000:])
        for ns, reports in seen.items():
            assert len(reports) >= 4, (ns, len(reports))
            gaps = np.diff([t for t, _ in reports])
            assert 0.5 <= float(np.median(gaps)) <= 1.5, gaps
            last = reports[-1][1]
            values = {kv.key: kv.value for kv in last.values}
            assert last.name == f"{ns}/navigation" and set(values) == KEYS
            assert values["variant"] == "orca" and int(values["decisions"]) > 0
            assert math.isfinite(float(values["decision_latency_p50_ms"]))
            assert values["peers_known"] == "2"
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        for proc in procs:
            stop(proc)
        domain.close()
