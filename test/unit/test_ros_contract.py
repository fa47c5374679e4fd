"""The ROS contract in uav_msgs_py: topic names, frames, QoS compatibility and message encodings.

No DDS here: messages are built and parsed in process. The ROS-process tests are in
test_ros_stack.py.
"""

import math

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.qos import DurabilityPolicy, ReliabilityPolicy  # noqa: E402

from uav_msgs_py import frames, incoming, outgoing, qos, topics  # noqa: E402
from uav_msgs_py.validation import BadMessage, Throttle, check_stamp  # noqa: E402


def test_namespaces_and_topic_names():
    assert topics.uav_ns(0) == "uav0" and topics.uav_topic(12, topics.ODOM) == "/uav12/odom"
    assert topics.parse_uav_ns("/uav7") == 7 and topics.parse_uav_ns("uav7") == 7
    for bad in ("uav", "uav-1", "uav01", "robot1", "/uav1/x", ""):
        assert topics.parse_uav_ns(bad) is None, bad
    assert topics.parse_uav_topic("/uav3/odom", topics.ODOM) == 3
    assert topics.parse_uav_topic("/uav3/cmd_vel", topics.ODOM) is None
    assert topics.parse_uav_topic("/uav03/odom") is None
    found = topics.uav_topics_in(["/uav10/odom", "/uav2/odom", "/uav2/sinr", "/clock", "/uavx/odom"],
                                 topics.ODOM)
    assert found == {2: "/uav2/odom", 10: "/uav10/odom"}
    with pytest.raises(ValueError):
        topics.uav_ns(-1)


def test_frames():
    assert frames.base_link(4) == frames.base_link("uav4") == "uav4/base_link"
    assert frames.classify("map", "uav4") == frames.WORLD
    assert frames.classify("/map", "uav4") == frames.WORLD
    assert frames.classify("uav4/base_link", "uav4") == frames.BODY
    assert frames.classify("uav5/base_link", "uav4") is None
    assert frames.classify("", "uav4") is None
    assert frames.classify("odom", "uav4") is None
    assert frames.frame_uav_index("uav9/base_link") == 9 and frames.frame_uav_index("map") is None


@pytest.mark.parametrize("yaw", [0.0, 0.3, -1.2, math.pi - 1e-9, 2.5])
def test_quaternion_round_trip_and_body_world_rotation(yaw):
    q = frames.yaw_to_quaternion(yaw)
    assert math.isclose(sum(c * c for c in q), 1.0)
    assert math.isclose(frames.quaternion_to_yaw(*q), yaw, abs_tol=1e-12)
    assert math.isclose(frames.quaternion_to_yaw(*(3.0 * c for c in q)), yaw, abs_tol=1e-12)
    body = frames.rotate(3.0, -4.0, -yaw)            # world -> body
    np.testing.assert_allclose(frames.rotate(*body, yaw), [3.0, -4.0], atol=1e-12)
    # Flying along the heading is pure forward (x) motion in FLU.
    np.testing.assert_allclose(frames.rotate(math.cos(yaw), math.sin(yaw), -yaw), [1, 0], atol=1e-12)


def test_odometry_round_trip_body_twist():
    msg = outgoing.to_msg(outgoing.odometry("uav2", 12.5, (10.0, -3.0), 50.0, 0.7, (6.0, 8.0), 0.1))
    assert msg.header.frame_id == "map" and msg.child_frame_id == "uav2/base_link"
    assert msg.twist.twist.linear.x == pytest.approx(10 * math.cos(math.atan2(8, 6) - 0.7))
    state = incoming.odometry_to_state(msg, "uav2")
    assert state.stamp_s == 12.5
    np.testing.assert_array_equal(state.position, [10.0, -3.0])
    assert state.altitude == 50.0 and state.yaw == pytest.approx(0.7)
    np.testing.assert_allclose(state.velocity, [6.0, 8.0], atol=1e-12)


def test_odometry_with_world_twist_and_bad_odometry():
    msg = outgoing.to_msg(outgoing.odometry("uav2", 1.0, (0.0, 0.0), 50.0, 1.0, (1.0, 2.0)))
    msg.child_frame_id = "map"
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = 1.0, 2.0
    np.testing.assert_array_equal(incoming.odometry_to_state(msg, "uav2").velocity, [1.0, 2.0])
    cases = {
        "nan position": lambda m: setattr(m.pose.pose.position, "x", math.nan),
        "inf twist": lambda m: setattr(m.twist.twist.linear, "y", math.inf),
        "zero quaternion": lambda m: setattr(m.pose.pose.orientation, "w", 0.0),
        "pose frame": lambda m: setattr(m.header, "frame_id", "odom"),
        "other uav child": lambda m: setattr(m, "child_frame_id", "uav3/base_link"),
        "empty child": lambda m: setattr(m, "child_frame_id", ""),
    }
    for name, spoil in cases.items():
        bad = outgoing.to_msg(outgoing.odometry("uav2", 1.0, (0.0, 0.0), 50.0, 0.0, (1.0, 0.0)))
        spoil(bad)
        with pytest.raises(BadMessage):
            incoming.odometry_to_state(bad, "uav2")
        print(name, "refused")


def test_odometry_in_a_local_odom_frame_with_its_announced_origin():
    origin = (120.0, -40.0, 5.0)
    msg = outgoing.to_msg(outgoing.odometry("uav2", 3.0, (130.0, -35.0), 50.0, 0.4, (2.0, 1.0), origin=origin,
                                   child_frame="base_link"))
    assert msg.header.frame_id == "uav2/odom" and msg.child_frame_id == "base_link"
    assert (msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z) == (10.0, 5.0, 45.0)
    frame, announced = incoming.odom_origin_from_msg(outgoing.odom_origin_msg("uav2", 0.0, origin))
    assert frame == frames.odom_frame(2) == "uav2/odom" and announced == origin
    state = incoming.odometry_to_state(msg, "uav2", {frame: announced})
    np.testing.assert_allclose(state.position, [130.0, -35.0])
    assert state.altitude == 50.0
    np.testing.assert_allclose(state.velocity, [2.0, 1.0], atol=1e-12)
    with pytest.raises(BadMessage, match="no origin known"):
        incoming.odometry_to_state(msg, "uav2")
    with pytest.raises(BadMessage, match="pose frame"):   # uav2's local frame on uav3's topic
        incoming.odometry_to_state(msg, "uav3", {frame: announced})
    bad_origin = outgoing.odom_origin_msg("uav2", 0.0, origin)
    bad_origin.transform.rotation.z, bad_origin.transform.rotation.w = 1.0, 0.0
    with pytest.raises(BadMessage, match="identity"):
        incoming.odom_origin_from_msg(bad_origin)


def test_odometry_covariance_is_small_but_not_zero():
    msg = outgoing.to_msg(outgoing.odometry("uav0", 0.0, (0.0, 0.0), 50.0, 0.0, (0.0, 0.0)))
    pose, twist = np.reshape(msg.pose.covariance, (6, 6)), np.reshape(msg.twist.covariance, (6, 6))
    for cov in (pose, twist):
        assert np.all(np.diag(cov) > 0) and np.all(np.diag(cov) <= 1e-3)
        assert np.count_nonzero(cov - np.diag(np.diag(cov))) == 0


def test_commands_in_both_frames():
    yaw = 0.5
    world = outgoing.to_msg(outgoing.command(3.0, (1.0, 2.0), "map"))
    t, v = incoming.command_to_world(world, "uav1", yaw)
    assert t == 3.0 and v.tolist() == [1.0, 2.0]
    body = outgoing.to_msg(outgoing.command(3.0, (2.0, 0.0), "uav1/base_link"))
    _, v = incoming.command_to_world(body, "uav1", yaw)
    np.testing.assert_allclose(v, [2 * math.cos(yaw), 2 * math.sin(yaw)])
    for frame in ("", "base_link", "uav2/base_link", "odom"):
        with pytest.raises(BadMessage):
            incoming.command_to_world(outgoing.to_msg(outgoing.command(3.0, (1.0, 0.0), frame)), "uav1", yaw)
    with pytest.raises(BadMessage):
        incoming.command_to_world(outgoing.to_msg(outgoing.command(3.0, (math.nan, 0.0))), "uav1", yaw)


def test_stamps_are_exact_on_the_step_grid():
    for k in (0, 1, 7, 1001, 123457):
        t = k * 0.5
        assert incoming.from_stamp(outgoing.to_stamp(t)) == t
    s = outgoing.to_stamp(1.999999999999)
    assert (s.sec, s.nanosec) == (2, 0)
    with pytest.raises(ValueError):
        outgoing.to_stamp(-1.0)


def test_sinr_encoding_is_typed_and_exact():
    from uav_interfaces.msg import SinrMeasurement

    value = -2.523456789012345
    msg = outgoing.to_msg(outgoing.sinr("uav3", 4.0, value, 5, (120.0, 30.5), -3.0, -2.2, 100, 8))
    assert isinstance(msg, SinrMeasurement) and msg.header.frame_id == "uav3/base_link"
    assert (msg.sinr_db, msg.threshold_db, msg.serving_gbs, msg.serving_gbs_x, msg.serving_gbs_y) == \
        (value, -3.0, 5, 120.0, 30.5)
    assert (msg.draws, msg.step, msg.source) == (100, 8, SinrMeasurement.SOURCE_MEASURED)
    assert msg.level == SinrMeasurement.LEVEL_MARGINAL  # marginal band [-3, -2.2)
    reading = incoming.sinr_from_msg(msg)
    assert reading.sinr_db == value and reading.serving == 5 and reading.stamp_s == 4.0
    assert outgoing.to_msg(outgoing.sinr("uav3", 0, -5.0, 0, (0, 0), -3.0, -2.2, 1, 0)).level == \
        SinrMeasurement.LEVEL_DISCONNECTED
    assert outgoing.to_msg(outgoing.sinr("uav3", 0, 5.0, 0, (0, 0), -3.0, -2.2, 1, 0)).level == SinrMeasurement.LEVEL_OK
    msg.sinr_db = math.nan
    with pytest.raises(BadMessage):
        incoming.sinr_from_msg(msg)


def test_outcomes_round_trip():
    from uav_interfaces.msg import UavOutcome

    from uav_msgs_py.outcomes import Outcome, OutcomeRow

    rows = [OutcomeRow(0, Outcome.SUCCESS, 12.25, 11.0), OutcomeRow(1, Outcome.FLYING, math.nan, 9.0),
            OutcomeRow(2, Outcome.COLLISION, 3.5, 20.0)]
    msg = outgoing.outcomes_msg(5.0, rows)
    back = incoming.outcomes_from_msg(msg)
    assert [back[i].outcome for i in range(3)] == [Outcome.SUCCESS, Outcome.FLYING, Outcome.COLLISION]
    assert Outcome.from_label("stuck") is Outcome.STUCK and Outcome.STUCK.label == "stuck"
    with pytest.raises(ValueError, match="unknown outcome 'lost'"):
        Outcome.from_label("lost")
    assert back[0].end_time_s == 12.25 and math.isnan(back[1].end_time_s)
    assert [u.outcome for u in msg.uavs] == [UavOutcome.SUCCESS, UavOutcome.FLYING, UavOutcome.COLLISION]
    assert {o.name: o.value for o in Outcome} == {o.name: getattr(UavOutcome, o.name) for o in Outcome}
    for garble in (lambda m: setattr(m.uavs[0], "outcome", 9), lambda m: setattr(m.uavs[1], "ns", "uav"),
                   lambda m: setattr(m.uavs[2], "straight_time_s", math.inf),
                   lambda m: m.uavs.append(UavOutcome(ns="uav0"))):
        bad = outgoing.outcomes_msg(5.0, rows)
        garble(bad)
        with pytest.raises(BadMessage):
            incoming.outcomes_from_msg(bad)


def test_gbs_goal_and_grid_messages():
    xy = np.array([[1.0, 2.0], [30.0, 40.0]])
    msg = outgoing.gbs_msg(0.0, xy, 32.0)
    assert msg.poses[1].position.z == 32.0
    np.testing.assert_array_equal(incoming.gbs_from_msg(msg), xy)
    goal = outgoing.goal_msg(0.0, (5.0, 6.0), 50.0)
    np.testing.assert_array_equal(incoming.goal_from_msg(goal), [5.0, 6.0])
    goal.header.frame_id = "world"
    with pytest.raises(BadMessage):
        incoming.goal_from_msg(goal)
    covered = np.array([[True, False, True], [False, False, True]])
    grid = outgoing.occupancy_grid(0.0, -1.0, -2.0, 2.0, covered)
    assert (grid.info.width, grid.info.height) == (3, 2)
    assert list(grid.data) == [0, 100, 0, 100, 100, 0]


def test_qos_profiles_follow_the_compatibility_rules():
    assert qos.SENSOR_SUB.reliability == ReliabilityPolicy.BEST_EFFORT  # accepts PX4 / MAVROS
    assert qos.SENSOR_PUB.reliability == ReliabilityPolicy.RELIABLE     # reaches every subscriber
    assert qos.COMMAND.reliability == ReliabilityPolicy.RELIABLE
    assert qos.LATCHED.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos.LATCHED.reliability == ReliabilityPolicy.RELIABLE
    for profile in (qos.SENSOR_SUB, qos.SENSOR_PUB, qos.COMMAND):
        assert profile.durability == DurabilityPolicy.VOLATILE


def test_stamp_checks_and_throttle():
    check_stamp(10.0, 10.0, 1.0, 2.0)
    check_stamp(10.9, 10.0, 1.0, 2.0)
    with pytest.raises(BadMessage, match="future"):
        check_stamp(11.5, 10.0, 1.0, 2.0)
    with pytest.raises(BadMessage, match="old"):
        check_stamp(7.5, 10.0, 1.0, 2.0)
    now = [0.0]
    out = []
    throttle = Throttle(out.append, period_s=5.0, clock=lambda: now[0])
    for _ in range(10):
        throttle.report("a", "bad a")
    throttle.report("b", "bad b")
    now[0] = 6.0
    throttle.report("a", "bad a")
    assert out == ["bad a", "bad b", "bad a (9 more suppressed)"]
    assert throttle.counts == {"a": 11, "b": 1}
