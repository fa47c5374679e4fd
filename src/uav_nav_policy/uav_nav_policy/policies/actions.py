"""The state-dependent action space A_t: velocities reachable from the current heading in one step.

Speeds are spaced exponentially up to v_max (fine control near a stop, as in CADRL) and headings
evenly within +-Δt·T_r of the current heading; the last action is a stop (hover, heading kept).
Size: speeds x headings + 1 (5 x 9 + 1 = 46 by default).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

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

    @cached_property
    def _arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Heading offsets (H,), speed fractions (S,) and, for each action, the column of
        [heading + offsets, heading] it leaves the UAV in (built once: every decision asks)."""
        offsets, fractions = np.asarray(self.heading_offsets), np.asarray(self.speed_fractions)
        column = np.append(np.tile(np.arange(offsets.size), fractions.size), offsets.size)
        return offsets, fractions, column

    def candidates(self, heading: np.ndarray, max_speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Candidate world velocities (..., A, 2) and the headings (..., A) they leave the UAV in."""
        offsets, fractions, column = self._arrays
        angles = heading[..., None] + offsets                                  # (..., H)
        speed = max_speed[..., None] * fractions                               # (..., S)
        lead, moving = heading.shape, fractions.size * offsets.size
        velocity = np.zeros(lead + (moving + 1, 2))  # the last row: the stop
        velocity[..., :moving, 0] = (speed[..., :, None] * np.cos(angles)[..., None, :]).reshape(*lead, moving)
        velocity[..., :moving, 1] = (speed[..., :, None] * np.sin(angles)[..., None, :]).reshape(*lead, moving)
        new_heading = np.concatenate([angles, heading[..., None]], axis=-1)[..., column]
        return velocity, new_heading
