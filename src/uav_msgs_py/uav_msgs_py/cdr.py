"""The few fields a node reads, straight from a message's serialized CDR bytes (no rclpy).

rclpy turns every message it takes into Python objects, and for a ``nav_msgs/Odometry`` (nested
messages, two 36-element covariance arrays, each field set through a validating Python setter)
that is the largest per-message cost of the stack (``scripts/bench_messages.py``): a policy
container takes 64 odometry messages a step. A raw subscription (``raw=True``) hands over the
serialized bytes instead; these readers take the stamp, frame ids, pose and twist from them in
a few microseconds and skip the rest. Writers produce what rclpy serializes for the messages the
nodes send most often (the same bytes but for padding, which rclpy leaves uninitialised and these
zero), so a publisher sends bytes without building a message.

Encodings read: plain CDR (XCDR1, what Fast DDS and Cyclone DDS send for ROS 2 types) and plain
XCDR2, little or big endian (RTPS encapsulation ids 0x0000, 0x0001, 0x0006, 0x0007); a
``DiagnosticArray`` in XCDR1 only (XCDR2 puts a length header before sequences of structs).
Anything else raises ``Unsupported`` (the caller deserialises the message with rclpy instead);
bytes that do not hold the message raise ``Malformed``.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

_HEADER = 4  # encapsulation id (2 bytes, big endian) and options (2 bytes)
_COVARIANCE = 36  # doubles of a 6 x 6 covariance


class Unsupported(ValueError):
    """An encapsulation these readers do not parse (rclpy can)."""


class Malformed(ValueError):
    """Bytes too short for the message, or a string without its terminator."""


class _Layout(NamedTuple):
    """Decoders of one encapsulation: byte order and the alignment of a double."""

    double_align: int
    stamp_and_length: struct.Struct  # int32 sec, uint32 nanosec, uint32 string length
    length: struct.Struct
    pose: struct.Struct    # 7 doubles: position, orientation
    twist: struct.Struct   # 6 doubles: linear, angular


def _layout(order: str, double_align: int) -> _Layout:
    return _Layout(double_align, struct.Struct(order + "iII"), struct.Struct(order + "I"),
                   struct.Struct(order + "7d"), struct.Struct(order + "6d"))


# RTPS encapsulation id -> layout: plain CDR (XCDR1) aligns doubles to 8, plain XCDR2 to 4
_LAYOUTS = {0x0000: _layout(">", 8), 0x0001: _layout("<", 8),
            0x0006: _layout(">", 4), 0x0007: _layout("<", 4)}


_LE = _LAYOUTS[0x0001]
_COVARIANCE_LE = struct.Struct(f"<{_COVARIANCE}d")


def _start(data: bytes, min_size: int) -> _Layout:
    if len(data) < _HEADER + min_size:
        raise Malformed(f"{len(data)} bytes: too short for the message")
    layout = _LAYOUTS.get((data[0] << 8) | data[1])
    if layout is None:
        raise Unsupported(f"encapsulation 0x{(data[0] << 8) | data[1]:04x}")
    return layout


def _text(data: bytes, at: int, length: int) -> str:
    """The string of ``length`` bytes (its terminator included) at payload offset ``at``."""
    end = _HEADER + at + length
    if length < 1 or end > len(data) or data[end - 1] != 0:
        raise Malformed("a string without its terminator")
    try:
        return data[_HEADER + at:end - 1].decode("utf-8")
    except UnicodeDecodeError as exc:
        raise Malformed(f"a string that is not UTF-8 ({exc})") from None


def _header(data: bytes, layout: _Layout) -> tuple[int, int, str, int]:
    """(sec, nanosec, frame_id, payload offset after it) of a std_msgs/Header at the start."""
    sec, nanosec, length = layout.stamp_and_length.unpack_from(data, _HEADER)
    return sec, nanosec, _text(data, 12, length), 12 + length


def _string(data: bytes, at: int, layout: _Layout) -> tuple[str, int]:
    """The string whose length (uint32, 4-aligned) is at or after payload offset ``at``, and the
    offset after it."""
    at += -at % 4
    if _HEADER + at + 4 > len(data):
        raise Malformed(f"{len(data)} bytes: the message ends early")
    (length,) = layout.length.unpack_from(data, _HEADER + at)
    return _text(data, at + 4, length), at + 4 + length


def _count(data: bytes, at: int, layout: _Layout, min_item: int) -> tuple[int, int]:
    """A sequence's length (uint32, 4-aligned) at or after ``at``, checked against the bytes
    left (each item takes at least ``min_item``), and the offset after it."""
    at += -at % 4
    if _HEADER + at + 4 > len(data):
        raise Malformed(f"{len(data)} bytes: the message ends early")
    (count,) = layout.length.unpack_from(data, _HEADER + at)
    if count * min_item > len(data) - _HEADER - at - 4:
        raise Malformed(f"a sequence of {count} items in {len(data)} bytes")
    return count, at + 4


def _put_header(out: bytearray, sec: int, nanosec: int, frame_id: str) -> None:
    """Append the encapsulation (plain CDR, little endian) and a std_msgs/Header."""
    frame = frame_id.encode() + b"\0"
    out += b"\0\x01\0\0"
    out += _LE.stamp_and_length.pack(sec, nanosec, len(frame)) + frame


def _put_string(out: bytearray, text: str) -> None:
    encoded = text.encode() + b"\0"
    out += b"\0" * (-(len(out) - _HEADER) % 4)
    out += _LE.length.pack(len(encoded)) + encoded


def _put_count(out: bytearray, count: int) -> None:
    out += b"\0" * (-(len(out) - _HEADER) % 4)
    out += _LE.length.pack(count)


def _doubles_at(data: bytes, at: int, layout: _Layout, count: int) -> int:
    """Payload offset of ``count`` doubles starting at or after ``at``; checks they are there."""
    at += -at % layout.double_align
    if _HEADER + at + 8 * count > len(data):
        raise Malformed(f"{len(data)} bytes: the message ends early")
    return at


class OdometryFields(NamedTuple):
    """What a node reads of a ``nav_msgs/Odometry``."""

    sec: int
    nanosec: int
    frame_id: str
    child_frame_id: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]  # x, y, z, w
    linear: tuple[float, float, float]
    angular: tuple[float, float, float]


def read_odometry(data: bytes) -> OdometryFields:
    """Header, child frame, pose and twist of a serialized ``nav_msgs/Odometry``."""
    layout = _start(data, 16)
    sec, nanosec, frame_id, at = _header(data, layout)
    at += -at % 4
    if _HEADER + at + 4 > len(data):
        raise Malformed(f"{len(data)} bytes: the message ends early")
    (length,) = layout.length.unpack_from(data, _HEADER + at)
    child = _text(data, at + 4, length)
    at = _doubles_at(data, at + 4 + length, layout, 7 + _COVARIANCE + 6 + _COVARIANCE)
    pose = layout.pose.unpack_from(data, _HEADER + at)
    twist = layout.twist.unpack_from(data, _HEADER + at + 8 * (7 + _COVARIANCE))
    return OdometryFields(sec, nanosec, frame_id, child, pose[:3], pose[3:], twist[:3], twist[3:])


def write_odometry(fields: OdometryFields, pose_covariance, twist_covariance) -> bytes:
    """``fields`` and the two covariances (36 each) serialized as a ``nav_msgs/Odometry`` in
    plain little-endian CDR, what rclpy serializes, padding zeroed (a publisher sends it as is)."""
    out = bytearray()
    _put_header(out, fields.sec, fields.nanosec, fields.frame_id)
    _put_string(out, fields.child_frame_id)
    out += b"\0" * (-(len(out) - _HEADER) % 8)
    out += _LE.pose.pack(*fields.position, *fields.orientation)
    out += _COVARIANCE_LE.pack(*pose_covariance)
    out += _LE.twist.pack(*fields.linear, *fields.angular)
    out += _COVARIANCE_LE.pack(*twist_covariance)
    return bytes(out)


class TwistStampedFields(NamedTuple):
    """What a node reads of a ``geometry_msgs/TwistStamped``."""

    sec: int
    nanosec: int
    frame_id: str
    linear: tuple[float, float, float]
    angular: tuple[float, float, float]


def read_twist_stamped(data: bytes) -> TwistStampedFields:
    """Header and twist of a serialized ``geometry_msgs/TwistStamped``."""
    layout = _start(data, 12)
    sec, nanosec, frame_id, at = _header(data, layout)
    at = _doubles_at(data, at, layout, 6)
    twist = layout.twist.unpack_from(data, _HEADER + at)
    return TwistStampedFields(sec, nanosec, frame_id, twist[:3], twist[3:])


def write_twist_stamped(fields: TwistStampedFields) -> bytes:
    """``fields`` serialized as a ``geometry_msgs/TwistStamped`` (plain little-endian CDR, what
    rclpy serializes, padding zeroed)."""
    out = bytearray()
    _put_header(out, fields.sec, fields.nanosec, fields.frame_id)
    out += b"\0" * (-(len(out) - _HEADER) % 8)
    out += _LE.twist.pack(*fields.linear, *fields.angular)
    return bytes(out)


class StatusFields(NamedTuple):
    """A ``diagnostic_msgs/DiagnosticStatus``: its level as a number, its values as (key, value)."""

    level: int
    name: str
    message: str
    hardware_id: str
    values: tuple[tuple[str, str], ...]


class DiagnosticArrayFields(NamedTuple):
    """A ``diagnostic_msgs/DiagnosticArray``: header and statuses."""

    sec: int
    nanosec: int
    frame_id: str
    status: tuple[StatusFields, ...]


_MIN_STATUS = 1 + 3 * 5 + 4  # level, three empty strings, an empty sequence
_MIN_KEY_VALUE = 2 * 5


def read_diagnostic_array(data: bytes) -> DiagnosticArrayFields:
    """Header and every status of a serialized ``diagnostic_msgs/DiagnosticArray`` (XCDR1)."""
    layout = _start(data, 16)
    if layout.double_align != 8:
        raise Unsupported("a DiagnosticArray in XCDR2")
    sec, nanosec, frame_id, at = _header(data, layout)
    count, at = _count(data, at, layout, _MIN_STATUS)
    status = []
    for _ in range(count):
        if _HEADER + at >= len(data):
            raise Malformed(f"{len(data)} bytes: the message ends early")
        level = data[_HEADER + at]
        name, at = _string(data, at + 1, layout)
        message, at = _string(data, at, layout)
        hardware_id, at = _string(data, at, layout)
        pairs, at = _count(data, at, layout, _MIN_KEY_VALUE)
        values = []
        for _ in range(pairs):
            key, at = _string(data, at, layout)
            value, at = _string(data, at, layout)
            values.append((key, value))
        status.append(StatusFields(level, name, message, hardware_id, tuple(values)))
    return DiagnosticArrayFields(sec, nanosec, frame_id, tuple(status))


def write_diagnostic_array(fields: DiagnosticArrayFields) -> bytes:
    """``fields`` serialized as a ``diagnostic_msgs/DiagnosticArray`` (plain little-endian CDR,
    what rclpy serializes, padding zeroed)."""
    out = bytearray()
    _put_header(out, fields.sec, fields.nanosec, fields.frame_id)
    _put_count(out, len(fields.status))
    for status in fields.status:
        out.append(status.level)
        for text in (status.name, status.message, status.hardware_id):
            _put_string(out, text)
        _put_count(out, len(status.values))
        for key, value in status.values:
            _put_string(out, key)
            _put_string(out, value)
    return bytes(out)


class SinrMeasurementFields(NamedTuple):
    """A ``uav_interfaces/SinrMeasurement``, every field."""

    sec: int
    nanosec: int
    frame_id: str
    sinr_db: float
    threshold_db: float
    serving_gbs_x: float
    serving_gbs_y: float
    serving_gbs: int
    draws: int
    step: int
    level: int
    source: int


_SINR_DOUBLES = {order: struct.Struct(order + "4d") for order in "<>"}
_SINR_TAIL = {order: struct.Struct(order + "iIIBB") for order in "<>"}  # int32, 2 uint32, 2 uint8


def read_sinr_measurement(data: bytes) -> SinrMeasurementFields:
    """Every field of a serialized ``uav_interfaces/SinrMeasurement``."""
    layout = _start(data, 12)
    order = "<" if data[1] & 1 else ">"
    sec, nanosec, frame_id, at = _header(data, layout)
    at = _doubles_at(data, at, layout, 4)
    doubles = _SINR_DOUBLES[order].unpack_from(data, _HEADER + at)
    at += 32  # the int32 after four doubles is 4-aligned
    if _HEADER + at + _SINR_TAIL[order].size > len(data):
        raise Malformed(f"{len(data)} bytes: the message ends early")
    serving, draws, step, level, source = _SINR_TAIL[order].unpack_from(data, _HEADER + at)
    return SinrMeasurementFields(sec, nanosec, frame_id, *doubles, serving, draws, step, level, source)


def write_sinr_measurement(fields: SinrMeasurementFields) -> bytes:
    """``fields`` serialized as a ``uav_interfaces/SinrMeasurement`` (plain little-endian CDR,
    what rclpy serializes, padding zeroed)."""
    out = bytearray()
    _put_header(out, fields.sec, fields.nanosec, fields.frame_id)
    out += b"\0" * (-(len(out) - _HEADER) % 8)
    out += _SINR_DOUBLES["<"].pack(fields.sinr_db, fields.threshold_db, fields.serving_gbs_x,
                                   fields.serving_gbs_y)
    out += _SINR_TAIL["<"].pack(fields.serving_gbs, fields.draws, fields.step, fields.level, fields.source)
    return bytes(out)
