"""``ros2 run uav_mavlink_bridge mavlink_bridge --ros-args -r __ns:=/uav<i>``: one UAV's autopilot
over MAVLink in place of the simulator (ROS adapter over ``BridgeCore``).

Publishes ``/<ns>/odom`` (nav_msgs/Odometry: pose in ``<ns>/odom`` relative to ``origin``, full
ENU/FLU attitude, twist in the child frame) stamped at every multiple of ``odom_period`` on the
node clock (the position carried to that instant at the measured velocity) and the latched
``/<ns>/odom_origin``; subscribes ``/<ns>/cmd_vel`` and streams SET_POSITION_TARGET_LOCAL_NED
velocity set-points at ``setpoint_rate_hz`` (and one at once on every new command, so a command
does not wait for the next tick) plus its own HEARTBEAT at 1 Hz. The safety rules,
link and command timeouts run on the steady clock (the vehicle flies in real time whatever
``use_sim_time`` says); stamps come from the node clock. ``connection_url``, ``autopilot`` and
``origin`` are not replaced by defaults when malformed: the node refuses to start (exit 2).
"""

from __future__ import annotations

import math
import re
import sys
import time

from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from pymavlink.dialects.v20 import common as mavlink
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from uav_mavlink_bridge import link, modes, safety, sequence, setpoints
from uav_mavlink_bridge.bridge_core import MIN_TAKEOFF_HEIGHT_M, BridgeConfig, BridgeCore, VehiclePose
from uav_msgs_py import frames, incoming, outgoing, params, qos, topics
from uav_msgs_py.command_inputs import CommandInput, declare_commander
from uav_msgs_py.node_main import declare_executor, declare_stamp_window, run_nodes
from uav_msgs_py.scenario import ScenarioError, load_scenario
from uav_msgs_py.validation import BadMessage, Throttle, check_stamp

try:
    from std_srvs.srv import Trigger
except ImportError:  # std_srvs is optional: the arm_and_takeoff parameter works without it
    Trigger = None

PROG = "mavlink_bridge"
POSE_VARIANCE = (0.25, 0.25, 0.25, 1e-3, 1e-3, 1e-3)
"""Nominal pose variances (m², rad²) of an autopilot's EKF with GNSS; LOCAL_POSITION_NED has none."""
TWIST_VARIANCE = (0.01, 0.01, 0.01, 1e-3, 1e-3, 1e-3)
"""Nominal twist variances ((m/s)², (rad/s)²)."""
_POSE_COVARIANCE = outgoing.diagonal_covariance(POSE_VARIANCE)
_TWIST_COVARIANCE = outgoing.diagonal_covariance(TWIST_VARIANCE)


def _origin(value) -> tuple[float, float, float] | None:
    ok = (isinstance(value, (list, tuple)) and len(value) == 3
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value))
    return tuple(float(v) for v in value) if ok else None


def _kind(reason: str) -> str:
    """A refusal's kind for the throttled log: its text without the numbers."""
    return re.sub(r"-?[0-9][0-9.]*", "#", reason)


EXIT_HOLDS = 3
"""Hold set-points a stopping bridge sends (UDP may drop one)."""


class MavlinkBridgeNode(Node):
    def __init__(self, **kwargs):
        super().__init__(PROG, **kwargs)
        self.ns = self.get_namespace().strip("/")
        if topics.parse_uav_ns(self.ns) is None:
            raise SystemExit(f"{PROG}: error: namespace {self.get_namespace()!r} is not a UAV's "
                             "(run it with --ros-args -r __ns:=/uav<i>)")
        self.throttle = Throttle(self.get_logger().warning)
        declare_executor(self)
        scenario_name = params.declare(self, "scenario", "paper", "scenario: v_max, geofence area, H_V, Δt")
        try:
            scenario = load_scenario(scenario_name)
        except ScenarioError as exc:
            raise SystemExit(f"{PROG}: error: {exc}") from None
        url = params.declare(self, "connection_url", "udpin:0.0.0.0:14540",
                             "pymavlink URL: udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, /dev/ttyACM0:57600")
        self.target_system = params.declare(self, "target_system", 1, "the autopilot's MAVLink system id",
                                            lambda v: None if 1 <= v <= 255 else "must be in 1..255")
        source_system = params.declare(self, "source_system", 255, "the bridge's own MAVLink system id",
                                       lambda v: None if 1 <= v <= 255 else "must be in 1..255")
        self.autopilot = params.declare(self, "autopilot", modes.PX4, "px4 | ardupilot")
        origin_value = params.declare(self, "origin", [0.0, 0.0, 0.0],
                                      "map ENU (x, y, z) m of the vehicle's local origin (where it booted)")
        takeoff_altitude = params.declare(self, "takeoff_altitude", scenario.uav.altitude_m,
                                          "map z to fly at, m (default the scenario's H_V)", params.positive)
        self.child_frame = params.declare(self, "child_frame", frames.base_link(self.ns),
                                          "odometry child frame (MAVROS users: base_link)")
        cmd_timeout = params.declare(self, "cmd_timeout", 1.0,
                                     "steady s without a valid cmd_vel before holding", params.positive)
        rate = params.declare(self, "setpoint_rate_hz", 20.0, "set-point stream rate, Hz", params.at_least(10.0))
        arm_and_takeoff = params.declare(self, "arm_and_takeoff", False,
                                         "arm, take off to takeoff_altitude and enter OFFBOARD/GUIDED at start")
        link_timeout = params.declare(self, "link_timeout", 2.0,
                                      "steady s without HEARTBEAT or position before the link counts as lost",
                                      lambda v: None if v > 1.0 else "must be > 1 (HEARTBEAT is 1 Hz)")
        fence_margin = params.declare(self, "fence_margin", 5.0, "geofence = scenario area grown by this, m",
                                      params.non_negative)
        climb_rate = params.declare(self, "climb_rate", 1.5, "max vertical speed of the altitude hold, m/s",
                                    params.positive)
        yaw_follows = params.declare(self, "yaw_follows_velocity", True,
                                     "command the heading along the velocity (the policies expect it)")
        self.odom_period = params.declare(self, "odom_period", scenario.timing.step_s,
                                          "odometry at every multiple of this on the node clock, s (default "
                                          "the scenario's Δt: one policy decision per step; 0: every "
                                          "LOCAL_POSITION_NED, stamped on arrival)", params.non_negative)
        self.max_future, self.max_age = declare_stamp_window(self, "cmd_vel")
        commander = declare_commander(self)

        if self.autopilot not in modes.AUTOPILOTS:
            raise SystemExit(f"{PROG}: error: parameter autopilot: {self.autopilot!r} unknown (px4 or ardupilot)")
        self.origin = _origin(origin_value)
        if self.origin is None:
            raise SystemExit(f"{PROG}: error: parameter origin: {origin_value!r} must be three finite numbers [x, y, z]")
        if takeoff_altitude <= self.origin[2] + MIN_TAKEOFF_HEIGHT_M:
            raise SystemExit(f"{PROG}: error: parameter takeoff_altitude: {takeoff_altitude:g} m is not above the "
                             f"origin's z {self.origin[2]:g} m by {MIN_TAKEOFF_HEIGHT_M:g} m")
        try:
            self.conn = link.open_link(url, source_system, link.BRIDGE_COMPONENT)
        except link.LinkError as exc:
            raise SystemExit(f"{PROG}: error: parameter connection_url: {exc}") from None
        fence = safety.Fence.around(scenario.area, fence_margin)
        self.core = BridgeCore(BridgeConfig(self.autopilot, self.origin, takeoff_altitude,
                                            scenario.uav.max_speed_mps, fence, cmd_timeout, link_timeout,
                                            climb_rate, yaw_follows))
        self.sequence = sequence.ArmTakeoff(self.autopilot, self.core.config.takeoff_height)
        self.t0 = time.monotonic()
        self.stream_since: float | None = None
        self.last_grid = -1  # the last odom_period grid step published
        self.link_was_up = False

        self.odom_pub = self.create_publisher(Odometry, topics.ODOM, qos.SENSOR_PUB)
        origin_pub = self.create_publisher(TransformStamped, topics.ODOM_ORIGIN, qos.LATCHED)
        origin_pub.publish(outgoing.odom_origin_msg(self.ns, self.now_s(), self.origin))
        self.command = CommandInput(self, topics.CMD_VEL, self.ns, commander, self.on_command, self.throttle,
                                    "cmd_vel")
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / rate, self.on_tick, clock=wall)
        self.create_timer(1.0, lambda: link.send_heartbeat(self.conn), clock=wall)
        if Trigger is not None:
            self.create_service(Trigger, "~/arm_takeoff", self.on_arm_takeoff)
        self.get_logger().info(
            f"{self.autopilot} system {self.target_system} on {url}; origin {self.origin} m in map, "
            f"take-off altitude {takeoff_altitude:g} m, v_max {scenario.uav.max_speed_mps:g} m/s, geofence "
            f"x {fence.x_min:g}..{fence.x_max:g} y {fence.y_min:g}..{fence.y_max:g} m, set-points at {rate:g} Hz"
            + ("" if Trigger is None else f"; arm and take off: {self.get_fully_qualified_name()}/arm_takeoff"))
        if arm_and_takeoff:
            self.start_sequence()

    def now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # --- ROS inputs --------------------------------------------------------------------------
    def on_command(self, msg: bytes) -> None:
        try:
            stamp, velocity = incoming.command_to_world(msg, self.ns, self.core.yaw_enu)
            check_stamp(stamp, self.now_s(), self.max_future, self.max_age, "cmd_vel")
        except BadMessage as exc:
            # one key for the topic, as every node keeps: a key per refusal text would grow (and
            # log a line) for every new garbled frame id a bad publisher sends
            self.throttle.report("cmd_vel", f"cmd_vel ignored: {exc}")
            return
        now = time.monotonic()
        self.core.on_command(now, float(velocity[0]), float(velocity[1]))
        self.stream_setpoint(now)  # a new command goes out at once, not at the next tick

    def on_arm_takeoff(self, _request, response):
        response.message = self.start_sequence()
        response.success = response.message.startswith("arm and take-off started")
        return response

    def start_sequence(self) -> str:
        now = time.monotonic()
        text = f"arm and take-off {self.sequence.start(now)}"
        failures = self.core.prearm_failures(now)
        if failures:
            text += "; waiting for pre-arm checks: " + "; ".join(failures)
        self.get_logger().info(text)
        return text

    # --- MAVLink inputs ----------------------------------------------------------------------
    def on_mavlink(self, now: float, msg) -> None:
        kind = msg.get_type()
        if msg.get_srcSystem() != self.target_system:
            return
        if kind == "HEARTBEAT":
            if msg.get_srcComponent() != link.AUTOPILOT_COMPONENT:
                return
            if msg.autopilot != modes.MAV_AUTOPILOT[self.autopilot]:
                self.throttle.report("autopilot", f"HEARTBEAT ignored: autopilot type {msg.autopilot} is not "
                                     f"{self.autopilot} (check the autopilot parameter)")
                return
            before = self.core.status
            self.core.on_heartbeat(now, msg.base_mode, msg.custom_mode, msg.system_status)
            if before is None or before.armed != self.core.status.armed or before.custom_mode != msg.custom_mode:
                self.get_logger().info(f"vehicle: {modes.mode_name(self.autopilot, msg.custom_mode)}, "
                                       f"{'armed' if self.core.status.armed else 'disarmed'}")
        elif kind == "LOCAL_POSITION_NED":
            why = self.core.on_local_position(now, msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz)
            if why is not None:
                self.throttle.report("position", why)
            elif self.odom_period == 0.0:
                self.publish_odometry(now)
        elif kind == "ATTITUDE":
            why = self.core.on_attitude(now, msg.roll, msg.pitch, msg.yaw, msg.rollspeed, msg.pitchspeed,
                                        msg.yawspeed)
            if why is not None:
                self.throttle.report("attitude", why)
        elif kind == "COMMAND_ACK":
            accepted = msg.result == mavlink.MAV_RESULT_ACCEPTED
            self.sequence.on_ack(msg.command == mavlink.MAV_CMD_NAV_TAKEOFF, accepted,
                                 link.result_name(msg.result))
            self.get_logger().info(f"COMMAND_ACK {msg.command}: {link.result_name(msg.result)}")
        elif kind == "STATUSTEXT":
            self.get_logger().info(f"autopilot: {msg.text}")

    # --- the loop ----------------------------------------------------------------------------
    def on_tick(self) -> None:
        self.command.poll()
        now = time.monotonic()
        for msg in link.drain(self.conn):
            self.on_mavlink(now, msg)
        self.watch_link(now)
        self.run_sequence(now)
        self.stream_setpoint(now)
        if self.odom_period > 0.0:
            self.publish_on_grid(now)

    def stream_setpoint(self, now: float) -> None:
        """The set-point for now (the stream pauses while a Copter take-off runs)."""
        if self.sequence.pauses_setpoints:
            self.stream_since = None
            return
        sp, reasons = self.core.setpoint(now)
        link.send_setpoint(self.conn, self.target_system, int((now - self.t0) * 1000), sp)
        # The autopilot hears the stream only while the link is up (PX4 needs it before OFFBOARD).
        up = self.core.link_problem(now) is None
        self.stream_since = None if not up else now if self.stream_since is None else self.stream_since
        for reason in reasons:
            self.throttle.report(f"sp:{_kind(reason)}", f"set-point: {reason}")

    def watch_link(self, now: float) -> None:
        problem = self.core.link_problem(now)
        if problem is None and not self.link_was_up:
            self.get_logger().info("link up: HEARTBEAT, LOCAL_POSITION_NED and ATTITUDE arriving; "
                                   "publishing odometry")
        elif problem is not None and self.link_was_up:
            self.get_logger().error(f"link lost: {problem}; odometry stopped, holding")
        self.link_was_up = problem is None

    def run_sequence(self, now: float) -> None:
        if not self.sequence.active:
            return
        status = self.core.status
        failures = tuple(self.core.prearm_failures(now))
        view = sequence.View(failures, bool(status and status.armed),
                             bool(status and status.offboard(self.autopilot)), self.core.airborne,
                             0.0 if self.stream_since is None else now - self.stream_since)
        if self.sequence.state == sequence.PREARM and failures:
            self.throttle.report("prearm", "pre-arm checks waiting: " + "; ".join(failures))
        for action in self.sequence.step(now, view):
            self.send_action(action)
        for text in self.sequence.events:
            log = self.get_logger().error if f": {sequence.FAILED}" in text else self.get_logger().info
            log(text)
        self.sequence.events.clear()

    def send_action(self, action: sequence.Action) -> None:
        self.get_logger().info(f"requesting {action.kind}"
                               + (f" {modes.mode_name(self.autopilot, int(action.value))}" if action.kind == "mode"
                                  else f" to {action.value:.1f} m" if action.kind == "takeoff" else ""))
        if action.kind == "mode":
            link.send_mode(self.conn, self.target_system, self.autopilot, int(action.value))
        elif action.kind == "arm":
            link.send_arm(self.conn, self.target_system)
        else:
            link.send_takeoff(self.conn, self.target_system, action.value)

    def publish_on_grid(self, now: float) -> None:
        """Odometry stamped k * odom_period on the node clock, the state carried to that instant:
        every bridge of a fleet (one clock) then publishes the same stamps, as the simulator does,
        so the policies' peer synchronisation matches them up."""
        t_node = self.now_s()
        k = math.floor(t_node / self.odom_period + 1e-9)
        if k == self.last_grid:
            return
        first = self.last_grid < 0 or k < self.last_grid  # start, or the clock went back: resync
        self.last_grid = k
        if first:
            return
        stamp = k * self.odom_period
        self.publish_odometry(now, stamp, now - (t_node - stamp))

    def publish_odometry(self, now: float, stamp_s: float | None = None, at: float | None = None) -> None:
        """One odometry message now (stamped now), or at the node-clock ``stamp_s`` (steady ``at``)."""
        sample = self.core.odometry(now, at)
        if sample is not None:
            t_s = self.now_s() if stamp_s is None else stamp_s
            self.odom_pub.publish(odometry_msg(self.ns, t_s, sample, self.origin, self.child_frame))

    def destroy_node(self):
        self.hold_on_exit()
        self.conn.close()
        return super().destroy_node()

    def hold_on_exit(self) -> None:
        """A stopping bridge leaves the vehicle holding, not flying its last command until the
        autopilot's set-point-loss failsafe (PX4 COM_OF_LOSS_T) notices the silence."""
        if self.stream_since is None:
            return
        t_ms = int((time.monotonic() - self.t0) * 1000)
        for _ in range(EXIT_HOLDS):
            link.send_setpoint(self.conn, self.target_system, t_ms, setpoints.hold_setpoint())
        self.get_logger().info("stopping: hold set-point sent; the vehicle stays in its mode until "
                               "the autopilot's set-point-loss failsafe")


def odometry_msg(ns: str, t_s: float, s: VehiclePose, origin, child_frame: str) -> Odometry:
    """The Odometry of a sample: the contract's message, with the full attitude and 3-D twist."""
    msg = outgoing.to_msg(outgoing.odometry(ns, t_s, s.position[:2], s.position[2], s.yaw, s.velocity[:2],
                                   s.body_rates[2], origin, child_frame))
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = s.orientation
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    lin.x, lin.y, lin.z = s.body_velocity
    ang.x, ang.y, ang.z = s.body_rates
    msg.pose.covariance = _POSE_COVARIANCE
    msg.twist.covariance = _TWIST_COVARIANCE
    return msg


def main(argv: list[str] | None = None) -> int:
    return run_nodes(lambda: [MavlinkBridgeNode()], argv)


if __name__ == "__main__":
    sys.exit(main())
