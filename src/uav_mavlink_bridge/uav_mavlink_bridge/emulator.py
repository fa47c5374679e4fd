"""A multicopter as an autopilot presents it over MAVLink, pure (no sockets, no rclpy).

What it emulates, for PX4 or ArduPilot Copter: arming (COMPONENT_ARM_DISARM), mode changes
(DO_SET_MODE and SET_MODE), MAV_CMD_NAV_TAKEOFF, and velocity set-points
(SET_POSITION_TARGET_LOCAL_NED, LOCAL_NED frame, velocity-only or velocity-and-yaw masks), which it
follows with a first-order response of time constant ``tau`` only while armed in OFFBOARD (PX4) or
GUIDED (Copter). When set-points stop for ``setpoint_timeout`` it holds, as PX4's offboard-loss
failsafe (to AUTO.LOITER) and Copter's guided velocity timeout (zero velocity, still GUIDED) do.
PX4 refuses OFFBOARD (and arming in it) unless set-points are streaming; Copter ignores velocity
set-points while landed (take off first) and a set-point during its take-off ends the take-off.
Tilt follows the horizontal acceleration (a multicopter tilts to accelerate).

State is in the local NED frame, whose origin is where the vehicle booted (on the ground: down = 0).
NAV_TAKEOFF's param7 is the altitude above that origin (real PX4 reads it as AMSL; the emulator's
home is at 0 m AMSL, so the two agree here; NaN: PX4's default 2.5 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from uav_mavlink_bridge import modes, setpoints

G = 9.80665
MAX_TILT = math.radians(35.0)
TAKEOFF_DEFAULT_M = 2.5
TAKEOFF_DONE_M = 0.2
FORCE_DISARM = 21196.0
ACCEPTED, TEMPORARILY_REJECTED, DENIED, UNSUPPORTED = (
    mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_TEMPORARILY_REJECTED, mavlink.MAV_RESULT_DENIED,
    mavlink.MAV_RESULT_UNSUPPORTED)


@dataclass(frozen=True)
class EmulatorConfig:
    """The emulated vehicle's autopilot and response."""

    autopilot: str = modes.PX4
    tau: float = 0.3                  # s, first-order velocity time constant
    setpoint_timeout: float = 1.0     # s without set-points before holding (PX4 COM_OF_LOSS_T)
    yaw_rate_max: float = math.radians(90.0)  # rad/s towards a commanded yaw
    climb_rate: float = 2.0           # m/s during NAV_TAKEOFF


@dataclass
class Vehicle:
    """The emulated vehicle's state; ``step`` advances it, the handlers answer MAVLink."""

    config: EmulatorConfig
    armed: bool = False
    custom_mode: int = 0
    position: list = field(default_factory=lambda: [0.0, 0.0, 0.0])   # NED, m
    velocity: list = field(default_factory=lambda: [0.0, 0.0, 0.0])   # NED, m/s
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0                  # NED, rad
    rates: tuple = (0.0, 0.0, 0.0)    # FRD body rates, rad/s
    target_velocity: tuple = (0.0, 0.0, 0.0)
    target_yaw: float | None = None
    last_setpoint_s: float | None = None
    takeoff_altitude: float | None = None
    events: list = field(default_factory=list)  # log lines for the CLI

    def __post_init__(self):
        self.custom_mode = (modes.px4_custom_mode(modes.PX4_MAIN_POSCTL) if self.px4
                            else modes.COPTER_LOITER)

    def start_airborne(self, height: float) -> None:
        """Boot already flying: armed, hovering ``height`` m above the origin, in PX4's AUTO.LOITER or
        Copter's GUIDED (as after a take-off), so a run can start at its altitude."""
        self.armed, self.position[2] = True, -float(height)
        self.custom_mode = modes.hold_custom_mode(modes.PX4) if self.px4 else modes.COPTER_GUIDED

    @property
    def px4(self) -> bool:
        return self.config.autopilot == modes.PX4

    @property
    def landed(self) -> bool:
        return self.position[2] >= 0.0

    @property
    def offboard(self) -> bool:
        return modes.is_offboard(self.config.autopilot, self.custom_mode)

    def streaming(self, now: float) -> bool:
        """Whether set-points arrived within ``setpoint_timeout``."""
        return self.last_setpoint_s is not None and now - self.last_setpoint_s <= self.config.setpoint_timeout

    def _log(self, text: str) -> None:
        self.events.append(text)

    # --- commands ----------------------------------------------------------------------------
    def command_long(self, now: float, command: int, params: tuple) -> int:
        """MAV_RESULT of a COMMAND_LONG (arm/disarm, take-off, set mode)."""
        if command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            return self._arm(now, params[0] >= 0.5, params[1] == FORCE_DISARM)
        if command == mavlink.MAV_CMD_NAV_TAKEOFF:
            return self._takeoff(params[6])
        if command == mavlink.MAV_CMD_DO_SET_MODE:
            return self.set_mode(now, int(params[0]), self._custom_from_params(params))
        self._log(f"command {command}: unsupported")
        return UNSUPPORTED

    def _custom_from_params(self, params: tuple) -> int:
        """DO_SET_MODE: param2 is PX4's main mode (param3 its sub mode) or Copter's mode number."""
        return modes.px4_custom_mode(int(params[1]), int(params[2])) if self.px4 else int(params[1])

    def _arm(self, now: float, arm: bool, force: bool) -> int:
        if not arm:
            if not self.landed and not force:
                self._log("disarm denied: in the air")
                return DENIED
            self.armed, self.takeoff_altitude = False, None
            self._log("disarmed")
            return ACCEPTED
        if self.px4 and self.offboard and not self.streaming(now):
            self._log("arming denied: OFFBOARD without a set-point stream")
            return DENIED
        self.armed = True
        self._log(f"armed in {modes.mode_name(self.config.autopilot, self.custom_mode)}")
        return ACCEPTED

    def _takeoff(self, altitude: float) -> int:
        if not self.armed:
            self._log("take-off denied: disarmed")
            return DENIED
        if not self.px4 and not self.offboard:
            self._log("take-off denied: Copter takes off by command in GUIDED only")
            return DENIED
        if not self.landed and self.takeoff_altitude is None and not self.px4:
            self._log("take-off denied: already flying")
            return DENIED
        self.takeoff_altitude = TAKEOFF_DEFAULT_M if math.isnan(altitude) else float(altitude)
        if self.px4:
            self.custom_mode = modes.px4_custom_mode(modes.PX4_MAIN_AUTO, modes.PX4_SUB_TAKEOFF)
        self._log(f"taking off to {self.takeoff_altitude:.1f} m")
        return ACCEPTED

    def set_mode(self, now: float, base_mode: int, custom_mode: int) -> int:
        """MAV_RESULT of a mode change (DO_SET_MODE or SET_MODE with the custom-mode flag)."""
        if not base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            self._log("set mode denied: custom mode flag not set")
            return DENIED
        name = modes.mode_name(self.config.autopilot, custom_mode)
        if modes.is_offboard(self.config.autopilot, custom_mode) and self.px4 and not self.streaming(now):
            self._log(f"mode {name} rejected: no set-point stream")
            return TEMPORARILY_REJECTED
        self.custom_mode = int(custom_mode)
        self.takeoff_altitude = None  # a mode change ends a take-off
        self._log(f"mode {name}")
        return ACCEPTED

    def setpoint(self, now: float, frame: int, type_mask: int, velocity: tuple, yaw: float) -> str | None:
        """Take a SET_POSITION_TARGET_LOCAL_NED; returns why it is ignored (None: taken)."""
        if frame != setpoints.FRAME:
            return f"frame {frame} unsupported (MAV_FRAME_LOCAL_NED only)"
        if not setpoints.uses_velocity_only(type_mask):
            return f"type mask {type_mask:#06x} is not a velocity set-point"
        if not all(map(math.isfinite, velocity)):
            return "non-finite velocity"
        self.last_setpoint_s = now  # PX4 counts every set-point as the offboard signal
        if not (self.armed and self.offboard):
            return "not armed in " + ("OFFBOARD" if self.px4 else "GUIDED")
        if not self.px4 and self.landed and self.takeoff_altitude is None:
            return "landed: GUIDED velocity needs a take-off first"
        if not self.px4 and self.takeoff_altitude is not None:
            self._log("take-off ended by a velocity set-point")
            self.takeoff_altitude = None
        self.target_velocity = tuple(float(v) for v in velocity)
        self.target_yaw = None if setpoints.yaw_ignored(type_mask) else float(yaw)
        return None

    # --- dynamics ----------------------------------------------------------------------------
    def _velocity_goal(self, now: float) -> tuple[float, float, float]:
        """The velocity the autopilot is trying to fly now (NED)."""
        if not self.armed:
            return (0.0, 0.0, 0.0)
        if self.takeoff_altitude is not None:
            error = self.takeoff_altitude + self.position[2]  # altitude still to climb
            if abs(error) < TAKEOFF_DONE_M:
                self._finish_takeoff()
                return (0.0, 0.0, 0.0)
            return (0.0, 0.0, -max(-self.config.climb_rate, min(self.config.climb_rate, error)))
        if self.offboard and self.last_setpoint_s is not None and not self.streaming(now):
            self._log(f"set-points lost for {now - self.last_setpoint_s:.2f} s: holding"
                      + (" (failsafe to AUTO.LOITER)" if self.px4 else ""))
            if self.px4:
                self.custom_mode = modes.hold_custom_mode(modes.PX4)
            self.last_setpoint_s = None
            self.target_velocity, self.target_yaw = (0.0, 0.0, 0.0), None
        return self.target_velocity if self.offboard else (0.0, 0.0, 0.0)

    def _finish_takeoff(self) -> None:
        self.takeoff_altitude = None
        if self.px4:
            self.custom_mode = modes.hold_custom_mode(modes.PX4)
        self._log(f"take-off done at {-self.position[2]:.1f} m")

    def step(self, now: float, dt: float) -> None:
        """Advance ``dt`` s: exact first-order velocity response, yaw at a bounded rate, tilt."""
        if dt <= 0:
            return
        goal = self._velocity_goal(now)
        decay = math.exp(-dt / self.config.tau)
        old = list(self.velocity)
        for i in range(3):
            self.velocity[i] = goal[i] + (old[i] - goal[i]) * decay
            self.position[i] += goal[i] * dt + (old[i] - goal[i]) * self.config.tau * (1.0 - decay)
        if self.position[2] >= 0.0 and self.velocity[2] >= 0.0:  # on the ground
            self.position[2] = 0.0
            self.velocity = [0.0, 0.0, 0.0]
        old_roll, old_pitch, old_yaw = self.roll, self.pitch, self.yaw
        if self.target_yaw is not None and self.armed and not self.landed:
            turn = math.remainder(self.target_yaw - self.yaw, 2.0 * math.pi)
            limit = self.config.yaw_rate_max * dt
            self.yaw = math.remainder(self.yaw + max(-limit, min(limit, turn)), 2.0 * math.pi)
        an, ae = ((goal[i] - self.velocity[i]) / self.config.tau for i in range(2))
        forward = an * math.cos(self.yaw) + ae * math.sin(self.yaw)
        right = -an * math.sin(self.yaw) + ae * math.cos(self.yaw)
        self.pitch = max(-MAX_TILT, min(MAX_TILT, -math.atan2(forward, G)))
        self.roll = max(-MAX_TILT, min(MAX_TILT, math.atan2(right, G)))
        self.rates = ((self.roll - old_roll) / dt, (self.pitch - old_pitch) / dt,
                      math.remainder(self.yaw - old_yaw, 2.0 * math.pi) / dt)

    # --- telemetry ---------------------------------------------------------------------------
    def heartbeat(self) -> dict:
        """HEARTBEAT fields (less type and autopilot)."""
        status = mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY
        return dict(base_mode=modes.heartbeat_base_mode(self.armed), custom_mode=self.custom_mode,
                    system_status=status)
