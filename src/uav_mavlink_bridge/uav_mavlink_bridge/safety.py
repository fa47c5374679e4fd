"""The bridge's own safety rules on a velocity command, pure (no rclpy): every change is explained.

In order: a command older than ``cmd_timeout`` (or none yet) becomes a hold (zero velocity); the
speed is clamped to v_max; at or beyond the geofence (the scenario area grown by ``margin`` on
every side) the velocity components pointing outward are zeroed, so the vehicle holds at the
boundary and may still fly back in or along it. The pre-arm checks are here too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Fence:
    """Axis-aligned geofence in ``map`` (ENU, m)."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    @classmethod
    def around(cls, area, margin: float) -> "Fence":
        """The scenario ``area`` (``uav_msgs_py.scenario.Area``) grown by ``margin`` m."""
        return cls(area.x_min - margin, area.x_max + margin, area.y_min - margin, area.y_max + margin)

    def contains(self, x: float, y: float) -> bool:
        return self.x_min <= x <= self.x_max and self.y_min <= y <= self.y_max

    def limit(self, x: float, y: float, vx: float, vy: float) -> tuple[float, float, list[str]]:
        """(vx, vy) with the outward components zeroed at or beyond the fence, and why."""
        reasons = []
        for axis, pos, v, low, high, out_low, out_high in (
                ("x", x, vx, self.x_min, self.x_max, "west", "east"),
                ("y", y, vy, self.y_min, self.y_max, "south", "north")):
            if (pos >= high and v > 0) or (pos <= low and v < 0):
                side, edge = (out_high, high) if v > 0 else (out_low, low)
                reasons.append(f"geofence: at {axis} = {pos:.1f} m (fence {edge:.1f} m), "
                               f"{side}ward {abs(v):.2f} m/s zeroed")
                if axis == "x":
                    vx = 0.0
                else:
                    vy = 0.0
        return vx, vy, reasons


@dataclass(frozen=True)
class Decision:
    """The velocity (ENU x, y, m/s) to fly and the reasons it differs from the command."""

    vx: float
    vy: float
    reasons: tuple[str, ...]

    @property
    def hold(self) -> bool:
        return self.vx == 0.0 and self.vy == 0.0


def clamp_speed(vx: float, vy: float, v_max: float) -> tuple[float, float, str | None]:
    """(vx, vy) scaled down to ``v_max`` if faster, and the reason if it was."""
    speed = math.hypot(vx, vy)
    if speed <= v_max:
        return vx, vy, None
    k = v_max / speed
    return vx * k, vy * k, f"speed {speed:.2f} m/s clamped to v_max {v_max:g} m/s"


def decide(command: tuple[float, float] | None, command_age_s: float, cmd_timeout_s: float,
           position: tuple[float, float], v_max: float, fence: Fence) -> Decision:
    """What to fly for the latest valid ``command`` received ``command_age_s`` ago at ``position``."""
    if command is None:
        return Decision(0.0, 0.0, ("hold: no cmd_vel received yet",))
    if command_age_s > cmd_timeout_s:
        return Decision(0.0, 0.0, (f"hold: last cmd_vel {command_age_s:.2f} s old "
                                   f"(cmd_timeout {cmd_timeout_s:g} s)",))
    vx, vy, why = clamp_speed(float(command[0]), float(command[1]), v_max)
    reasons = [why] if why else []
    vx, vy, fenced = fence.limit(position[0], position[1], vx, vy)
    return Decision(vx, vy, tuple(reasons + fenced))


def prearm_failures(heartbeat_age_s: float | None, position_age_s: float | None, link_timeout_s: float,
                    position: tuple[float, float] | None, fence: Fence) -> list[str]:
    """Why the vehicle must not be armed now (empty: go): a live HEARTBEAT, a live and valid
    position and attitude stream, and the vehicle inside the geofence."""
    failures = []
    if heartbeat_age_s is None or heartbeat_age_s > link_timeout_s:
        failures.append("no HEARTBEAT from the autopilot" if heartbeat_age_s is None
                        else f"last HEARTBEAT {heartbeat_age_s:.1f} s ago")
    if position_age_s is None or position_age_s > link_timeout_s or position is None:
        failures.append("no valid LOCAL_POSITION_NED and ATTITUDE stream" if position_age_s is None
                        else f"last LOCAL_POSITION_NED/ATTITUDE {position_age_s:.1f} s ago")
    elif not fence.contains(*position):
        failures.append(f"outside the geofence at map ({position[0]:.1f}, {position[1]:.1f}) m "
                        f"(fence x {fence.x_min:g}..{fence.x_max:g}, y {fence.y_min:g}..{fence.y_max:g})")
    return failures
