"""SET_POSITION_TARGET_LOCAL_NED velocity set-points: type masks and fields, pure (no rclpy).

The type mask says which fields the autopilot must ignore (POSITION_TARGET_TYPEMASK bits):
``VELOCITY_ONLY`` ignores position, acceleration, yaw and yaw rate, so only vx, vy, vz count.
``VELOCITY_AND_YAW`` also uses yaw: the bridge points the vehicle along its commanded course
(``yaw_follows_velocity``), because the policies' action space is relative to the heading the
odometry reports, as in the simulator, where the heading follows the velocity. A set-point too
slow to define a course (below ``MIN_COURSE_SPEED``) keeps the velocity-only mask: the heading holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from uav_mavlink_bridge import ned

_IGNORE_POSITION = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
                    | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE)
_IGNORE_ACCELERATION = (mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
                        | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE)
_IGNORE_VELOCITY = (mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE
                    | mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE)
VELOCITY_AND_YAW = _IGNORE_POSITION | _IGNORE_ACCELERATION | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
VELOCITY_ONLY = VELOCITY_AND_YAW | mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
FRAME = mavlink.MAV_FRAME_LOCAL_NED
MIN_COURSE_SPEED = 0.2
"""m/s: slower set-points do not command a heading."""


def uses_velocity_only(type_mask: int) -> bool:
    """Whether a received mask commands velocity and nothing but (optionally) yaw: the emulator's
    check (position, acceleration, force and yaw-rate bits all set, velocity bits all clear)."""
    required = _IGNORE_POSITION | _IGNORE_ACCELERATION | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
    return (type_mask & required) == required and not type_mask & (
        _IGNORE_VELOCITY | mavlink.POSITION_TARGET_TYPEMASK_FORCE_SET)


def yaw_ignored(type_mask: int) -> bool:
    return bool(type_mask & mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE)


@dataclass(frozen=True)
class VelocitySetpoint:
    """One SET_POSITION_TARGET_LOCAL_NED's content: NED velocity, yaw (NED, rad) and mask."""

    vn: float
    ve: float
    vd: float
    yaw: float
    type_mask: int

    def fields(self) -> dict:
        """Keyword arguments of pymavlink's ``set_position_target_local_ned_send`` (less the ids)."""
        unused = 0.0  # fields the mask ignores go out as 0, as MAVROS sends them
        return dict(coordinate_frame=FRAME, type_mask=self.type_mask, x=unused, y=unused, z=unused,
                    vx=self.vn, vy=self.ve, vz=self.vd, afx=unused, afy=unused, afz=unused,
                    yaw=self.yaw, yaw_rate=unused)


def velocity_setpoint(velocity_enu: tuple[float, float, float],
                      yaw_follows_velocity: bool = True) -> VelocitySetpoint:
    """The set-point for an ENU velocity (m/s); the heading follows the course when asked."""
    vn, ve, vd = ned.enu_to_ned(*velocity_enu)
    if yaw_follows_velocity and math.hypot(vn, ve) >= MIN_COURSE_SPEED:
        return VelocitySetpoint(vn, ve, vd, math.atan2(ve, vn), VELOCITY_AND_YAW)
    return VelocitySetpoint(vn, ve, vd, 0.0, VELOCITY_ONLY)


def hold_setpoint() -> VelocitySetpoint:
    """Zero velocity, heading held."""
    return VelocitySetpoint(0.0, 0.0, 0.0, 0.0, VELOCITY_ONLY)
