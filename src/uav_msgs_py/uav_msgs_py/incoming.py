"""What the stack's nodes read: the contract's messages (rclpy's or rosbags' objects, or the
serialized bytes a raw subscription hands over, read by ``cdr``) turned into validated arrays;
anything untrustworthy raises ``BadMessage`` naming what is wrong. The encodings are in
``outgoing`` and docs/interfaces.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseArray, PoseStamped, TransformStamped, TwistStamped
from nav_msgs.msg import Odometry
from uav_interfaces.msg import FleetOutcomes, SinrMeasurement

from uav_msgs_py import cdr, frames
from uav_msgs_py.odometry import OdomState
from uav_msgs_py.outcomes import Outcome, OutcomeRow
from uav_msgs_py.topics import parse_uav_ns
from uav_msgs_py.validation import (MAX_COORDINATE_M, MAX_SINR_DB, MAX_SPEED_MPS, BadMessage,
                                    require_bounded, require_finite)


def from_stamp(stamp: Time) -> float:
    """Seconds of a builtin_interfaces/Time (exact for the stamps ``to_stamp`` writes of k * Δt)."""
    return seconds(stamp.sec, stamp.nanosec)


def seconds(sec: int, nanosec: int) -> float:
    """Seconds of a stamp's two fields (as read from serialized bytes, or from a Time)."""
    return sec + nanosec / 1e9


class UnknownOrigin(BadMessage):
    """Odometry posed in a ``<ns>/odom`` frame whose origin has not been heard yet (transient:
    the latched origin is on its way), as opposed to odometry that is wrong."""


MAX_QUATERNION = 1e3
"""Quaternion components beyond this are refused (a unit quaternion's are <= 1; the reader
normalises, but squares of huge ones overflow)."""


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


def goal_from_msg(msg: PoseStamped) -> np.ndarray:
    if frames.normalise(msg.header.frame_id) != frames.MAP_FRAME:
        raise BadMessage(f"goal: unknown frame {msg.header.frame_id!r} (expected 'map')")
    p = msg.pose.position
    require_bounded("goal", MAX_COORDINATE_M, p.x, p.y)
    return np.array([p.x, p.y], dtype=float)


def gbs_from_msg(msg: PoseArray) -> np.ndarray:
    if frames.normalise(msg.header.frame_id) != frames.MAP_FRAME:
        raise BadMessage(f"gbs: unknown frame {msg.header.frame_id!r} (expected 'map')")
    xy = np.array([[p.position.x, p.position.y] for p in msg.poses], dtype=float).reshape(-1, 2)
    require_finite("gbs", xy)
    require_bounded("gbs", MAX_COORDINATE_M, *xy.ravel().tolist())
    if len(xy) == 0:
        raise BadMessage("gbs: empty GBS list")
    return xy


@dataclass(frozen=True)
class SinrReading:
    stamp_s: float
    sinr_db: float
    serving: int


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


def outcome_table(msg: FleetOutcomes) -> tuple[float, dict[int, OutcomeRow]]:
    """The stamp and rows of a table a policy acts on; an empty one is a ``BadMessage`` too."""
    rows = outcomes_from_msg(msg)
    if not rows:
        raise BadMessage("outcomes: empty table")
    return from_stamp(msg.header.stamp), rows
