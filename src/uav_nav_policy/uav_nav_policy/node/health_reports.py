"""A policy node's navigation status on ``/diagnostics`` every ``period_s`` wall seconds (ROS
adapter over the pure ``NavigationHealth``); a container staggers its hosted nodes' first reports
over the period instead of sending them all at once."""

from __future__ import annotations

from typing import Callable

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from uav_msgs_py import outgoing, qos, topics
from uav_msgs_py.outcomes import Outcome
from uav_nav_policy.node.health import NavigationHealth


class HealthReports:
    """The /diagnostics reports of one policy node (namespace ``ns``)."""

    def __init__(self, node: Node, ns: str, health: NavigationHealth, period_s: float,
                 status: Callable[[], tuple[float, Outcome, str, bool]]):
        """``status()``: (node time, own outcome, variant, SINR from the prediction) now."""
        self.node, self.ns, self.health, self.period_s, self.status = node, ns, health, period_s, status
        self.publisher = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.COMMAND)

    def start(self, delay_s: float = 0.0) -> None:
        """Report every period, the first in ``delay_s``."""
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        if delay_s <= 0.0:
            self.node.create_timer(self.period_s, self.publish, clock=wall)
            return

        def begin() -> None:
            self.node.destroy_timer(once)
            self.publish()
            self.node.create_timer(self.period_s, self.publish, clock=wall)

        once = self.node.create_timer(delay_s, begin, clock=wall)

    def publish(self) -> None:
        """This UAV's navigation status (link, outcome, peers, decision latency)."""
        now_s, outcome, variant, predicted = self.status()
        report = self.health.report(now_s, outcome, variant, predicted)
        self.publisher.publish(outgoing.to_bytes(outgoing.diagnostics(
            now_s, f"{self.ns}/navigation", self.ns, report.level, report.message, report.values)))
