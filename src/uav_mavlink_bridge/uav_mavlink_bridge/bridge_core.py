"""The bridge's logic without ROS or sockets: vehicle state from MAVLink, odometry in ENU/FLU,
the velocity set-point to stream, link health. ``bridge_node`` is its thin ROS adapter.

Set-points: the horizontal velocity is the latest valid command after the safety rules
(``safety.decide``: stale hold, v_max clamp, geofence), or zero until the vehicle is airborne at
the take-off altitude; the vertical velocity holds the take-off altitude (map z) with a
proportional term bounded by ``climb_rate``, which is also how PX4 climbs in OFFBOARD. Flight is
planar at H_V, as everywhere in this stack. While the link is lost (no HEARTBEAT or no position /
attitude for ``link_timeout``) odometry stops and the set-point is a hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uav_mavlink_bridge import ned, safety, setpoints
from uav_mavlink_bridge.modes import VehicleStatus, heartbeat_status

ALTITUDE_GAIN = 1.0
"""1/s: vertical speed per metre of altitude error."""
AIRBORNE_TOLERANCE_M = 1.0
"""Within this of the take-off altitude the vehicle counts as airborne (commands are flown)."""
LANDED_HEIGHT_M = 0.3
"""Below this height above the origin, disarmed or not, the vehicle counts as on the ground."""
MAX_EXTRAPOLATION_S = 0.2
"""At most this far (s) is a position carried forward or back to an odometry stamp."""
MIN_TAKEOFF_HEIGHT_M = AIRBORNE_TOLERANCE_M + LANDED_HEIGHT_M
"""The take-off altitude must clear the origin by this much for the airborne test to mean anything."""


@dataclass(frozen=True)
class BridgeConfig:
    autopilot: str
    origin: tuple[float, float, float]       # map ENU of the vehicle's local origin, m
    takeoff_altitude: float                  # map z to fly at, m
    v_max: float
    fence: safety.Fence
    cmd_timeout: float
    link_timeout: float
    climb_rate: float
    yaw_follows_velocity: bool = True

    @property
    def takeoff_height(self) -> float:
        """The take-off altitude above the local origin, m."""
        return self.takeoff_altitude - self.origin[2]


@dataclass(frozen=True)
class VehiclePose:
    """The vehicle's full 3-D state in ROS frames (pose in ``map``, twist in the body, FLU), as
    its Odometry message carries it; ``uav_msgs_py.odometry.OdomState`` is the planar state every
    navigator core reads back from that message."""

    position: tuple[float, float, float]      # map ENU, m
    orientation: tuple[float, float, float, float]  # ENU/FLU quaternion (x, y, z, w)
    yaw: float                                # ENU heading, rad
    velocity: tuple[float, float, float]      # world ENU, m/s
    body_velocity: tuple[float, float, float]  # FLU, m/s
    body_rates: tuple[float, float, float]    # FLU, rad/s


class BridgeCore:
    """Everything the bridge knows about its vehicle and its command."""

    def __init__(self, config: BridgeConfig):
        self.config = config
        self.status: VehicleStatus | None = None
        self.heartbeat_s: float | None = None
        self.position_s: float | None = None
        self.attitude_s: float | None = None
        self.local_position = (0.0, 0.0, 0.0)   # NED
        self.local_velocity = (0.0, 0.0, 0.0)   # NED
        self.attitude = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # roll, pitch, yaw, rollspeed, pitchspeed, yawspeed
        self.command: tuple[float, float] | None = None
        self.command_s = 0.0
        self.airborne = False

    # --- inputs ------------------------------------------------------------------------------
    def on_heartbeat(self, now: float, base_mode: int, custom_mode: int, system_status: int) -> None:
        self.status = heartbeat_status(base_mode, custom_mode, system_status)
        self.heartbeat_s = now
        if not self.status.armed:
            self.airborne = False

    def on_local_position(self, now: float, x: float, y: float, z: float, vx: float, vy: float,
                          vz: float) -> str | None:
        """Take a LOCAL_POSITION_NED; returns why it was refused (None: taken)."""
        if not all(map(math.isfinite, (x, y, z, vx, vy, vz))):
            return f"LOCAL_POSITION_NED refused: non-finite value in {(x, y, z, vx, vy, vz)!r}"
        self.local_position, self.local_velocity, self.position_s = (x, y, z), (vx, vy, vz), now
        height = self.height
        armed = self.status is not None and self.status.armed
        if height < LANDED_HEIGHT_M or not armed:
            self.airborne = False
        elif height >= self.config.takeoff_height - AIRBORNE_TOLERANCE_M:
            self.airborne = True
        return None

    def on_attitude(self, now: float, roll: float, pitch: float, yaw: float, rollspeed: float,
                    pitchspeed: float, yawspeed: float) -> str | None:
        """Take an ATTITUDE; returns why it was refused (None: taken)."""
        values = (roll, pitch, yaw, rollspeed, pitchspeed, yawspeed)
        if not all(map(math.isfinite, values)):
            return f"ATTITUDE refused: non-finite value in {values!r}"
        self.attitude, self.attitude_s = values, now
        return None

    def on_command(self, now: float, vx: float, vy: float) -> None:
        """A validated world (ENU) velocity command."""
        self.command, self.command_s = (float(vx), float(vy)), now

    # --- derived state -----------------------------------------------------------------------
    @property
    def height(self) -> float:
        """Height above the local origin, m."""
        return -self.local_position[2]

    @property
    def yaw_enu(self) -> float:
        """ENU heading from the last ATTITUDE, rad (north, pi/2, before any)."""
        return ned.yaw_ned_to_enu(self.attitude[2])

    def map_position(self) -> tuple[float, float, float]:
        x, y, z = ned.ned_to_enu(*self.local_position)
        ox, oy, oz = self.config.origin
        return (ox + x, oy + y, oz + z)

    def link_problem(self, now: float) -> str | None:
        """Why the link counts as lost now (None: it is up)."""
        timeout = self.config.link_timeout
        if self.heartbeat_s is None:
            return "no HEARTBEAT from the autopilot yet"
        if now - self.heartbeat_s > timeout:
            return f"no HEARTBEAT for {now - self.heartbeat_s:.1f} s (link_timeout {timeout:g} s)"
        if self.position_s is None or self.attitude_s is None:
            return "no LOCAL_POSITION_NED and ATTITUDE yet"
        oldest = now - min(self.position_s, self.attitude_s)
        if oldest > timeout:
            return f"no LOCAL_POSITION_NED / ATTITUDE for {oldest:.1f} s (link_timeout {timeout:g} s)"
        return None

    def prearm_failures(self, now: float) -> list[str]:
        """Why arming must wait (see ``safety.prearm_failures``)."""
        hb_age = None if self.heartbeat_s is None else now - self.heartbeat_s
        stream = None if self.position_s is None or self.attitude_s is None else \
            now - min(self.position_s, self.attitude_s)
        position = None if stream is None else self.map_position()[:2]
        return safety.prearm_failures(hb_age, stream, self.config.link_timeout, position, self.config.fence)

    # --- outputs -----------------------------------------------------------------------------
    def setpoint(self, now: float) -> tuple[setpoints.VelocitySetpoint, tuple[str, ...]]:
        """The set-point to stream now and the reasons it differs from the latest command."""
        problem = self.link_problem(now)
        if problem is not None:
            return setpoints.hold_setpoint(), (f"hold: link lost: {problem}",)
        if self.airborne:
            x, y, _ = self.map_position()
            decision = safety.decide(self.command, now - self.command_s, self.config.cmd_timeout,
                                     (x, y), self.config.v_max, self.config.fence)
            vx, vy, reasons = decision.vx, decision.vy, decision.reasons
        else:
            vx, vy = 0.0, 0.0
            reasons = (f"hold: not airborne at the take-off altitude yet (height {self.height + 0.0:.1f} of "
                       f"{self.config.takeoff_height:.1f} m)",)
        error = self.config.takeoff_height - self.height
        climb = max(-self.config.climb_rate, min(self.config.climb_rate, ALTITUDE_GAIN * error))
        return setpoints.velocity_setpoint((vx, vy, climb), self.config.yaw_follows_velocity), reasons

    def odometry(self, now: float, at: float | None = None) -> VehiclePose | None:
        """The vehicle's state in ROS frames, or None while the link is lost. ``at`` (steady s, within
        ``MAX_EXTRAPOLATION_S`` of the last LOCAL_POSITION_NED) moves the position there at the
        measured velocity, so bridges can publish on a common time grid."""
        if self.link_problem(now) is not None:
            return None
        roll, pitch, yaw, p, q, r = self.attitude
        orientation = ned.attitude_to_enu_quaternion(roll, pitch, yaw)
        velocity = ned.ned_to_enu(*self.local_velocity)
        lead = 0.0 if at is None else max(-MAX_EXTRAPOLATION_S, min(MAX_EXTRAPOLATION_S, at - self.position_s))
        position = tuple(x + v * lead for x, v in zip(self.map_position(), velocity))
        return VehiclePose(position, orientation, ned.yaw_ned_to_enu(yaw), velocity,
                          ned.rotate_world_to_body(orientation, velocity), ned.frd_to_flu(p, q, r))
