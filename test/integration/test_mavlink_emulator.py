"""The MAVLink vehicle emulator as a real process over loopback UDP, driven by a pymavlink peer:
HEARTBEAT fields, telemetry rate, arming, modes, take-off, the first-order velocity response and
its lag, set-points refused unless armed in OFFBOARD/GUIDED, the offboard-loss hold, bad options."""

import math
import time

import pytest

pytest.importorskip("pymavlink")

from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from mavlink_support import Peer, free_udp_port, start_emulator  # noqa: E402
from ros_support import stop  # noqa: E402
from uav_mavlink_bridge import link, modes, setpoints  # noqa: E402


@pytest.fixture
def vehicle(tmp_path, request):
    """(peer, process, log) of an emulator sending to a port the peer listens on."""
    autopilot = getattr(request, "param", "px4")
    port = free_udp_port()
    peer = Peer(f"udpin:127.0.0.1:{port}")
    log = tmp_path / "emulator.log"
    proc = start_emulator(["--url", f"udpout:127.0.0.1:{port}", "--system-id", "3", "--autopilot", autopilot,
                           "--rate-hz", "40", "--tau", "0.3", "--setpoint-timeout", "0.5"], log)
    yield peer, proc, log
    assert stop(proc) == 0, log.read_text()
    peer.close()


def _heartbeat_ok(peer):
    return "HEARTBEAT" in peer.latest and "LOCAL_POSITION_NED" in peer.latest


def _stream(peer, sp):
    return lambda: link.send_setpoint(peer.conn, 3, 0, sp)


def test_px4_heartbeat_telemetry_arm_offboard_and_first_order_response(vehicle):
    peer, proc, log = vehicle
    assert peer.wait(_heartbeat_ok, 15.0), log.read_text()
    hb = peer.latest["HEARTBEAT"]
    assert hb.get_srcSystem() == 3 and hb.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1
    assert (hb.type, hb.autopilot) == (mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4)
    assert hb.base_mode == mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and hb.system_status == mavlink.MAV_STATE_STANDBY
    # Telemetry rate: LOCAL_POSITION_NED and ATTITUDE at about 40 Hz, HEARTBEAT at 1 Hz.
    before = dict(peer.counts)
    peer.pump(2.0)
    rate = (peer.counts["LOCAL_POSITION_NED"] - before["LOCAL_POSITION_NED"]) / 2.0
    beats = peer.counts["HEARTBEAT"] - before["HEARTBEAT"]
    print(f"telemetry {rate:.1f} Hz, {beats} heartbeats in 2 s")
    assert 30.0 <= rate <= 45.0 and 1 <= beats <= 3
    assert peer.counts["ATTITUDE"] >= peer.counts["LOCAL_POSITION_NED"] - 2

    hold = setpoints.hold_setpoint()
    off = modes.offboard_custom_mode(modes.PX4)
    link.send_mode(peer.conn, 3, modes.PX4, off)                          # no set-point stream yet
    assert peer.ack_for(mavlink.MAV_CMD_DO_SET_MODE).result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    peer.pump(1.0, _stream(peer, hold))                                   # stream first, then switch
    link.send_mode(peer.conn, 3, modes.PX4, off)
    assert peer.ack_for(mavlink.MAV_CMD_DO_SET_MODE, every=_stream(peer, hold)).result == mavlink.MAV_RESULT_ACCEPTED
    link.send_arm(peer.conn, 3)
    assert peer.ack_for(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, every=_stream(peer, hold)).result == 0
    assert peer.wait(lambda p: p.latest["HEARTBEAT"].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
                     and modes.is_offboard(modes.PX4, p.latest["HEARTBEAT"].custom_mode), 3.0,
                     every=_stream(peer, hold))
    climb = setpoints.velocity_setpoint((0.0, 0.0, 2.0))
    assert peer.wait(lambda p: p.latest["LOCAL_POSITION_NED"].z < -3.0, 10.0, every=_stream(peer, climb))

    # Step response over the wire: 4 m/s east; velocity reaches 63 % after about tau (+ transport).
    east = setpoints.velocity_setpoint((4.0, 0.0, 0.0))
    t0 = time.monotonic()
    assert peer.wait(lambda p: p.latest["LOCAL_POSITION_NED"].vy >= 4.0 * (1 - math.exp(-1)), 5.0,
                     every=_stream(peer, east))
    lag = time.monotonic() - t0
    print(f"63 % of a 4 m/s step after {lag:.3f} s (tau 0.3 s)")
    assert 0.2 <= lag <= 0.8
    assert peer.wait(lambda p: p.latest["LOCAL_POSITION_NED"].vy > 3.9, 5.0, every=_stream(peer, east))
    pos = peer.latest["LOCAL_POSITION_NED"]
    assert abs(pos.vx) < 0.05 and pos.y > 1.0                             # east in NED is +y
    att = peer.latest["ATTITUDE"]
    assert att.yaw == pytest.approx(math.pi / 2, abs=0.05)               # yaw followed the course

    # Set-points stop: the offboard-loss failsafe holds (AUTO.LOITER) within the timeout.
    assert peer.wait(lambda p: modes.mode_name(modes.PX4, p.latest["HEARTBEAT"].custom_mode) == "AUTO.LOITER",
                     4.0)
    assert peer.wait(lambda p: abs(p.latest["LOCAL_POSITION_NED"].vy) < 0.05, 3.0)
    assert "set-points lost" in log.read_text()


def test_px4_takeoff_command_and_setpoints_refused_unless_offboard(vehicle):
    peer, proc, log = vehicle
    assert peer.wait(_heartbeat_ok, 15.0), log.read_text()
    east = setpoints.velocity_setpoint((4.0, 0.0, 0.0))
    link.send_takeoff(peer.conn, 3, 5.0)
    assert peer.ack_for(mavlink.MAV_CMD_NAV_TAKEOFF).result == mavlink.MAV_RESULT_DENIED    # disarmed
    link.send_arm(peer.conn, 3)
    assert peer.ack_for(mavlink.MAV_CMD_COMPONENT_ARM_DISARM).result == mavlink.MAV_RESULT_ACCEPTED
    link.send_takeoff(peer.conn, 3, 5.0)
    assert peer.ack_for(mavlink.MAV_CMD_NAV_TAKEOFF).result == mavlink.MAV_RESULT_ACCEPTED
    assert peer.wait(lambda p: modes.mode_name(modes.PX4, p.latest["HEARTBEAT"].custom_mode) == "AUTO.TAKEOFF", 3.0)
    assert peer.wait(lambda p: modes.mode_name(modes.PX4, p.latest["HEARTBEAT"].custom_mode) == "AUTO.LOITER",
                     10.0, every=_stream(peer, east))                    # set-points ignored: not OFFBOARD
    pos = peer.latest["LOCAL_POSITION_NED"]
    assert pos.z == pytest.approx(-5.0, abs=0.3) and abs(pos.y) < 0.01
    assert "set-point ignored: not armed in OFFBOARD" in log.read_text()


@pytest.mark.parametrize("vehicle", ["ardupilot"], indirect=True)
def test_ardupilot_guided_arm_takeoff(vehicle):
    peer, proc, log = vehicle
    assert peer.wait(_heartbeat_ok, 15.0), log.read_text()
    hb = peer.latest["HEARTBEAT"]
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.custom_mode == modes.COPTER_LOITER
    link.send_mode(peer.conn, 3, modes.ARDUPILOT, modes.COPTER_GUIDED)
    assert peer.ack_for(mavlink.MAV_CMD_DO_SET_MODE).result == mavlink.MAV_RESULT_ACCEPTED
    link.send_arm(peer.conn, 3)
    assert peer.ack_for(mavlink.MAV_CMD_COMPONENT_ARM_DISARM).result == mavlink.MAV_RESULT_ACCEPTED
    link.send_takeoff(peer.conn, 3, 4.0)
    assert peer.ack_for(mavlink.MAV_CMD_NAV_TAKEOFF).result == mavlink.MAV_RESULT_ACCEPTED
    assert peer.wait(lambda p: p.latest["LOCAL_POSITION_NED"].z < -3.8, 10.0)
    hb = peer.latest["HEARTBEAT"]
    assert hb.custom_mode == modes.COPTER_GUIDED and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    north = setpoints.velocity_setpoint((0.0, 2.0, 0.0))
    assert peer.wait(lambda p: p.latest["LOCAL_POSITION_NED"].vx > 1.9, 5.0, every=_stream(peer, north))
    assert peer.wait(lambda p: abs(p.latest["LOCAL_POSITION_NED"].vx) < 0.05, 4.0)   # guided timeout: hold
    assert peer.latest["HEARTBEAT"].custom_mode == modes.COPTER_GUIDED


@pytest.mark.parametrize("args,needle", [
    (["--url", "bogus"], "--url: connection URL 'bogus' not understood"),
    (["--url", "udpin:203.0.113.1:14540"], "cannot open"),    # not an address of this host
    (["--autopilot", "betaflight"], "invalid choice: 'betaflight'"),
    (["--tau", "-1"], "expected a number > 0"),
    (["--origin", "1,2"], "expected X,Y,Z"),
    (["--airborne", "-5"], "--airborne: expected a height >= 0"),
])
def test_bad_options_are_one_clear_line(tmp_path, args, needle):
    log = tmp_path / "emulator.log"
    proc = start_emulator(args, log)
    assert proc.wait(30) == 2
    text = log.read_text()
    assert needle in text.strip().splitlines()[-1] and "Traceback" not in text, text
