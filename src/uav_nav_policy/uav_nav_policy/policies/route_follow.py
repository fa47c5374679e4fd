"""Fly a coverage-aware route at full speed, timing each gap to the connectivity checks.

The rule the privileged oracle flies on the true coverage map (``uav_harness.planner``), and the
learned navigator's ``planner: routes`` on the coverage its own SINR network predicts
(``RltcwPolicy``): head for the neighbouring point that shortens the remaining route most, and,
in coverage, hover while the next check instant would fall in a gap that a crossing started
right after a check could clear. ORCA turns these preferred velocities into collision-free ones.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from uav_msgs_py.observation import Observation

LOOKAHEAD_M = 10.0
"""How far ahead the candidate points lie whose route costs pick the direction."""
DIRECTIONS = 24
"""Candidate directions, evenly spaced round the UAV."""

RouteLength = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""Remaining route cost (N,) from positions (N, 2) to one destination (2,); inf where none."""
Covered = Callable[[np.ndarray], np.ndarray]
"""Whether a position (2,) lies in the coverage the routes are drawn on."""


class RouteFollower:
    """Preferred velocities along the routes ``route_length`` gives over the coverage ``is_covered``."""

    def __init__(self, route_length: RouteLength, is_covered: Covered, check_every: int):
        self.route_length, self.is_covered, self.check_every = route_length, is_covered, check_every
        angles = np.linspace(-np.pi, np.pi, DIRECTIONS, endpoint=False)
        self.ring = LOOKAHEAD_M * np.stack([np.cos(angles), np.sin(angles)], axis=-1)

    def _direction(self, p: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Unit direction from ``p`` that shortens the route to ``goal`` most."""
        to_goal = goal - p
        dist = float(np.hypot(*to_goal))
        if dist <= LOOKAHEAD_M:
            return to_goal / max(dist, 1e-9)
        remaining = self.route_length(p[None] + self.ring, goal)
        if not np.isfinite(remaining).any():
            return to_goal / dist
        return self.ring[int(np.argmin(remaining))] / LOOKAHEAD_M

    def _lands_in_gap(self, p: np.ndarray, goal: np.ndarray, steps: int, stride: float) -> bool:
        """Whether following the route for ``steps`` steps ends outside coverage."""
        for _ in range(steps):
            if np.hypot(*(goal - p)) <= stride:
                return False
            p = p + stride * self._direction(p, goal)
        return not bool(self.is_covered(p))

    def preferred_velocity(self, obs: Observation, dt: float) -> np.ndarray:
        """v_max along the route (B, J, 2), holding inside coverage when the next check would fall in a gap.

        A UAV in coverage whose route would put it in a gap at the next check instant waits
        (hovers) for that check to pass, then crosses, unless even a crossing started right after
        a check could not clear the gap, in which case waiting would not help and it goes.
        """
        out = np.zeros(obs.position.shape)
        to_check = self.check_every - obs.step % self.check_every
        for b, j in zip(*np.nonzero(obs.active)):
            p, goal, vmax = obs.position[b, j], obs.goal[b, j], float(obs.max_speed[b, j])
            stride = vmax * dt
            dist = float(np.hypot(*(goal - p)))
            if (to_check < self.check_every and self.is_covered(p)
                    and self._lands_in_gap(p, goal, to_check, stride)
                    and not self._lands_in_gap(p, goal, self.check_every, stride)):
                continue
            out[b, j] = self._direction(p, goal) * min(vmax, dist / dt)
        return out
