"""Flight modes of the two autopilots as MAVLink HEARTBEAT fields, pure (no rclpy).

PX4 packs its mode into ``custom_mode``: main mode in bits 16-23, sub mode in bits 24-31
(px4_custom_mode.h); OFFBOARD is main mode 6, AUTO (4) has sub modes TAKEOFF (2) and LOITER (3,
"Hold"). ArduPilot Copter's ``custom_mode`` is the mode number: GUIDED is 4. Either way
``base_mode`` carries MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and, when armed, MAV_MODE_FLAG_SAFETY_ARMED.
"""

from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

PX4, ARDUPILOT = "px4", "ardupilot"
AUTOPILOTS = (PX4, ARDUPILOT)
MAV_AUTOPILOT = {PX4: mavlink.MAV_AUTOPILOT_PX4, ARDUPILOT: mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA}

PX4_MAIN_POSCTL, PX4_MAIN_AUTO, PX4_MAIN_OFFBOARD = 3, 4, 6
PX4_SUB_TAKEOFF, PX4_SUB_LOITER = 2, 3
COPTER_LOITER, COPTER_GUIDED = 5, 4


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """PX4 ``custom_mode`` of a (main, sub) mode pair."""
    return (int(main) << 16) | (int(sub) << 24)


def px4_main_sub(custom_mode: int) -> tuple[int, int]:
    """(main, sub) mode of a PX4 ``custom_mode``."""
    return (int(custom_mode) >> 16) & 0xFF, (int(custom_mode) >> 24) & 0xFF


def offboard_custom_mode(autopilot: str) -> int:
    """``custom_mode`` of the mode that follows external set-points: PX4 OFFBOARD, Copter GUIDED."""
    return px4_custom_mode(PX4_MAIN_OFFBOARD) if autopilot == PX4 else COPTER_GUIDED


def hold_custom_mode(autopilot: str) -> int:
    """``custom_mode`` of the hold mode: PX4 AUTO.LOITER (Hold), Copter LOITER."""
    return px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_LOITER) if autopilot == PX4 else COPTER_LOITER


def is_offboard(autopilot: str, custom_mode: int) -> bool:
    """Whether ``custom_mode`` is the external-set-point mode (PX4 compares the main mode only)."""
    if autopilot == PX4:
        return px4_main_sub(custom_mode)[0] == PX4_MAIN_OFFBOARD
    return int(custom_mode) == COPTER_GUIDED


def mode_name(autopilot: str, custom_mode: int) -> str:
    """A readable mode name for the log."""
    if autopilot == PX4:
        main, sub = px4_main_sub(custom_mode)
        names = {1: "MANUAL", 2: "ALTCTL", 3: "POSCTL", 4: "AUTO", 5: "ACRO", 6: "OFFBOARD",
                 7: "STABILIZED"}
        subs = {1: "READY", 2: "TAKEOFF", 3: "LOITER", 4: "MISSION", 5: "RTL", 6: "LAND"}
        name = names.get(main, f"main{main}")
        return f"{name}.{subs.get(sub, sub)}" if main == PX4_MAIN_AUTO else name
    names = {0: "STABILIZE", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED", 5: "LOITER", 6: "RTL", 9: "LAND",
             17: "BRAKE"}
    return names.get(int(custom_mode), f"mode{int(custom_mode)}")


@dataclass(frozen=True)
class VehicleStatus:
    """What a HEARTBEAT says about the vehicle."""

    armed: bool
    custom_mode: int
    system_status: int

    def offboard(self, autopilot: str) -> bool:
        return is_offboard(autopilot, self.custom_mode)


def heartbeat_status(base_mode: int, custom_mode: int, system_status: int) -> VehicleStatus:
    """The vehicle status a HEARTBEAT's fields encode."""
    return VehicleStatus(bool(base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED), int(custom_mode),
                         int(system_status))


def heartbeat_base_mode(armed: bool) -> int:
    """``base_mode`` an autopilot reports: custom mode enabled, armed flag when armed."""
    flags = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    return flags | mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else flags
