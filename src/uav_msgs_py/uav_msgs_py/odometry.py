"""One odometry sample, the one type every node and core holds it in (pure): map-frame position,
world ENU velocity and yaw, with the altitude and child frame its message carried."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class OdomState:
    """A UAV's state at ``stamp_s`` (sim clock) from its odometry."""

    stamp_s: float
    position: np.ndarray   # (2,) x, y in map, m
    velocity: np.ndarray   # (2,) world ENU, m/s
    yaw: float             # ENU heading, rad
    altitude: float = 0.0  # m
    child_frame: str = ""
