"""What the stack's nodes send: the contract's messages built from arrays (ROS message types; no
node needed). A message a node sends often is built as its fields (``odometry``, ``command``,
``sinr``, ``diagnostics``: the ``cdr`` NamedTuples) and written by ``to_bytes`` (serialized, no
message object: the hot path) or ``to_msg`` (a message object); the rest are built whole. What
the nodes read back is ``incoming``.

Encodings (also in docs/interfaces.md, so a bag is readable without this project):

- ``/<ns>/odom`` ``nav_msgs/Odometry``: ``header.frame_id`` ``map`` (pose = (x, y, altitude) in
  ``map``) or ``<ns>/odom`` (pose relative to that frame's origin, announced on the latched
  ``/<ns>/odom_origin``); the yaw quaternion; ``child_frame_id`` ``<ns>/base_link`` (or a bare
  ``base_link``, as MAVROS sends); twist in the child frame as the message defines (body FLU:
  ``linear.x`` forward speed, ``angular.z`` yaw rate). A reader also accepts twist given in the
  pose frame (``child_frame_id`` equal to it, or ``map``). Small diagonal covariances
  (``POSE_VARIANCE``, ``TWIST_VARIANCE``) say how far the simulator's values are from exact.
- ``/<ns>/odom_origin`` ``geometry_msgs/TransformStamped`` (latched): ``map`` -> ``<ns>/odom``,
  translation = the origin, identity rotation (the local frame is ENU like ``map``).
- ``/<ns>/cmd_vel`` ``geometry_msgs/TwistStamped``: ``linear.x/y`` in the frame named by
  ``header.frame_id``: ``map`` = world ENU, ``<ns>/base_link`` = body FLU. ``linear.z`` and
  ``angular`` are ignored (fixed altitude; the heading follows the velocity).
- ``/<ns>/sinr`` ``uav_interfaces/SinrMeasurement`` (see ``sinr``).
- ``/world/outcomes`` ``uav_interfaces/FleetOutcomes``, one entry per UAV (``outcomes_msg``).
- ``/gbs`` ``geometry_msgs/PoseArray`` in ``map``: the active GBSs at mast height, in the order the
  SINR message's ``serving_gbs`` index counts.
- ``/coverage`` ``nav_msgs/OccupancyGrid``: 0 where covered (no-fading SINR >= T_s), 100 where not.
"""

from __future__ import annotations

import math
from functools import singledispatch

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose, PoseArray, PoseStamped, TransformStamped, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
from uav_interfaces.msg import FleetOutcomes, SinrMeasurement, UavOutcome

from uav_msgs_py import cdr, frames
from uav_msgs_py.outcomes import Outcome, OutcomeRow
from uav_msgs_py.topics import uav_ns


COVERED, UNCOVERED = 0, 100


def to_stamp(t_s: float) -> Time:
    """builtin_interfaces/Time of ``t_s`` seconds (t >= 0; exact for multiples of 1 ns)."""
    if not math.isfinite(t_s) or t_s < 0:
        raise ValueError(f"cannot stamp {t_s!r} s")
    ns = round(t_s * 1e9)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def clock_msg(t_s: float) -> Clock:
    return Clock(clock=to_stamp(t_s))


POSE_VARIANCE = (1e-4, 1e-4, 1e-4, 1e-6, 1e-6, 1e-6)
"""Diagonal of the pose covariance the simulator reports (m², rad²): float rounding, not zero
(robot_localization reads an all-zero covariance as a perfect sensor)."""


TWIST_VARIANCE = (1e-4, 1e-4, 1e-4, 1e-6, 1e-6, 1e-6)
"""Diagonal of the twist covariance ((m/s)², (rad/s)²)."""


def diagonal_covariance(variances) -> list[float]:
    """A 6 x 6 row-major covariance with ``variances`` on the diagonal."""
    out = [0.0] * 36
    for k, v in enumerate(variances):
        out[7 * k] = float(v)
    return out


_POSE_COVARIANCE = diagonal_covariance(POSE_VARIANCE)


_TWIST_COVARIANCE = diagonal_covariance(TWIST_VARIANCE)


def odometry(namespace: str, t_s: float, position, altitude: float, yaw: float,
                    world_velocity, yaw_rate: float = 0.0, origin=None,
                    child_frame: str | None = None) -> cdr.OdometryFields:
    """What the odometry of one UAV carries: pose in ``map`` (or in ``<ns>/odom`` relative to
    ``origin``, the (x, y, z) of that frame's origin in ``map``), twist in the child frame (body
    FLU; default ``<ns>/base_link``); covariances ``POSE_VARIANCE`` / ``TWIST_VARIANCE``."""
    stamp = to_stamp(t_s)
    ox, oy, oz = (0.0, 0.0, 0.0) if origin is None else map(float, origin)
    vx, vy = frames.rotate(float(world_velocity[0]), float(world_velocity[1]), -yaw)
    return cdr.OdometryFields(
        stamp.sec, stamp.nanosec, frames.MAP_FRAME if origin is None else frames.odom_frame(namespace),
        child_frame or frames.base_link(namespace),
        (float(position[0]) - ox, float(position[1]) - oy, float(altitude) - oz),
        frames.yaw_to_quaternion(yaw), (vx, vy, 0.0), (0.0, 0.0, float(yaw_rate)))


def odom_origin_msg(namespace: str, t_s: float, origin) -> TransformStamped:
    """The static ``map`` -> ``<ns>/odom`` transform: where the UAV's local frame starts."""
    msg = TransformStamped()
    msg.header.stamp = to_stamp(t_s)
    msg.header.frame_id = frames.MAP_FRAME
    msg.child_frame_id = frames.odom_frame(namespace)
    t = msg.transform.translation
    t.x, t.y, t.z = (float(v) for v in origin)
    msg.transform.rotation.w = 1.0
    return msg


def command(t_s: float, velocity, frame_id: str = frames.MAP_FRAME) -> cdr.TwistStampedFields:
    """What a velocity command (x, y) in ``frame_id`` (``map`` or ``<ns>/base_link``) carries."""
    stamp = to_stamp(t_s)
    return cdr.TwistStampedFields(stamp.sec, stamp.nanosec, frame_id,
                                  (float(velocity[0]), float(velocity[1]), 0.0), (0.0, 0.0, 0.0))


def goal_msg(t_s: float, position, altitude: float) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp = to_stamp(t_s)
    msg.header.frame_id = frames.MAP_FRAME
    msg.pose.position.x, msg.pose.position.y = float(position[0]), float(position[1])
    msg.pose.position.z = float(altitude)
    msg.pose.orientation.w = 1.0
    return msg


def gbs_msg(t_s: float, gbs_xy: np.ndarray, height_m: float) -> PoseArray:
    msg = PoseArray()
    msg.header.stamp = to_stamp(t_s)
    msg.header.frame_id = frames.MAP_FRAME
    for x, y in np.asarray(gbs_xy, dtype=float):
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = float(x), float(y), float(height_m)
        pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def sinr(namespace: str, t_s: float, sinr_db: float, serving: int, serving_xy, threshold_db: float,
                marginal_db: float, draws: int, step: int,
                source: int = SinrMeasurement.SOURCE_MEASURED) -> cdr.SinrMeasurementFields:
    """One UAV's SINR as a ``uav_interfaces/SinrMeasurement``.

    ``header.stamp`` is the measurement time (the odometry stamp it was measured at),
    ``header.frame_id`` the UAV's ``base_link``; ``level`` OK (SINR >= marginal_db), MARGINAL
    (threshold_db <= SINR < marginal_db) or DISCONNECTED (SINR < threshold_db); ``sinr_db`` the
    mean of the N_m faded draws (dB), ``serving_gbs`` its index into ``/gbs``, at
    ``serving_gbs_x/y`` (m, map).
    """
    ns = namespace.strip("/")
    level = (SinrMeasurement.LEVEL_DISCONNECTED if sinr_db < threshold_db
             else SinrMeasurement.LEVEL_MARGINAL if sinr_db < marginal_db else SinrMeasurement.LEVEL_OK)
    stamp = to_stamp(t_s)
    return cdr.SinrMeasurementFields(stamp.sec, stamp.nanosec, frames.base_link(ns), float(sinr_db),
                                     float(threshold_db), float(serving_xy[0]), float(serving_xy[1]),
                                     int(serving), int(draws), int(step), level, int(source))


def diagnostics(t_s: float, name: str, hardware_id: str, level: int, message: str,
                       values: dict[str, str]) -> cdr.DiagnosticArrayFields:
    """A ``/diagnostics`` array with one status (what diagnostic_updater would publish)."""
    stamp = to_stamp(max(t_s, 0.0))
    return cdr.DiagnosticArrayFields(stamp.sec, stamp.nanosec, "",
                                     (cdr.StatusFields(level, name, message, hardware_id, tuple(values.items())),))


def outcomes_msg(t_s: float, rows: list[OutcomeRow]) -> FleetOutcomes:
    """Every UAV's state, one ``UavOutcome`` each: ``ns``, the outcome's code (the
    ``Outcome`` enum), ``end_time_s`` (sim time of the terminal event, NaN while flying) and
    ``straight_time_s`` (the time to arrive flying straight at v_max)."""
    msg = FleetOutcomes()
    msg.header.stamp = to_stamp(t_s)
    msg.header.frame_id = frames.MAP_FRAME
    for row in rows:
        msg.uavs.append(UavOutcome(ns=uav_ns(row.uav), outcome=int(Outcome(row.outcome)),
                                   end_time_s=float(row.end_time_s), straight_time_s=float(row.straight_time_s)))
    return msg


def occupancy_grid(t_s: float, x0: float, y0: float, resolution_m: float,
                   covered: np.ndarray) -> OccupancyGrid:
    """Coverage raster (rows along y, cells of ``resolution_m``, lower-left corner (x0, y0))."""
    covered = np.asarray(covered, dtype=bool)
    msg = OccupancyGrid()
    msg.header.stamp = to_stamp(t_s)
    msg.header.frame_id = frames.MAP_FRAME
    msg.info.map_load_time = msg.header.stamp
    msg.info.resolution = float(resolution_m)
    msg.info.height, msg.info.width = covered.shape
    msg.info.origin.position.x, msg.info.origin.position.y = float(x0), float(y0)
    msg.info.origin.orientation.w = 1.0
    msg.data = np.where(covered, COVERED, UNCOVERED).astype(np.int8).ravel().tolist()
    return msg


# --- fields to messages and to bytes -----------------------------------------------------------


@singledispatch
def to_msg(fields):
    """The message object of a builder's fields."""
    raise TypeError(f"no message for {type(fields).__name__}")


@to_msg.register(cdr.OdometryFields)
def _odometry_msg(f: cdr.OdometryFields) -> Odometry:
    msg = Odometry()
    msg.header.stamp = Time(sec=f.sec, nanosec=f.nanosec)
    msg.header.frame_id, msg.child_frame_id = f.frame_id, f.child_frame_id
    p, q, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    p.x, p.y, p.z = f.position
    q.x, q.y, q.z, q.w = f.orientation
    t.linear.x, t.linear.y, t.linear.z = f.linear
    t.angular.x, t.angular.y, t.angular.z = f.angular
    msg.pose.covariance = _POSE_COVARIANCE
    msg.twist.covariance = _TWIST_COVARIANCE
    return msg


@to_msg.register(cdr.TwistStampedFields)
def _command_msg(f: cdr.TwistStampedFields) -> TwistStamped:
    msg = TwistStamped()
    msg.header.stamp = Time(sec=f.sec, nanosec=f.nanosec)
    msg.header.frame_id = f.frame_id
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = f.linear
    return msg


@to_msg.register(cdr.SinrMeasurementFields)
def _sinr_msg(f: cdr.SinrMeasurementFields) -> SinrMeasurement:
    msg = SinrMeasurement(sinr_db=f.sinr_db, threshold_db=f.threshold_db, serving_gbs_x=f.serving_gbs_x,
                          serving_gbs_y=f.serving_gbs_y, serving_gbs=f.serving_gbs, draws=f.draws,
                          step=f.step, level=f.level, source=f.source)
    msg.header.stamp = Time(sec=f.sec, nanosec=f.nanosec)
    msg.header.frame_id = f.frame_id
    return msg


@to_msg.register(cdr.DiagnosticArrayFields)
def _diagnostic_array_msg(f: cdr.DiagnosticArrayFields) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = Time(sec=f.sec, nanosec=f.nanosec)
    msg.header.frame_id = f.frame_id
    msg.status = [DiagnosticStatus(level=bytes([s.level]), name=s.name, message=s.message,
                                   hardware_id=s.hardware_id,
                                   values=[KeyValue(key=k, value=v) for k, v in s.values])
                  for s in f.status]
    return msg


@singledispatch
def to_bytes(fields) -> bytes:
    """A builder's fields serialized (CDR) without a message object: what a publisher sends as
    it is (the simulator's odometry, the policies' commands, the SINR, once every step)."""
    raise TypeError(f"no serialization for {type(fields).__name__}")


to_bytes.register(cdr.OdometryFields,
                  lambda f: cdr.write_odometry(f, _POSE_COVARIANCE, _TWIST_COVARIANCE))
to_bytes.register(cdr.TwistStampedFields, cdr.write_twist_stamped)
to_bytes.register(cdr.SinrMeasurementFields, cdr.write_sinr_measurement)
to_bytes.register(cdr.DiagnosticArrayFields, cdr.write_diagnostic_array)
