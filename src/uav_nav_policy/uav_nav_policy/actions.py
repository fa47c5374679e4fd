"""The state-dependent action space A_t: velocities reachable from the current heading in one step.

Speeds are spaced exponentially up to v_max (fine control near a stop, as in CADRL) and headings
evenly within +-Δt·T_r of the current heading; the last action is a stop (hover, heading kept).
Size: speeds x headings + 1 (5 x 9 + 1 = 46 by default).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ActionSpace:
    """Speed fractions of v_max and heading offsets (rad) within the per-step turn limit."""

    speed_fractions: tuple[float, ...]
    heading_offsets: tuple[float, ...]

    @classmethod
    def build(cls, max_turn_rad: float, speeds: int = 5, headings: int = 9) -> "ActionSpace":
        fractions = (np.exp(np.arange(1, speeds + 1) / speeds) - 1.0) / (np.e - 1.0)
        offsets = np.linspace(-max_turn_rad, max_turn_rad, headings)
        return cls(tuple(float(f) for f in fractions), tuple(float(o) for o in offsets))

    @property
    def size(self) -> int:
        return len(self.speed_fractions) * len(self.heading_offsets) + 1

    def candidates(self, heading: np.ndarray, max_speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Candidate world velocities (..., A, 2) and the headings (..., A) they leave the UAV in."""
        offsets = np.asarray(self.heading_offsets)
        fractions = np.asarray(self.speed_fractions)
        angles = heading[..., None] + offsets                                  # (..., H)
        speed = max_speed[..., None] * fractions                               # (..., S)
        vx = speed[..., :, None] * np.cos(angles)[..., None, :]
        vy = speed[..., :, None] * np.sin(angles)[..., None, :]
        moving = np.stack([vx, vy], axis=-1).reshape(*heading.shape, -1, 2)
        stop = np.zeros(heading.shape + (1, 2))
        velocity = np.concatenate([moving, stop], axis=-2)
        new_heading = np.concatenate(
            [np.broadcast_to(angles[..., None, :], speed.shape + offsets.shape).reshape(*heading.shape, -1),
             heading[..., None]], axis=-1)
        return velocity, new_heading
