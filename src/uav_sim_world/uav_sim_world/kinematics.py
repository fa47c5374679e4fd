"""UAV kinematics of (P3.d) under the speed limit (P1.d) and the rotation limit (P1.e)."""

from __future__ import annotations

import numpy as np

from uav_msgs_py.geometry import wrap_angle

STOP_SPEED_MPS = 1e-6
"""Commands slower than this are a stop: the UAV hovers and keeps its heading."""


def apply_limits(command: np.ndarray, heading: np.ndarray, max_speed: np.ndarray | float,
                 max_turn_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Clip commanded world velocities (..., 2) to v_max and to a heading change of max_turn_rad.

    Returns the executed velocity and the new heading. A non-finite command is treated as a stop.
    """
    command = np.where(np.isfinite(command).all(axis=-1, keepdims=True), command, 0.0)
    speed = np.minimum(np.hypot(command[..., 0], command[..., 1]), max_speed)
    moving = speed > STOP_SPEED_MPS
    wanted = np.arctan2(command[..., 1], command[..., 0])
    turn = np.clip(wrap_angle(wanted - heading), -max_turn_rad, max_turn_rad)
    new_heading = np.where(moving, wrap_angle(heading + turn), heading)
    speed = np.where(moving, speed, 0.0)
    velocity = np.stack([speed * np.cos(new_heading), speed * np.sin(new_heading)], axis=-1)
    return velocity, new_heading
