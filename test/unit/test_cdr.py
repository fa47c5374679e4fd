"""Reading odometry, commands and SINR messages from serialized CDR bytes (``uav_msgs_py.cdr``),
as the nodes' raw subscriptions do, gives what the deserialised message gives; the bytes the
nodes publish deserialise to the message they stand for."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from geometry_msgs.msg import TwistStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from uav_msgs_py import cdr, incoming, outgoing  # noqa: E402
from uav_msgs_py.validation import BadMessage  # noqa: E402

FRAMES = ["map", "uav3/odom", "", "x", "uav12/base_link", "é/odom"]  # string lengths move the alignment


def _odometries(count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    special = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1e300, -5e-324]
    for k in range(count):
        msg = Odometry()
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(rng.integers(0, 2**31 - 1)), int(rng.integers(0, 10**9))
        msg.header.frame_id = FRAMES[k % len(FRAMES)]
        msg.child_frame_id = FRAMES[(k // len(FRAMES)) % len(FRAMES)]
        values = rng.normal(0, 100, 13)
        if k % 3 == 0:
            values[rng.integers(0, 13)] = special[k % len(special)]
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        p.x, p.y, p.z, q.x, q.y, q.z, q.w = map(float, values[:7])
        t = msg.twist.twist
        t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z = map(float, values[7:])
        msg.pose.covariance = rng.normal(size=36).tolist()
        yield msg


def _outcome(read, *args):
    """What a conversion gives: its result, or the text of the BadMessage it raises."""
    try:
        return read(*args)
    except BadMessage as exc:
        return f"BadMessage: {exc}"


def _same(a, b) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return all(np.array_equal(x, y, equal_nan=True) if isinstance(x, np.ndarray) else
               (x == y or (x != x and y != y)) for x, y in zip(vars(a).values(), vars(b).values()))


def test_odometry_fields_match_the_deserialised_message():
    for msg in _odometries(300):
        fields = cdr.read_odometry(serialize_message(msg))
        p, q, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
        assert (fields.sec, fields.nanosec) == (msg.header.stamp.sec, msg.header.stamp.nanosec)
        assert (fields.frame_id, fields.child_frame_id) == (msg.header.frame_id, msg.child_frame_id)
        np.testing.assert_array_equal(fields.position + fields.orientation, [p.x, p.y, p.z, q.x, q.y, q.z, q.w])
        np.testing.assert_array_equal(fields.linear + fields.angular,
                                      [t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z])


@pytest.mark.parametrize("namespace", [None, "uav3", "uav12"])
def test_odometry_state_from_bytes_equals_the_state_from_the_message(namespace):
    origins = {"uav3/odom": (10.0, -20.0, 1.0)}
    for msg in _odometries(300, seed=1):
        alone = _outcome(incoming.odometry_to_state, msg, namespace, origins)
        raw = _outcome(incoming.odometry_to_state, serialize_message(msg), namespace, origins)
        assert _same(alone, raw), (alone, raw)


def test_commands_from_bytes_equal_the_commands_from_the_message():
    rng = np.random.default_rng(2)
    for k in range(200):
        frame = ["map", "uav3/base_link", "base_link", "uav4/base_link", ""][k % 5]
        velocity = rng.normal(0, 10, 2) if k % 7 else (math.nan, 1.0)
        msg = outgoing.to_msg(outgoing.command(float(rng.uniform(0, 1000)), velocity, frame))
        alone = _outcome(incoming.command_to_world, msg, "uav3", 0.7)
        raw = _outcome(incoming.command_to_world, serialize_message(msg), "uav3", 0.7)
        if isinstance(alone, str):
            assert alone == raw
        else:
            assert alone[0] == raw[0] and np.array_equal(alone[1], raw[1])


def _odometry_cdr(fields: cdr.OdometryFields, order: str, double_align: int, kind: int) -> bytes:
    """An Odometry in another encapsulation (big endian, XCDR2's 4-byte alignment of doubles)."""
    out = bytearray(struct.pack(">H", kind) + b"\0\0")

    def put(fmt: str, *values, align: int) -> None:
        out.extend(b"\0" * (-(len(out) - 4) % align))
        out.extend(struct.pack(order + fmt, *values))

    put("iI", fields.sec, fields.nanosec, align=4)
    for text in (fields.frame_id, fields.child_frame_id):
        raw = text.encode() + b"\0"
        put("I", len(raw), align=4)
        out.extend(raw)
    put("7d", *fields.position, *fields.orientation, align=double_align)
    put("36d", *range(36), align=double_align)
    put("6d", *fields.linear, *fields.angular, align=double_align)
    put("36d", *range(36), align=double_align)
    return bytes(out)


@pytest.mark.parametrize("order,align,kind", [(">", 8, 0x0000), ("<", 4, 0x0007), (">", 4, 0x0006)])
def test_other_encapsulations_are_read_too(order, align, kind):
    for msg in _odometries(30, seed=3):
        reference = cdr.read_odometry(serialize_message(msg))
        again = cdr.read_odometry(_odometry_cdr(reference, order, align, kind))
        assert again[:4] == reference[:4]
        np.testing.assert_array_equal(np.concatenate(again[4:]), np.concatenate(reference[4:]))


def test_bad_bytes_are_a_bad_message_not_a_crash():
    data = serialize_message(next(_odometries(1)))
    for cut in range(len(data)):
        with pytest.raises(BadMessage, match="malformed"):
            incoming.odometry_to_state(data[:cut])
    with pytest.raises(BadMessage, match="malformed"):  # a string length past the end
        incoming.odometry_to_state(data[:12] + b"\xff\xff\xff\x7f" + data[16:])
    with pytest.raises(BadMessage):  # an encapsulation nobody reads: rclpy refuses it too
        incoming.odometry_to_state(b"\x7f\x7f\0\0" + data[4:])
    with pytest.raises(BadMessage, match="malformed"):
        incoming.command_to_world(serialize_message(TwistStamped())[:20], "uav0", 0.0)


@pytest.mark.parametrize("origin,child", [(None, None), ((5.0, -6.0, 1.5), None), (None, "base_link")])
def test_odometry_bytes_deserialise_to_the_odometry_message(origin, child):
    rng = np.random.default_rng(4)
    for k in range(50):
        args = (f"uav{k}", 0.1 * k, rng.normal(0, 500, 2), 100.0, float(rng.uniform(-3, 3)),
                rng.normal(0, 5, 2), float(rng.normal()), origin, child)
        expected = outgoing.to_msg(outgoing.odometry(*args))
        assert deserialize_message(outgoing.to_bytes(outgoing.odometry(*args)), Odometry) == expected


def test_command_bytes_deserialise_to_the_command_message():
    rng = np.random.default_rng(5)
    for k in range(100):
        args = (float(rng.uniform(0, 1e4)), rng.normal(0, 10, 2), FRAMES[k % len(FRAMES)])
        expected = outgoing.to_msg(outgoing.command(*args))
        assert deserialize_message(outgoing.to_bytes(outgoing.command(*args)), TwistStamped) == expected


def _diagnostic_arrays(count: int, seed: int = 6):
    """DiagnosticArrays of 0-3 statuses with 0-8 values, strings of every length mod 4."""
    rng = np.random.default_rng(seed)
    text = lambda: "é" * int(rng.integers(0, 3)) + "x" * int(rng.integers(0, 9))  # noqa: E731
    for k in range(count):
        msg = DiagnosticArray()
        msg.header.stamp.sec = int(rng.integers(0, 2**31 - 1))
        msg.header.stamp.nanosec = int(rng.integers(0, 10**9))
        msg.header.frame_id = FRAMES[k % len(FRAMES)]
        msg.status = [DiagnosticStatus(level=bytes([int(rng.integers(0, 4))]), name=text(), message=text(),
                                       hardware_id=text(),
                                       values=[KeyValue(key=text(), value=text())
                                               for _ in range(int(rng.integers(0, 9)))])
                      for _ in range(k % 4)]
        yield msg


def test_diagnostic_arrays_read_from_bytes_and_written_back_equal_the_message():
    for msg in _diagnostic_arrays(300):
        fields = cdr.read_diagnostic_array(serialize_message(msg))
        h = msg.header
        assert (fields.sec, fields.nanosec, fields.frame_id) == (h.stamp.sec, h.stamp.nanosec, h.frame_id)
        read = [(bytes([s.level]), s.name, s.message, s.hardware_id,
                 [KeyValue(key=k, value=v) for k, v in s.values]) for s in fields.status]
        assert read == [(s.level, s.name, s.message, s.hardware_id, list(s.values)) for s in msg.status]
        assert deserialize_message(cdr.write_diagnostic_array(fields), DiagnosticArray) == msg


def test_sinr_readings_from_bytes_equal_the_readings_from_the_message():
    from uav_interfaces.msg import SinrMeasurement

    rng = np.random.default_rng(7)
    for k in range(200):
        sinr_db = float(rng.normal(0, 10))
        if k % 5 == 0:
            sinr_db = [sinr_db, math.nan, math.inf, 1e300][k % 4]
        args = (f"uav{k}", float(rng.uniform(0, 1e4)), sinr_db, int(rng.integers(0, 12)), rng.normal(0, 500, 2),
                -3.0, -2.2, 100, k)
        msg = outgoing.to_msg(outgoing.sinr(*args))
        if math.isfinite(sinr_db):  # NaN != NaN: such a message compares unequal to itself
            assert deserialize_message(outgoing.to_bytes(outgoing.sinr(*args)), SinrMeasurement) == msg
        assert len(outgoing.to_bytes(outgoing.sinr(*args))) == len(serialize_message(msg))
        assert _outcome(incoming.sinr_from_msg, msg) == _outcome(incoming.sinr_from_msg, serialize_message(msg))


def test_diagnostics_bytes_deserialise_to_the_diagnostics_message():
    rng = np.random.default_rng(9)
    for k in range(100):
        values = {f"key{i}": "é" * i + str(rng.normal()) for i in range(k % 9)}
        args = (float(rng.uniform(-1, 1e4)), f"uav{k}/navigation", f"uav{k}", k % 4, "x" * (k % 5), values)
        assert deserialize_message(outgoing.to_bytes(outgoing.diagnostics(*args)), DiagnosticArray) == \
            outgoing.to_msg(outgoing.diagnostics(*args))


def test_bad_sinr_bytes_are_a_bad_message_not_a_crash():
    data = outgoing.to_bytes(outgoing.sinr("uav3", 1.0, 2.0, 0, (0.0, 0.0), -3.0, -2.0, 100, 10))
    for cut in range(len(data)):
        with pytest.raises(BadMessage, match="malformed"):
            incoming.sinr_from_msg(data[:cut])
    with pytest.raises(BadMessage, match="malformed"):  # a frame id longer than the bytes
        incoming.sinr_from_msg(data[:12] + b"\xff\xff\xff\x0f" + data[16:])
    # labelled XCDR2: read with doubles 4-aligned, or refused (a BadMessage), never a crash
    assert _outcome(incoming.sinr_from_msg, b"\0\x07\0\0" + data[4:]) is not None
