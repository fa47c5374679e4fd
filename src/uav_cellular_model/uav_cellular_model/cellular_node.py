"""``ros2 run uav_cellular_model cellular_node``: the cellular network as a ROS 2 node.

Publishes, latched: ``/gbs`` (``geometry_msgs/PoseArray``, the active GBSs at mast height),
``/gbs/markers`` (``visualization_msgs/MarkerArray``: GBS masts, switched-off GBSs, no-fly zones)
and ``/coverage`` (``nav_msgs/OccupancyGrid`` at the UAV altitude: 0 covered, 100 not). For every
UAV it finds in the ROS graph (topics ``/uav<i>/odom``) it publishes ``/uav<i>/sinr`` for each
odometry message: the SINR measured at that position and stamp (mean of N_m Rayleigh-faded draws,
``RadioModel.measure_uavs``), seeded by the episode ``seed`` and the step ``round(stamp / Δt)``,
which reproduces exactly what the core world measures. The UAVs of one stamp are measured together
(a fifth of the cost of one by one), as soon as every UAV heard at the stamp before (at the first
stamp: every UAV found in the graph) has reported it, or ``batch_timeout`` after the first did. A
re-sent odometry stamp gets the same message again. Bad odometry is logged (throttled) and ignored.
"""

from __future__ import annotations

import sys

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import PoseArray
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from visualization_msgs.msg import Marker, MarkerArray

from uav_interfaces.msg import SinrMeasurement
from uav_msgs_py import frames, incoming, outgoing, params, qos, topics
from uav_msgs_py.node_main import (clock_now_s, declare_executor, declare_scan_backoff,
                                   declare_stamp_window, run_nodes, uav_odometry_topics)
from uav_msgs_py.origins import OdomOrigins
from uav_msgs_py.scenario import Scenario, ScenarioError, load_scenario
from uav_msgs_py.validation import BadMessage, Throttle, check_stamp
from uav_cellular_model.coverage import coverage_map
from uav_cellular_model.levels import SinrLevels
from uav_cellular_model.radio import RadioModel, to_db

SINR_STAMP_EPS = 1e-9


def gbs_markers(scenario: Scenario, t_s: float) -> MarkerArray:
    """GBS masts (blue: active, black: switched off) and no-fly zones (grey) for RViz / Foxglove."""
    out = MarkerArray()
    stamp = outgoing.to_stamp(t_s)
    mast = scenario.radio.gbs_height_m

    def marker(ns: str, mid: int, x: float, y: float, height: float, diameter: float,
               rgba: tuple[float, float, float, float]) -> Marker:
        m = Marker()
        m.header.stamp, m.header.frame_id = stamp, frames.MAP_FRAME
        m.ns, m.id, m.type, m.action = ns, mid, Marker.CYLINDER, Marker.ADD
        m.pose.position.x, m.pose.position.y, m.pose.position.z = float(x), float(y), height / 2.0
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = float(diameter)
        m.scale.z = float(height)
        m.color.r, m.color.g, m.color.b, m.color.a = rgba
        m.lifetime = Duration()
        return m

    for k, ((x, y), on) in enumerate(zip(scenario.gbs_xy, scenario.gbs_active)):
        out.markers.append(marker("gbs" if on else "gbs_off", k, x, y, mast, 4.0,
                                  (0.12, 0.31, 0.85, 1.0) if on else (0.0, 0.0, 0.0, 1.0)))
    for m_id, (x, y, r) in enumerate(scenario.obstacles):
        out.markers.append(marker("no_fly", m_id, x, y, 1.2 * scenario.uav.altitude_m, 2.0 * r,
                                  (0.55, 0.55, 0.55, 0.6)))
    return out


def coverage_grid(scenario: Scenario, t_s: float, resolution_m: float) -> OccupancyGrid:
    cov = coverage_map(scenario, resolution_m=resolution_m)
    return outgoing.occupancy_grid(t_s, cov.xs[0] - resolution_m / 2, cov.ys[0] - resolution_m / 2,
                                      resolution_m, cov.covered)


class CellularNode(Node):
    def __init__(self, **kwargs):
        super().__init__("cellular_node", **kwargs)
        log = self.get_logger()
        self.throttle = Throttle(log.warning)
        declare_executor(self)
        name = params.declare(self, "scenario", "paper", "scenario name or YAML path", fatal=True)
        try:
            self.scenario = load_scenario(name)
        except ScenarioError as exc:
            raise SystemExit(f"cellular_node: error: {exc}") from None
        self.seed = params.declare(self, "seed", 2_000_000, "episode seed (the sim's case seed)",
                                   params.non_negative, fatal=True)
        resolution = params.declare(self, "coverage_resolution_m", 2.0, "coverage grid cell size",
                                    params.positive)
        self.max_future, self.max_age = declare_stamp_window(self, "odometry")
        self.scans = declare_scan_backoff(self, 0.5, "UAVs")
        batch_timeout = params.declare(self, "batch_timeout", 0.02, "wall s the first odometry of a "
                                       "stamp waits for the other UAVs' before they are measured",
                                       params.positive)
        self.radio = RadioModel(self.scenario)
        r = self.scenario.radio
        levels = SinrLevels.from_radio(r)
        self.threshold_db = r.sinr_threshold_db
        self.marginal_db = levels.edges_db[1]
        self.dt = self.scenario.timing.step_s
        self.gbs_xy = self.scenario.active_gbs_xy
        self.sinr_pub: dict[int, object] = {}
        self.last: dict[int, tuple[float, bytes]] = {}  # stamp, serialized SINR message
        self.heard: dict[int, float] = {}               # each UAV's latest odometry stamp
        self.batch: dict[int, np.ndarray] = {}          # UAV -> position at batch_stamp
        self.batch_stamp = 0.0
        self.batch_waits: set[int] = set()              # UAVs the batch waits for, not yet at batch_stamp
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.batch_timer = self.create_timer(batch_timeout, self.measure_batch, clock=steady, autostart=False)
        self.create_publisher(PoseArray, topics.GBS, qos.LATCHED).publish(
            outgoing.gbs_msg(0.0, self.gbs_xy, r.gbs_height_m))
        self.create_publisher(MarkerArray, topics.GBS_MARKERS, qos.LATCHED).publish(
            gbs_markers(self.scenario, 0.0))
        self.create_publisher(OccupancyGrid, topics.COVERAGE, qos.LATCHED).publish(
            coverage_grid(self.scenario, 0.0, resolution))
        self.origins = OdomOrigins(self, self.throttle)
        self.create_timer(self.scans.period_s, self.discover, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.discover()
        log.info(f"{self.scenario.name}: {len(self.gbs_xy)} active GBSs, seed {self.seed}, "
                 f"N_m = {r.measurements}")

    def discover(self) -> None:
        """Measure every UAV whose odometry topic is in the graph, when a scan is due."""
        if not self.scans.due():
            return
        found = {j: topic for j, topic in uav_odometry_topics(self).items() if j not in self.sinr_pub}
        for j, topic in found.items():
            self.sinr_pub[j] = self.create_publisher(SinrMeasurement, topics.uav_topic(j, topics.SINR),
                                                     qos.SENSOR_PUB)
            self.origins.watch(j)
            self.create_subscription(Odometry, topic, lambda msg, j=j: self.on_odom(j, msg),
                                     qos.SENSOR_SUB, raw=True)
        self.scans.scanned(len(found), len(self.sinr_pub))

    def on_odom(self, j: int, msg: bytes) -> None:
        """Serialized odometry, from a raw subscription (rclpy's message objects would cost
        about as much as the measurement)."""
        ns = topics.uav_ns(j)
        try:
            state = incoming.odometry_to_state(msg, ns, self.origins.table)
            check_stamp(state.stamp_s, clock_now_s(self), self.max_future,
                        self.max_age, f"{ns}/odom")
        except BadMessage as exc:
            self.throttle.report(f"odom{j}", f"/{ns}/odom: ignored: {exc}")
            return
        last = self.last.get(j)
        if last is not None and abs(last[0] - state.stamp_s) <= SINR_STAMP_EPS:
            self.sinr_pub[j].publish(last[1])
            return
        if self.batch and abs(state.stamp_s - self.batch_stamp) > SINR_STAMP_EPS:
            self.measure_batch()  # another stamp: the last one's UAVs are all in
        if not self.batch:
            self.batch_stamp = state.stamp_s
            recent, now = state.stamp_s - self.dt - SINR_STAMP_EPS, state.stamp_s - SINR_STAMP_EPS
            # the UAVs heard the step before; at a flight's first stamp, every UAV in the graph
            # (measured one by one, the first step's 8 took 4 ms of CPU beside 8 decisions)
            self.batch_waits = ({k for k, stamp in self.heard.items() if recent <= stamp < now}
                                or set(self.sinr_pub))
            self.batch_timer.reset()
        self.batch[j] = state.position
        self.heard[j] = state.stamp_s
        self.batch_waits.discard(j)
        if not self.batch_waits:
            self.measure_batch()

    def measure_batch(self) -> None:
        """Measure and publish the SINR of every UAV of the batch's stamp, in one pass."""
        self.batch_timer.cancel()
        if not self.batch:
            return
        t, uavs = self.batch_stamp, sorted(self.batch)
        positions = np.array([self.batch[j] for j in uavs])
        self.batch = {}
        step = int(round(t / self.dt))
        sinr, serving = self.radio.measure_uavs(positions, self.seed, step, uavs)
        for j, linear, gbs in zip(uavs, sinr, serving.tolist()):
            out = outgoing.to_bytes(outgoing.sinr(  # serialized here: no message objects
                topics.uav_ns(j), t, float(to_db(linear)), gbs, self.gbs_xy[gbs], self.threshold_db,
                self.marginal_db, self.scenario.radio.measurements, step))
            self.last[j] = (t, out)
            self.sinr_pub[j].publish(out)


def main(argv: list[str] | None = None) -> int:
    return run_nodes(lambda: [CellularNode()], argv)


if __name__ == "__main__":
    sys.exit(main())
