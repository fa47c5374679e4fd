"""The bridge's safety rules and logic without sockets or ROS: speed clamp, geofence, stale
command and lost-link holds, pre-arm checks, the altitude hold, the arm-and-take-off sequence, and
the emulated vehicle's first-order response, modes and failsafe (explicit times, no mocks)."""

import math

import pytest

pytest.importorskip("pymavlink")

from uav_mavlink_bridge import modes, safety, sequence, setpoints  # noqa: E402
from uav_mavlink_bridge.bridge_core import BridgeConfig, BridgeCore  # noqa: E402
from uav_mavlink_bridge.emulator import (ACCEPTED, DENIED, TEMPORARILY_REJECTED,  # noqa: E402
                                         EmulatorConfig, Vehicle)
from uav_msgs_py.scenario import load_scenario  # noqa: E402

from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

AREA = load_scenario("paper").area          # 0..400 x 0..300 m
FENCE = safety.Fence.around(AREA, 5.0)      # -5..405 x -5..305 m


def test_fence_from_the_scenario_area():
    assert (FENCE.x_min, FENCE.x_max, FENCE.y_min, FENCE.y_max) == (-5.0, 405.0, -5.0, 305.0)
    assert FENCE.contains(0.0, 0.0) and FENCE.contains(405.0, 305.0)
    assert not FENCE.contains(405.1, 10.0) and not FENCE.contains(10.0, -5.1)


def test_speed_clamp():
    assert safety.clamp_speed(3.0, 4.0, 10.0) == (3.0, 4.0, None)
    vx, vy, why = safety.clamp_speed(30.0, 40.0, 10.0)
    assert (vx, vy) == pytest.approx((6.0, 8.0)) and why == "speed 50.00 m/s clamped to v_max 10 m/s"


@pytest.mark.parametrize("position,command,expected,side", [
    ((405.0, 100.0), (5.0, 1.0), (0.0, 1.0), "eastward"),     # at the east fence: eastward zeroed
    ((410.0, 100.0), (5.0, 1.0), (0.0, 1.0), "eastward"),     # beyond it too
    ((410.0, 100.0), (-5.0, 1.0), (-5.0, 1.0), None),         # flying back in is allowed
    ((100.0, -6.0), (1.0, -2.0), (1.0, 0.0), "southward"),
    ((-5.0, 305.0), (-1.0, 1.0), (0.0, 0.0), "westward"),     # a corner: both zeroed
    ((404.9, 100.0), (5.0, 0.0), (5.0, 0.0), None),           # inside: untouched
])
def test_geofence_zeroes_outward_components(position, command, expected, side):
    d = safety.decide(command, 0.0, 1.0, position, 10.0, FENCE)
    assert (d.vx, d.vy) == expected
    if side is None:
        assert d.reasons == ()
    else:
        assert any(side in r and r.startswith("geofence") for r in d.reasons), d.reasons


def test_stale_and_missing_commands_hold():
    d = safety.decide(None, 0.0, 1.0, (10.0, 10.0), 10.0, FENCE)
    assert d.hold and d.reasons == ("hold: no cmd_vel received yet",)
    d = safety.decide((3.0, 0.0), 1.2, 1.0, (10.0, 10.0), 10.0, FENCE)
    assert d.hold and "1.20 s old" in d.reasons[0] and "cmd_timeout 1 s" in d.reasons[0]
    d = safety.decide((3.0, 0.0), 0.9, 1.0, (10.0, 10.0), 10.0, FENCE)
    assert (d.vx, d.vy, d.reasons) == (3.0, 0.0, ())
    d = safety.decide((30.0, 0.0), 0.1, 1.0, (404.0, 10.0), 10.0, FENCE)   # clamped, then fenced later
    assert (d.vx, d.vy) == (10.0, 0.0) and "clamped" in d.reasons[0]


def test_prearm_failures():
    ok = safety.prearm_failures(0.5, 0.1, 2.0, (10.0, 10.0), FENCE)
    assert ok == []
    assert safety.prearm_failures(None, None, 2.0, None, FENCE) == [
        "no HEARTBEAT from the autopilot", "no valid LOCAL_POSITION_NED and ATTITUDE stream"]
    stale = safety.prearm_failures(3.0, 2.5, 2.0, (10.0, 10.0), FENCE)
    assert stale[0] == "last HEARTBEAT 3.0 s ago" and "2.5 s ago" in stale[1]
    outside = safety.prearm_failures(0.5, 0.1, 2.0, (500.0, 10.0), FENCE)
    assert len(outside) == 1 and outside[0].startswith("outside the geofence at map (500.0, 10.0)")


def _core(autopilot=modes.PX4, origin=(100.0, 50.0, 0.0)) -> BridgeCore:
    return BridgeCore(BridgeConfig(autopilot, origin, 50.0, 10.0, FENCE, cmd_timeout=1.0, link_timeout=2.0,
                                   climb_rate=1.5))


def _feed(core: BridgeCore, now: float, ned_position=(0.0, 0.0, -50.0), armed=True,
          custom_mode=modes.px4_custom_mode(6)) -> None:
    core.on_heartbeat(now, modes.heartbeat_base_mode(armed), custom_mode, mavlink.MAV_STATE_ACTIVE)
    assert core.on_local_position(now, *ned_position, 1.0, 2.0, 0.0) is None
    assert core.on_attitude(now, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1) is None


def test_core_odometry_in_map_is_origin_plus_local():
    core = _core()
    assert core.odometry(0.0) is None                               # nothing heard yet
    _feed(core, 10.0, ned_position=(3.0, -4.0, -50.0))             # 3 m north, 4 m west, 50 m up
    odom = core.odometry(10.1)
    assert odom.position == (96.0, 53.0, 50.0)
    assert odom.velocity == (2.0, 1.0, -0.0)
    assert odom.yaw == pytest.approx(math.pi / 2)                   # facing north
    assert odom.body_velocity == pytest.approx((1.0, -2.0, 0.0))    # 1 forward (north), 2 to the right
    assert odom.body_rates == (0.0, -0.0, -0.1)


def test_core_refuses_non_finite_telemetry():
    core = _core()
    assert "non-finite" in core.on_local_position(0.0, math.nan, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert "non-finite" in core.on_attitude(0.0, 0.0, math.inf, 0.0, 0.0, 0.0, 0.0)
    assert core.position_s is None and core.attitude_s is None


def test_core_lost_link_stops_odometry_and_holds():
    core = _core()
    _feed(core, 0.0)
    core.on_command(1.5, 5.0, 0.0)
    assert core.odometry(1.9) is not None
    sp, reasons = core.setpoint(1.9)
    assert sp.vn == 0.0 and sp.ve == pytest.approx(5.0) and reasons == ()
    assert core.odometry(2.1) is None                               # link_timeout 2 s
    sp, reasons = core.setpoint(2.1)
    assert sp == setpoints.hold_setpoint() and reasons[0].startswith("hold: link lost: no HEARTBEAT for 2.1 s")
    core.on_heartbeat(2.2, modes.heartbeat_base_mode(True), modes.px4_custom_mode(6), 4)
    assert "LOCAL_POSITION_NED / ATTITUDE" in core.link_problem(2.2)


def test_core_stale_command_and_clamp_in_the_setpoint():
    core = _core()
    _feed(core, 0.0)
    sp, reasons = core.setpoint(0.0)
    assert (sp.vn, sp.ve) == (0.0, 0.0) and reasons == ("hold: no cmd_vel received yet",)
    core.on_command(0.0, 0.0, 30.0)                                 # 30 m/s north
    sp, reasons = core.setpoint(0.5)
    assert (sp.vn, sp.ve) == pytest.approx((10.0, 0.0)) and "clamped to v_max 10" in reasons[0]
    assert sp.type_mask == setpoints.VELOCITY_AND_YAW and sp.yaw == pytest.approx(0.0)
    _feed(core, 1.2)
    sp, reasons = core.setpoint(1.2)
    assert (sp.vn, sp.ve) == (0.0, 0.0) and "cmd_timeout" in reasons[0]


def test_core_geofence_uses_the_map_position():
    core = _core(origin=(400.0, 100.0, 0.0))
    _feed(core, 0.0, ned_position=(0.0, 6.0, -50.0))                # map x = 406 > 405
    core.on_command(0.0, 3.0, 1.0)
    sp, reasons = core.setpoint(0.1)
    assert (sp.vn, sp.ve) == pytest.approx((1.0, 0.0)) and reasons[0].startswith("geofence")


def test_core_altitude_hold_and_airborne_gate():
    core = _core()
    _feed(core, 0.0, ned_position=(0.0, 0.0, 0.0), armed=True)      # on the ground, armed
    assert not core.airborne
    core.on_command(0.0, 5.0, 0.0)
    sp, reasons = core.setpoint(0.1)
    assert (sp.vn, sp.ve, sp.vd) == (0.0, 0.0, -1.5)                # climb at climb_rate, no horizontal
    assert "not airborne" in reasons[0]
    _feed(core, 0.2, ned_position=(0.0, 0.0, -49.2))                # within 1 m of 50 m
    assert core.airborne
    core.on_command(0.2, 5.0, 0.0)
    sp, _ = core.setpoint(0.3)
    assert sp.ve == pytest.approx(5.0) and sp.vd == pytest.approx(-0.8)   # 1/s times 0.8 m
    _feed(core, 0.4, ned_position=(0.0, 0.0, -49.2), armed=False)
    assert not core.airborne


def _view(failures=(), armed=False, offboard=False, airborne=False, streaming=0.0):
    return sequence.View(tuple(failures), armed, offboard, airborne, streaming)


def test_px4_sequence_streams_then_offboard_then_arms():
    seq = sequence.ArmTakeoff(modes.PX4, 50.0)
    assert seq.start(0.0) == "started" and seq.start(0.0).startswith("already running")
    assert seq.step(0.1, _view(failures=["no HEARTBEAT"])) == [] and seq.state == sequence.PREARM
    seq.step(0.2, _view())
    assert seq.state == sequence.WARMUP
    assert seq.step(0.3, _view(streaming=0.5)) == [] and seq.state == sequence.WARMUP
    seq.step(1.0, _view(streaming=1.0))
    assert seq.state == sequence.MODE
    assert seq.step(1.1, _view(streaming=1.1)) == [sequence.Action("mode", modes.px4_custom_mode(6))]
    assert seq.step(1.5, _view(streaming=1.5)) == []                 # not repeated within RETRY_S
    seq.step(1.6, _view(offboard=True))
    assert seq.state == sequence.ARM
    assert seq.step(1.7, _view(offboard=True)) == [sequence.Action("arm")]
    seq.step(2.0, _view(armed=True, offboard=True))
    assert seq.state == sequence.CLIMB and not seq.pauses_setpoints
    seq.step(30.0, _view(armed=True, offboard=True, airborne=True))
    assert seq.state == sequence.DONE and not seq.active


def test_copter_sequence_guided_arm_takeoff_and_pauses_setpoints():
    seq = sequence.ArmTakeoff(modes.ARDUPILOT, 50.0)
    seq.start(0.0)
    seq.step(0.1, _view())
    assert seq.state == sequence.MODE
    assert seq.step(0.2, _view()) == [sequence.Action("mode", modes.COPTER_GUIDED)]
    seq.step(0.3, _view(offboard=True))
    assert seq.step(0.4, _view(offboard=True)) == [sequence.Action("arm")]
    seq.step(0.5, _view(offboard=True, armed=True))
    assert seq.state == sequence.TAKEOFF and seq.pauses_setpoints
    assert seq.step(0.6, _view(offboard=True, armed=True)) == [sequence.Action("takeoff", 50.0)]
    seq.on_ack(True, True, "MAV_RESULT_ACCEPTED")
    seq.step(0.7, _view(offboard=True, armed=True))
    assert seq.state == sequence.CLIMB and seq.pauses_setpoints
    seq.step(30.0, _view(offboard=True, armed=True, airborne=True))
    assert seq.state == sequence.DONE and not seq.pauses_setpoints


def test_sequence_failures_are_explained():
    seq = sequence.ArmTakeoff(modes.PX4, 50.0)
    seq.start(0.0)
    seq.step(31.0, _view(failures=["outside the geofence"]))
    assert seq.state == sequence.FAILED and "outside the geofence" in seq.events[-1]
    seq = sequence.ArmTakeoff(modes.ARDUPILOT, 50.0)
    seq.start(0.0)
    seq.step(0.0, _view())
    sent = sum(len(seq.step(t, _view())) for t in range(1, 10))      # the mode never changes
    assert sent == sequence.TRIES and seq.state == sequence.FAILED
    assert "not confirmed after 5 requests" in seq.events[-1]


# --- the emulated vehicle (pure model) --------------------------------------------------------------

def _fly(vehicle: Vehicle, t0: float, t1: float, dt: float = 0.01, setpoint=None) -> float:
    t = t0
    while t < t1 - 1e-9:
        if setpoint is not None:
            assert vehicle.setpoint(t, setpoints.FRAME, setpoint.type_mask,
                                    (setpoint.vn, setpoint.ve, setpoint.vd), setpoint.yaw) is None
        vehicle.step(t + dt, dt)
        t += dt
    return t


def _airborne_px4(tau=0.3) -> Vehicle:
    v = Vehicle(EmulatorConfig(modes.PX4, tau=tau))
    assert v.command_long(0.0, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1, 0, 0, 0, 0, 0, 0)) == ACCEPTED
    assert v.command_long(0.0, mavlink.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, math.nan, 0, 0, 10.0)) == ACCEPTED
    assert modes.mode_name(modes.PX4, v.custom_mode) == "AUTO.TAKEOFF"
    _fly(v, 0.0, 12.0)
    assert v.position[2] == pytest.approx(-10.0, abs=0.25)
    assert modes.mode_name(modes.PX4, v.custom_mode) == "AUTO.LOITER"
    return v


def test_emulator_first_order_velocity_response():
    v = _airborne_px4(tau=0.3)
    hold = setpoints.hold_setpoint()
    assert "not armed in OFFBOARD" in v.setpoint(12.0, setpoints.FRAME, hold.type_mask, (0, 0, 0), 0)
    assert v.set_mode(12.0, 1, modes.px4_custom_mode(6)) == ACCEPTED    # set-points are streaming
    sp = setpoints.velocity_setpoint((0.0, 4.0, 0.0))                   # 4 m/s north (ENU y)
    t = _fly(v, 12.0, 12.3, setpoint=sp)                                # one time constant
    assert v.velocity[0] == pytest.approx(4.0 * (1 - math.exp(-1)), rel=1e-6)
    _fly(v, t, 14.0, setpoint=sp)                                       # exact: v = v_sp (1 - e^(-t/tau))
    assert v.velocity[0] == pytest.approx(4.0 * (1 - math.exp(-2.0 / 0.3)), rel=1e-6)
    assert v.velocity[1] == pytest.approx(0.0)
    assert v.yaw == pytest.approx(0.0)                                  # already facing north


def test_emulator_refusals_and_failsafe():
    v = Vehicle(EmulatorConfig(modes.PX4))
    assert v.set_mode(0.0, 1, modes.px4_custom_mode(6)) == TEMPORARILY_REJECTED   # no stream
    assert v.command_long(0.0, mavlink.MAV_CMD_NAV_TAKEOFF, (0,) * 6 + (5.0,)) == DENIED  # disarmed
    assert "not a velocity set-point" in v.setpoint(0.0, setpoints.FRAME, 0, (1, 0, 0), 0)
    assert "frame" in v.setpoint(0.0, mavlink.MAV_FRAME_BODY_NED, setpoints.VELOCITY_ONLY, (1, 0, 0), 0)
    assert "non-finite" in v.setpoint(0.0, setpoints.FRAME, setpoints.VELOCITY_ONLY, (math.nan, 0, 0), 0)
    v = _airborne_px4()
    assert v.command_long(12.0, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (0, 0, 0, 0, 0, 0, 0)) == DENIED  # in air
    sp = setpoints.velocity_setpoint((3.0, 0.0, 0.0))
    v.setpoint(12.0, setpoints.FRAME, sp.type_mask, (sp.vn, sp.ve, sp.vd), sp.yaw)
    assert v.set_mode(12.0, 1, modes.px4_custom_mode(6)) == ACCEPTED
    t = _fly(v, 12.0, 14.0, setpoint=sp)
    assert v.velocity[1] == pytest.approx(3.0 * (1 - math.exp(-2.0 / 0.3)), rel=1e-6)
    assert v.yaw == pytest.approx(math.pi / 2, abs=1e-6)                # turned east (yaw follows)
    _fly(v, t, t + 3.0)                                                 # set-points stop
    assert modes.mode_name(modes.PX4, v.custom_mode) == "AUTO.LOITER"
    assert any("set-points lost" in e for e in v.events)
    assert math.hypot(*v.velocity) < 3.0 * math.exp(-1.9 / 0.3)          # decaying since the failsafe


def test_emulator_copter_guided_takeoff():
    v = Vehicle(EmulatorConfig(modes.ARDUPILOT))
    assert v.command_long(0.0, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1, 0, 0, 0, 0, 0, 0)) == ACCEPTED
    assert v.command_long(0.0, mavlink.MAV_CMD_NAV_TAKEOFF, (0,) * 6 + (8.0,)) == DENIED  # not GUIDED
    assert v.command_long(0.0, mavlink.MAV_CMD_DO_SET_MODE, (1, 4, 0, 0, 0, 0, 0)) == ACCEPTED
    sp = setpoints.velocity_setpoint((1.0, 0.0, 0.0))
    assert "take-off first" in v.setpoint(0.0, setpoints.FRAME, sp.type_mask, (sp.vn, sp.ve, sp.vd), sp.yaw)
    assert v.command_long(0.0, mavlink.MAV_CMD_NAV_TAKEOFF, (0,) * 6 + (8.0,)) == ACCEPTED
    _fly(v, 0.0, 10.0)
    assert v.position[2] == pytest.approx(-8.0, abs=0.25)
    assert modes.mode_name(modes.ARDUPILOT, v.custom_mode) == "GUIDED"
    _fly(v, 10.0, 12.0, setpoint=sp)
    assert v.velocity[1] == pytest.approx(1.0 * (1 - math.exp(-2.0 / 0.3)), rel=1e-6)


def test_emulator_boots_airborne_and_the_sequence_only_switches_mode():
    v = Vehicle(EmulatorConfig(modes.PX4))
    v.start_airborne(50.0)
    assert v.armed and v.position[2] == -50.0 and modes.mode_name(modes.PX4, v.custom_mode) == "AUTO.LOITER"
    _fly(v, 0.0, 1.0)
    assert v.position[2] == pytest.approx(-50.0)                      # hovering, not falling
    seq = sequence.ArmTakeoff(modes.PX4, 50.0)
    seq.start(0.0)
    seq.step(0.1, _view(armed=True, airborne=True))                    # PX4: still needs OFFBOARD
    seq.step(1.2, _view(armed=True, airborne=True, streaming=1.1))
    assert seq.step(1.3, _view(armed=True, airborne=True, streaming=1.2))[0].kind == "mode"
    seq.step(1.4, _view(armed=True, offboard=True, airborne=True))
    assert seq.state == sequence.CLIMB
    seq.step(1.5, _view(armed=True, offboard=True, airborne=True))
    assert seq.state == sequence.DONE
    copter = Vehicle(EmulatorConfig(modes.ARDUPILOT))
    copter.start_airborne(50.0)
    assert copter.offboard and copter.armed
    seq = sequence.ArmTakeoff(modes.ARDUPILOT, 50.0)
    seq.start(0.0)
    seq.step(0.1, _view(armed=True, offboard=True, airborne=True))
    assert seq.state == sequence.DONE and "already flying" in seq.events[-1]


def test_core_odometry_carried_to_a_grid_stamp():
    core = _core()
    _feed(core, 10.0, ned_position=(0.0, 0.0, -50.0))              # moving 1 north, 2 east (NED)
    now = core.odometry(10.05)
    ahead = core.odometry(10.05, at=10.1)
    assert ahead.position == pytest.approx((now.position[0] + 0.2, now.position[1] + 0.1, 50.0))
    far = core.odometry(10.05, at=11.0)                            # bounded at MAX_EXTRAPOLATION_S
    assert far.position == pytest.approx((now.position[0] + 0.4, now.position[1] + 0.2, 50.0))
