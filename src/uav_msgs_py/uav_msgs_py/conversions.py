"""Message <-> array conversions of the contract (ROS message types; no node needed).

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
- ``/<ns>/sinr`` ``uav_interfaces/SinrMeasurement`` (see ``sinr_fields``).
- ``/world/outcomes`` ``uav_interfaces/FleetOutcomes``, one entry per UAV (``outcomes_msg``).
- ``/gbs`` ``geometry_msgs/PoseArray`` in ``map``: the active GBSs at mast height, in the order the
  SINR message's ``serving_gbs`` index counts.
- ``/coverage`` ``nav_msgs/OccupancyGrid``: 0 where covered (no-fading SINR >= T_s), 100 where not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose, PoseArray, PoseStamped, TransformStamped, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
from uav_interfaces.msg import FleetOutcomes, SinrMeasurement, UavOutcome

from uav_msgs_py import cdr, frames
from uav_msgs_py.odometry import OdomState
from uav_msgs_py.outcomes import Outcome, OutcomeRow
from uav_msgs_py.topics import parse_uav_ns, uav_ns
from uav_msgs_py.validation import (MAX_COORDINATE_M, MAX_SINR_DB, MAX_SPEED_MPS, BadMessage,
                                    require_bounded, require_finite)

COVERED, UNCOVERED = 0, 100


# --- time --------------------------------------------------------------------------------------

def to_stamp(t_s: float) -> Time:
    """builtin_interfaces/Time of ``t_s`` seconds (t >= 0; exact for multiples of 1 ns)."""
    if not math.isfinite(t_s) or t_s < 0:
        raise ValueError(f"cannot stamp {t_s!r} s")
    ns = round(t_s * 1e9)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def from_stamp(stamp: Time) -> float:
    """Seconds of a builtin_interfaces/Time (exact for the stamps ``to_stamp`` writes of k * Δt)."""
    return seconds(stamp.sec, stamp.nanosec)


def seconds(sec: int, nanosec: int) -> float:
    """Seconds of a stamp's two fields (as read from serialized bytes, or from a Time)."""
    return sec + nanosec / 1e9


def clock_msg(t_s: float) -> Clock:
    return Clock(clock=to_stamp(t_s))


# --- odometry ----------------------------------------------------------------------------------

class UnknownOrigin(BadMessage):
    """Odometry posed in a ``<ns>/odom`` frame whose origin has not been heard yet (transient:
    the latched origin is on its way), as opposed to odometry that is wrong."""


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


MAX_QUATERNION = 1e3
"""Quaternion components beyond this are refused (a unit quaternion's are <= 1; the reader
normalises, but squares of huge ones overflow)."""


def odometry_fields(namespace: str, t_s: float, position, altitude: float, yaw: float,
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


def odometry_msg(*args, **kwargs) -> Odometry:
    """The Odometry message of ``odometry_fields(*args, **kwargs)``."""
    f = odometry_fields(*args, **kwargs)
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


def odometry_bytes(*args, **kwargs) -> bytes:
    """``odometry_msg(*args, **kwargs)`` serialized (CDR), built without the message object: a
    publisher sends the bytes as they are (the simulator publishes every UAV's each step)."""
    return cdr.write_odometry(odometry_fields(*args, **kwargs), _POSE_COVARIANCE, _TWIST_COVARIANCE)


def odometry_to_state(msg: Odometry | bytes, namespace: str | None = None, origins=None) -> OdomState:
    """Validated state of an Odometry message (or its serialized bytes, as a raw subscription
    hands them over: read by ``cdr`` without building the message) in ``map`` coordinates;
    raises BadMessage for anything untrustworthy.

    ``namespace`` (if given) is the UAV the topic belongs to: its pose frame must then be ``map``
    or that UAV's ``odom``, its child frame that UAV's ``base_link`` (a bare ``base_link``, or the
    pose frame for a twist in it). ``origins`` maps ``<ns>/odom`` frame ids to their (x, y, z)
    origin in ``map`` (from ``/<ns>/odom_origin``); a pose in a frame without one is refused.
    """
    if isinstance(msg, (bytes, bytearray, memoryview)):
        msg = _raw_fields(bytes(msg), cdr.read_odometry, Odometry)
    fields = msg if isinstance(msg, cdr.OdometryFields) else _odometry_fields_of(msg)
    return _odometry_state(fields, namespace, origins)


def _raw_fields(data: bytes, read, message_type):
    """``read``'s fields of serialized bytes; the deserialised message where ``cdr`` does not
    read the encapsulation (rclpy does); BadMessage if the bytes do not hold a message."""
    try:
        return read(data)
    except cdr.Malformed as exc:
        raise BadMessage(f"{message_type.__name__}: malformed message ({exc})") from None
    except cdr.Unsupported:
        from rclpy.serialization import deserialize_message

        try:
            return deserialize_message(data, message_type)
        except Exception as exc:  # noqa: BLE001 - whatever rclpy raises for bad bytes
            raise BadMessage(f"{message_type.__name__}: cannot deserialise ({exc})") from None


def _odometry_fields_of(msg: Odometry) -> cdr.OdometryFields:
    h, p, q = msg.header, msg.pose.pose.position, msg.pose.pose.orientation
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    return cdr.OdometryFields(h.stamp.sec, h.stamp.nanosec, h.frame_id, msg.child_frame_id,
                              (p.x, p.y, p.z), (q.x, q.y, q.z, q.w), (lin.x, lin.y, lin.z),
                              (ang.x, ang.y, ang.z))


@lru_cache(maxsize=1024)
def _odometry_frames(frame_id: str, child_frame_id: str, namespace: str | None) -> tuple[str, str, bool]:
    """(normalised pose and child frames, whether the twist is in the body frame) of an odometry
    message of UAV ``namespace``; BadMessage for frames it may not use (cached: a topic's frames
    never change, and parsing them was a third of reading a message)."""
    own = None if namespace is None else parse_uav_ns(namespace)
    pose_frame = frames.normalise(frame_id)
    if pose_frame != frames.MAP_FRAME:
        index = frames.frame_uav_index(pose_frame, frames.ODOM)
        if index is None or (own is not None and index != own):
            raise BadMessage(f"odometry: unknown pose frame {frame_id!r} (expected 'map'"
                             + (f" or {frames.odom_frame(namespace)!r})" if namespace else ")"))
    child = frames.normalise(child_frame_id)
    index = frames.frame_uav_index(child)
    if child in (frames.MAP_FRAME, pose_frame):
        return pose_frame, child, False
    if child == frames.BASE_LINK or (index is not None and (own is None or index == own)):
        return pose_frame, child, True
    raise BadMessage(f"odometry: unknown child frame {child_frame_id!r}"
                     + (f" (expected {frames.base_link(namespace)!r})" if namespace else ""))


def _odometry_state(fields: cdr.OdometryFields, namespace: str | None, origins) -> OdomState:
    pose_frame, child, body = _odometry_frames(fields.frame_id, fields.child_frame_id, namespace)
    if pose_frame == frames.MAP_FRAME:
        offset = (0.0, 0.0, 0.0)
    else:
        offset = (origins or {}).get(pose_frame)
        if offset is None:
            raise UnknownOrigin(f"odometry: no origin known for frame {pose_frame!r} yet "
                                f"(latched on /{pose_frame}_origin)")
    (px, py, pz), (qx, qy, qz, qw) = fields.position, fields.orientation
    lx, ly = fields.linear[0], fields.linear[1]
    values = (px, py, pz, qx, qy, qz, qw, lx, ly)
    if not all(map(math.isfinite, values)):  # the hot path: scalars, no numpy
        raise BadMessage(f"odometry: non-finite value in {values!r}")
    if not (max(abs(px), abs(py), abs(pz)) <= MAX_COORDINATE_M
            and max(abs(qx), abs(qy), abs(qz), abs(qw)) <= MAX_QUATERNION
            and max(abs(lx), abs(ly)) <= MAX_SPEED_MPS):
        raise BadMessage(f"odometry: value out of range in {values!r}")
    if qx * qx + qy * qy + qz * qz + qw * qw < 1e-12:
        raise BadMessage("odometry: zero quaternion")
    yaw = frames.quaternion_to_yaw(qx, qy, qz, qw)
    vx, vy = frames.rotate(lx, ly, yaw) if body else (lx, ly)
    return OdomState(seconds(fields.sec, fields.nanosec), np.array([px + offset[0], py + offset[1]]),
                     np.array([vx, vy]), yaw, altitude=pz + offset[2], child_frame=child)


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


def odom_origin_from_msg(msg: TransformStamped) -> tuple[str, tuple[float, float, float]]:
    """(``<ns>/odom`` frame id, origin in ``map``) of an odom-origin message."""
    if frames.normalise(msg.header.frame_id) != frames.MAP_FRAME:
        raise BadMessage(f"odom_origin: unknown parent frame {msg.header.frame_id!r} (expected 'map')")
    child = frames.normalise(msg.child_frame_id)
    if frames.frame_uav_index(child, frames.ODOM) is None:
        raise BadMessage(f"odom_origin: child frame {msg.child_frame_id!r} is not a uav<i>/odom frame")
    t, q = msg.transform.translation, msg.transform.rotation
    require_bounded("odom_origin", MAX_COORDINATE_M, t.x, t.y, t.z)
    if abs(q.x) + abs(q.y) + abs(q.z) > 1e-9:
        raise BadMessage("odom_origin: only an identity rotation is supported (ENU local frames)")
    return child, (float(t.x), float(t.y), float(t.z))


# --- commands ----------------------------------------------------------------------------------

def command_fields(t_s: float, velocity, frame_id: str = frames.MAP_FRAME) -> cdr.TwistStampedFields:
    """What a velocity command (x, y) in ``frame_id`` (``map`` or ``<ns>/base_link``) carries."""
    stamp = to_stamp(t_s)
    return cdr.TwistStampedFields(stamp.sec, stamp.nanosec, frame_id,
                                  (float(velocity[0]), float(velocity[1]), 0.0), (0.0, 0.0, 0.0))


def command_msg(*args, **kwargs) -> TwistStamped:
    """The TwistStamped message of ``command_fields(*args, **kwargs)``."""
    f = command_fields(*args, **kwargs)
    msg = TwistStamped()
    msg.header.stamp = Time(sec=f.sec, nanosec=f.nanosec)
    msg.header.frame_id = f.frame_id
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = f.linear
    return msg


def command_bytes(*args, **kwargs) -> bytes:
    """``command_msg(*args, **kwargs)`` serialized (CDR), built without the message object (every
    policy node publishes one each step)."""
    return cdr.write_twist_stamped(command_fields(*args, **kwargs))


def command_to_world(msg: TwistStamped | bytes, namespace: str, yaw: float) -> tuple[float, np.ndarray]:
    """(stamp, world velocity) of a command (or its serialized bytes, from a raw subscription)
    to UAV ``namespace`` currently at ``yaw``.

    Body-frame commands are rotated by the current yaw. Raises BadMessage for an unknown frame
    or non-finite values.
    """
    if isinstance(msg, (bytes, bytearray, memoryview)):
        msg = _raw_fields(bytes(msg), cdr.read_twist_stamped, TwistStamped)
    if isinstance(msg, cdr.TwistStampedFields):
        stamp_s, frame_id, (vx, vy, _) = seconds(msg.sec, msg.nanosec), msg.frame_id, msg.linear
    else:
        lin = msg.twist.linear
        stamp_s, frame_id, vx, vy = from_stamp(msg.header.stamp), msg.header.frame_id, lin.x, lin.y
    kind = frames.classify(frame_id, namespace)
    if kind is None:
        raise BadMessage(f"cmd_vel: unknown frame {frame_id!r} "
                         f"(expected 'map' or {frames.base_link(namespace)!r})")
    require_bounded("cmd_vel", MAX_SPEED_MPS, vx, vy)
    vx, vy = frames.rotate(vx, vy, yaw) if kind == frames.BODY else (vx, vy)
    return stamp_s, np.array([vx, vy])


# --- goal and GBSs -----------------------------------------------------------------------------

def goal_msg(t_s: float, position, altitude: float) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp = to_stamp(t_s)
    msg.header.frame_id = frames.MAP_FRAME
    msg.pose.position.x, msg.pose.position.y = float(position[0]), float(position[1])
    msg.pose.position.z = float(altitude)
    msg.pose.orientation.w = 1.0
    return msg


def goal_from_msg(msg: PoseStamped) -> np.ndarray:
    if frames.normalise(msg.header.frame_id) != frames.MAP_FRAME:
        raise BadMessage(f"goal: unknown frame {msg.header.frame_id!r} (expected 'map')")
    p = msg.pose.position
    require_bounded("goal", MAX_COORDINATE_M, p.x, p.y)
    return np.array([p.x, p.y], dtype=float)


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


def gbs_from_msg(msg: PoseArray) -> np.ndarray:
    if frames.normalise(msg.header.frame_id) != frames.MAP_FRAME:
        raise BadMessage(f"gbs: unknown frame {msg.header.frame_id!r} (expected 'map')")
    xy = np.array([[p.position.x, p.position.y] for p in msg.poses], dtype=float).reshape(-1, 2)
    require_finite("gbs", xy)
    require_bounded("gbs", MAX_COORDINATE_M, *xy.ravel().tolist())
    if len(xy) == 0:
        raise BadMessage("gbs: empty GBS list")
    return xy


# --- SINR --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SinrReading:
    stamp_s: float
    sinr_db: float
    serving: int


def sinr_fields(namespace: str, t_s: float, sinr_db: float, serving: int, serving_xy, threshold_db: float,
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


def sinr_msg(*args, **kwargs) -> SinrMeasurement:
    """The SinrMeasurement message of ``sinr_fields(*args, **kwargs)``."""
    f = sinr_fields(*args, **kwargs)
    msg = SinrMeasurement(sinr_db=f.sinr_db, threshold_db=f.threshold_db, serving_gbs_x=f.serving_gbs_x,
                          serving_gbs_y=f.serving_gbs_y, serving_gbs=f.serving_gbs, draws=f.draws,
                          step=f.step, level=f.level, source=f.source)
    msg.header.stamp = Time(sec=f.sec, nanosec=f.nanosec)
    msg.header.frame_id = f.frame_id
    return msg


def sinr_bytes(*args, **kwargs) -> bytes:
    """``sinr_msg(*args, **kwargs)`` serialized (CDR), built without the message object (the
    cellular node publishes one per UAV each step)."""
    return cdr.write_sinr_measurement(sinr_fields(*args, **kwargs))


def sinr_from_msg(msg: SinrMeasurement | bytes) -> SinrReading:
    """The reading of a SINR message (rclpy's or rosbags', or serialized bytes from a raw
    subscription)."""
    if isinstance(msg, (bytes, bytearray, memoryview)):
        msg = _raw_fields(bytes(msg), cdr.read_sinr_measurement, SinrMeasurement)
    if isinstance(msg, cdr.SinrMeasurementFields):
        stamp_s = seconds(msg.sec, msg.nanosec)
    else:
        stamp_s = from_stamp(msg.header.stamp)
    sinr_db, serving = float(msg.sinr_db), int(msg.serving_gbs)
    require_bounded("sinr", MAX_SINR_DB, sinr_db)
    return SinrReading(stamp_s, sinr_db, serving)


# --- diagnostics -------------------------------------------------------------------------------

def diagnostic_array_msg(f: cdr.DiagnosticArrayFields) -> DiagnosticArray:
    """The DiagnosticArray message of ``f``."""
    msg = DiagnosticArray()
    msg.header.stamp = Time(sec=f.sec, nanosec=f.nanosec)
    msg.header.frame_id = f.frame_id
    msg.status = [DiagnosticStatus(level=bytes([s.level]), name=s.name, message=s.message,
                                   hardware_id=s.hardware_id,
                                   values=[KeyValue(key=k, value=v) for k, v in s.values])
                  for s in f.status]
    return msg


def diagnostics_fields(t_s: float, name: str, hardware_id: str, level: int, message: str,
                       values: dict[str, str]) -> cdr.DiagnosticArrayFields:
    """A ``/diagnostics`` array with one status (what diagnostic_updater would publish)."""
    stamp = to_stamp(max(t_s, 0.0))
    return cdr.DiagnosticArrayFields(stamp.sec, stamp.nanosec, "",
                                     (cdr.StatusFields(level, name, message, hardware_id, tuple(values.items())),))


def diagnostics_msg(*args, **kwargs) -> DiagnosticArray:
    """The DiagnosticArray message of ``diagnostics_fields(*args, **kwargs)``."""
    return diagnostic_array_msg(diagnostics_fields(*args, **kwargs))


def diagnostics_bytes(*args, **kwargs) -> bytes:
    """``diagnostics_msg(*args, **kwargs)`` serialized (CDR), built without the message objects
    (each policy node reports once a second: a fifth of the cost)."""
    return cdr.write_diagnostic_array(diagnostics_fields(*args, **kwargs))


# --- outcomes ----------------------------------------------------------------------------------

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


def outcomes_from_msg(msg: FleetOutcomes) -> dict[int, OutcomeRow]:
    """The rows of a table by UAV index; a malformed entry (namespace, code, a time that is
    infinite, a UAV twice) makes the whole table a ``BadMessage``."""
    rows = {}
    for entry in msg.uavs:
        index = parse_uav_ns(entry.ns)
        if index is None or entry.outcome >= len(Outcome):
            raise BadMessage(f"outcomes: malformed entry {entry.ns!r}: outcome code {entry.outcome}")
        if index in rows:
            raise BadMessage(f"outcomes: {entry.ns} appears twice")
        end, straight = float(entry.end_time_s), float(entry.straight_time_s)
        if math.isinf(end) or not math.isfinite(straight):
            raise BadMessage(f"outcomes: {entry.ns}: malformed time (end {end}, straight {straight})")
        rows[index] = OutcomeRow(index, Outcome(entry.outcome), end, straight)
    return rows


# --- coverage ----------------------------------------------------------------------------------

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
