"""One UAV's navigation health for ``/diagnostics`` (pure: no rclpy): link, outcome, peers, latency.

The policy node feeds it each decision's latency (own odometry in -> command out, wall time) and
asks once a second for a report: a diagnostic level (OK / WARN / ERROR / STALE), a one-line
message and key-value pairs, which the node packs into a standard DiagnosticStatus.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from uav_cellular_model.levels import SinrLevels
from uav_msgs_py.outcomes import Outcome
from uav_nav_policy.node.fleet_view import FleetView

OK, WARN, ERROR, STALE = 0, 1, 2, 3  # diagnostic_msgs/DiagnosticStatus levels
LATENCY_WINDOW = 100
"""Decisions the latency figures are taken over (10 s at 10 Hz)."""
OWN_STALE_S = 2.0
"""Own odometry older than this (node clock) makes the report STALE."""


@dataclass(frozen=True)
class HealthReport:
    level: int
    message: str
    values: dict[str, str]


class NavigationHealth:
    """Collects decision latencies and turns the fleet view into a periodic health report."""

    def __init__(self, view: FleetView):
        self.view = view
        self.levels = SinrLevels.from_radio(view.scenario.radio)
        self.latencies_s: deque[float] = deque(maxlen=LATENCY_WINDOW)
        self.decisions = 0

    def decided(self, latency_s: float) -> None:
        self.latencies_s.append(latency_s)
        self.decisions += 1

    def link(self) -> tuple[int, str, float]:
        """(level, name, SINR dB) of the latest measured SINR (name ``unknown`` before any)."""
        if self.view.sinr is None:
            return WARN, "unknown", math.nan
        sinr_db = self.view.sinr[1]
        threshold_db, marginal_db = self.levels.edges_db[:2]
        if sinr_db < threshold_db:
            return ERROR, "disconnected", sinr_db
        return (WARN, "marginal", sinr_db) if sinr_db < marginal_db else (OK, "connected", sinr_db)

    def report(self, now_s: float, outcome: Outcome, variant: str, sinr_predicted: bool) -> HealthReport:
        """The health at node time ``now_s``; ``outcome`` from /world/outcomes (FLYING if none)."""
        view, problems, level = self.view, [], OK
        link_level, link_name, sinr_db = self.link()
        flying = outcome is Outcome.FLYING
        if flying:
            level = max(level, link_level)
            if link_level != OK:
                problems.append(f"link {link_name}")
        else:
            level = max(level, {Outcome.SUCCESS: OK, Outcome.STUCK: WARN}.get(outcome, ERROR))
        own_age = math.inf if view.own is None else now_s - view.own.stamp_s
        if flying and own_age > OWN_STALE_S:
            level, problems = STALE, problems + ["no recent own odometry"]
        tracked = len(view.observed_peers(view.own.stamp_s)) if view.own is not None else 0
        silent = len(view.silent - view.departed)
        if silent:
            level = max(level, WARN)
            problems.append(f"{silent} peer(s) silent")
        if sinr_predicted and flying:
            problems.append("SINR from prediction")
        lat = np.array(self.latencies_s) * 1e3
        values = {"outcome": outcome.label, "variant": variant, "link": link_name, "sinr_db": f"{sinr_db:.2f}",
                  "sinr_source": "predicted" if sinr_predicted else "measured",
                  "peers_known": str(len(view.known - view.departed)), "peers_tracked": str(tracked),
                  "peers_silent": str(silent), "own_odometry_age_s": f"{own_age:.2f}",
                  "decisions": str(self.decisions),
                  "decision_latency_p50_ms": f"{np.percentile(lat, 50):.2f}" if lat.size else "nan",
                  "decision_latency_max_ms": f"{lat.max():.2f}" if lat.size else "nan"}
        message = outcome.label + (": " + ", ".join(problems) if problems else "")
        return HealthReport(level, message, values)
