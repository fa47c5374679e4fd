"""uav_mavlink_bridge's pure conversions on known vectors: NED/FRD <-> ENU/FLU, the
SET_POSITION_TARGET_LOCAL_NED type masks, PX4 modes, connection URLs and the PX4 uXRCE-DDS
messages as dicts. No sockets, no ROS."""

import math

import pytest

pytest.importorskip("pymavlink")

from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from uav_mavlink_bridge import link, modes, ned, setpoints  # noqa: E402
from uav_msgs_py import frames  # noqa: E402

HALF_PI = 0.5 * math.pi


def approx(values, expected, tol=1e-12):
    assert len(values) == len(expected)
    for v, e in zip(values, expected):
        assert v == pytest.approx(e, abs=tol), (values, expected)


def test_world_vectors_ned_to_enu_and_back():
    assert ned.ned_to_enu(1.0, 2.0, -3.0) == (2.0, 1.0, 3.0)     # north 1, east 2, 3 m up
    assert ned.enu_to_ned(2.0, 1.0, 3.0) == (1.0, 2.0, -3.0)
    assert ned.ned_to_enu(0.0, 0.0, 5.0) == (0.0, 0.0, -5.0)     # 5 m below the origin
    for v in ((1.5, -2.0, 0.3), (0.0, 7.0, -1.0)):
        assert ned.enu_to_ned(*ned.ned_to_enu(*v)) == v


def test_body_vectors_frd_to_flu():
    assert ned.frd_to_flu(1.0, 2.0, 3.0) == (1.0, -2.0, -3.0)   # right -> minus left, down -> minus up
    assert ned.flu_to_frd(*ned.frd_to_flu(0.4, -0.5, 0.6)) == (0.4, -0.5, 0.6)


@pytest.mark.parametrize("yaw_ned,yaw_enu", [
    (0.0, HALF_PI),              # facing north
    (HALF_PI, 0.0),              # facing east
    (math.pi, -HALF_PI),         # facing south
    (-HALF_PI, math.pi),         # facing west
    (math.radians(30), math.radians(60)),
])
def test_yaw_ned_to_enu(yaw_ned, yaw_enu):
    assert ned.yaw_ned_to_enu(yaw_ned) == pytest.approx(yaw_enu, abs=1e-12)
    assert ned.yaw_enu_to_ned(ned.yaw_ned_to_enu(yaw_ned)) == pytest.approx(ned.wrap_angle(yaw_ned), abs=1e-12)


def test_level_attitude_quaternions():
    # Facing north in NED = ENU yaw pi/2: the quaternion is a rotation by pi/2 about z (up).
    approx(ned.attitude_to_enu_quaternion(0.0, 0.0, 0.0), (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)))
    # Facing east in NED = ENU yaw 0: the identity.
    approx(ned.attitude_to_enu_quaternion(0.0, 0.0, HALF_PI), (0.0, 0.0, 0.0, 1.0))
    for yaw in (0.0, 0.4, -2.0, 3.0):
        q = ned.attitude_to_enu_quaternion(0.0, 0.0, yaw)
        assert frames.quaternion_to_yaw(*q) == pytest.approx(ned.yaw_ned_to_enu(yaw), abs=1e-12)


def test_tilted_attitude_axes():
    """Nose up 10 deg facing east: the body x axis points east and up; a right roll drops the right
    wing, so the body y axis (left) points up."""
    pitch = math.radians(10)
    q = ned.attitude_to_enu_quaternion(0.0, pitch, HALF_PI)
    approx(ned.rotate_body_to_world(q, (1.0, 0.0, 0.0)), (math.cos(pitch), 0.0, math.sin(pitch)))
    roll = math.radians(20)
    q = ned.attitude_to_enu_quaternion(roll, 0.0, 0.0)           # facing north, right wing down
    approx(ned.rotate_body_to_world(q, (0.0, 1.0, 0.0)), (-math.cos(roll), 0.0, math.sin(roll)))
    approx(ned.rotate_body_to_world(q, (1.0, 0.0, 0.0)), (0.0, 1.0, 0.0))
    # The same attitude as ROS Euler angles (roll, -pitch, pi/2 - yaw).
    r, p, y = 0.2, -0.15, 1.1
    q1 = ned.attitude_to_enu_quaternion(r, p, y)
    m = ned._matrix_from_euler(r, -p, HALF_PI - y)
    approx(q1, ned._quaternion_from_matrix(m))
    # world -> body -> world is the identity
    v = (1.0, -2.0, 0.5)
    approx(ned.rotate_body_to_world(q1, ned.rotate_world_to_body(q1, v)), v)


def test_px4_quaternion_equals_the_euler_route():
    r, p, y = 0.1, 0.2, -0.7
    m = ned._matrix_from_euler(r, p, y)
    x, qy, z, w = ned._quaternion_from_matrix(m)       # the FRD -> NED quaternion
    approx(ned.ned_quaternion_to_enu(w, x, qy, z), ned.attitude_to_enu_quaternion(r, p, y))
    with pytest.raises(ValueError):
        ned.ned_quaternion_to_enu(0.0, 0.0, 0.0, 0.0)


def test_velocity_only_type_mask_from_pymavlink_bits():
    ignore = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
              | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
              | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
              | mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)
    assert setpoints.VELOCITY_ONLY == ignore == 0b110111000111 == 3527
    assert setpoints.VELOCITY_AND_YAW == ignore & ~mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE == 2503
    for bit in (mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE, mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE,
                mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE, mavlink.POSITION_TARGET_TYPEMASK_FORCE_SET):
        assert not setpoints.VELOCITY_ONLY & bit
    assert setpoints.uses_velocity_only(setpoints.VELOCITY_ONLY)
    assert setpoints.uses_velocity_only(setpoints.VELOCITY_AND_YAW)
    assert not setpoints.uses_velocity_only(0)                                   # position too
    assert not setpoints.uses_velocity_only(setpoints.VELOCITY_ONLY | mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE)
    assert setpoints.FRAME == mavlink.MAV_FRAME_LOCAL_NED == 1


def test_velocity_setpoints():
    sp = setpoints.velocity_setpoint((2.0, 1.0, 0.5))          # ENU: 2 east, 1 north, climbing 0.5
    assert (sp.vn, sp.ve, sp.vd) == (1.0, 2.0, -0.5)
    assert sp.type_mask == setpoints.VELOCITY_AND_YAW
    assert sp.yaw == pytest.approx(math.atan2(2.0, 1.0))      # NED course: clockwise from north
    east = setpoints.velocity_setpoint((3.0, 0.0, 0.0))
    assert east.yaw == pytest.approx(HALF_PI)
    assert setpoints.velocity_setpoint((2.0, 1.0, 0.0), yaw_follows_velocity=False).type_mask == setpoints.VELOCITY_ONLY
    slow = setpoints.velocity_setpoint((0.05, 0.05, 1.0))      # too slow for a course: heading held
    assert slow.type_mask == setpoints.VELOCITY_ONLY and slow.vd == -1.0
    hold = setpoints.hold_setpoint()
    assert (hold.vn, hold.ve, hold.vd, hold.type_mask) == (0.0, 0.0, 0.0, setpoints.VELOCITY_ONLY)
    f = sp.fields()
    assert f["coordinate_frame"] == mavlink.MAV_FRAME_LOCAL_NED and f["type_mask"] == sp.type_mask
    assert (f["vx"], f["vy"], f["vz"]) == (1.0, 2.0, -0.5)
    msg = mavlink.MAVLink_set_position_target_local_ned_message(0, 1, 1, **f)   # packs: valid fields
    assert msg.type_mask == setpoints.VELOCITY_AND_YAW


def test_px4_and_copter_modes():
    assert modes.px4_custom_mode(6) == 6 << 16 == modes.offboard_custom_mode(modes.PX4)
    assert modes.px4_main_sub(modes.px4_custom_mode(4, 3)) == (4, 3)
    assert modes.mode_name(modes.PX4, modes.px4_custom_mode(4, 3)) == "AUTO.LOITER"
    assert modes.is_offboard(modes.PX4, modes.px4_custom_mode(6))
    assert not modes.is_offboard(modes.PX4, modes.px4_custom_mode(3))
    assert modes.offboard_custom_mode(modes.ARDUPILOT) == 4 and modes.mode_name(modes.ARDUPILOT, 4) == "GUIDED"
    assert not modes.is_offboard(modes.ARDUPILOT, 5)
    armed = modes.heartbeat_status(modes.heartbeat_base_mode(True), 4, 4)
    assert armed.armed and armed.offboard(modes.ARDUPILOT)
    assert not modes.heartbeat_status(modes.heartbeat_base_mode(False), 4, 3).armed
    assert modes.MAV_AUTOPILOT == {"px4": 12, "ardupilot": 3}


@pytest.mark.parametrize("url,device,baud", [
    ("udpin:127.0.0.1:14540", "udpin:127.0.0.1:14540", None),
    ("udpin://0.0.0.0:14540", "udpin:0.0.0.0:14540", None),
    ("udp://:14540", "udpin:0.0.0.0:14540", None),
    ("udpout:127.0.0.1:14550", "udpout:127.0.0.1:14550", None),
    ("tcp:127.0.0.1:5760", "tcp:127.0.0.1:5760", None),
    ("/dev/ttyACM0:57600", "/dev/ttyACM0", 57600),
    ("/dev/ttyUSB0,921600", "/dev/ttyUSB0", 921600),
    ("serial:///dev/ttyAMA0:921600", "/dev/ttyAMA0", 921600),
    ("/dev/ttyACM0", "/dev/ttyACM0", 57600),
])
def test_connection_urls(url, device, baud):
    assert link.parse_url(url) == link.LinkAddress(device, baud)


@pytest.mark.parametrize("url", ["", "udpin:1.2.3.4", "http://x:80", "udpout::14550", "udpin:h:99999",
                                 "/dev/ttyACM0:1234", "udpin:127.0.0.1:abc"])
def test_bad_connection_urls_are_one_line_errors(url):
    with pytest.raises(link.LinkError) as info:
        link.parse_url(url)
    assert "\n" not in str(info.value) and repr(url) in str(info.value)
