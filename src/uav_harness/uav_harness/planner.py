"""Coverage-aware routes for the privileged ``oracle``: shortest paths on the passable raster.

The passable raster (coverage grown by a little less than half the distance flown between two
connectivity checks, see ``cases.py``) is turned into an 8-connected grid graph; a Dijkstra
distance field to each destination gives, at any position, the direction that shortens the
remaining route most. ORCA flying these preferred velocities (``oracle.py``) keeps the link
wherever the world allows it, which makes it the measure of the world's ceiling. The planner
knows the coverage map, so no UAV policy may use it.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import dijkstra

from uav_msgs_py.observation import Observation
from uav_nav_policy.policies.routing import cell_costs, grid_graph
from uav_sim_world.cases import CaseGenerator

LOOKAHEAD_M = 10.0
DIRECTIONS = 24
EDGE_MARGIN_DB = 1.0
"""Cells within this margin over the threshold cost ``routing.EDGE_COST``: routes keep off borders."""


class RoutePlanner:
    """Geodesic distance fields to destinations over the passable cells of one scenario."""

    def __init__(self, generator: CaseGenerator):
        timing = generator.scenario.timing
        self.check_every = timing.check_every
        self.cov = generator.cov
        self.passable = generator.labels > 0
        res = self.cov.resolution_m
        cost = cell_costs(self.cov.sinr_db - self.cov.threshold_db, EDGE_MARGIN_DB)
        self.graph, self.index = grid_graph(cost, self.passable, res)
        self._fields: dict[tuple[float, float], np.ndarray] = {}

    def field(self, goal: np.ndarray) -> np.ndarray:
        """Route cost (m, weighted) from every cell to ``goal``; inf where no passable route exists."""
        key = (round(float(goal[0]), 3), round(float(goal[1]), 3))
        if key not in self._fields:
            row, col = self.cov.cell_of(np.asarray(goal))
            node = self.index[row, col]
            out = np.full(self.passable.shape, np.inf)
            if node >= 0:
                out[self.passable] = dijkstra(self.graph, indices=int(node))
            self._fields[key] = out
        return self._fields[key]

    def route_length(self, xy: np.ndarray, goal: np.ndarray) -> np.ndarray:
        row, col = self.cov.cell_of(xy)
        return self.field(goal)[row, col]

    def _direction(self, p: np.ndarray, goal: np.ndarray, ring: np.ndarray) -> np.ndarray:
        """Unit direction from ``p`` that shortens the route to ``goal`` most."""
        to_goal = goal - p
        dist = float(np.hypot(*to_goal))
        if dist <= LOOKAHEAD_M:
            return to_goal / max(dist, 1e-9)
        remaining = self.route_length(p[None] + ring, goal)
        if not np.isfinite(remaining).any():
            return to_goal / dist
        return ring[int(np.argmin(remaining))] / LOOKAHEAD_M

    def _lands_in_gap(self, p: np.ndarray, goal: np.ndarray, ring: np.ndarray, steps: int,
                      stride: float) -> bool:
        """Whether following the route for ``steps`` steps ends outside coverage."""
        for _ in range(steps):
            if np.hypot(*(goal - p)) <= stride:
                return False
            p = p + stride * self._direction(p, goal, ring)
        return not bool(self.cov.is_covered(p))

    def preferred_velocity(self, obs: Observation, dt: float) -> np.ndarray:
        """v_max along the route, holding inside coverage when the next check would fall in a gap.

        A UAV in coverage whose route would put it in a gap at the next check instant waits
        (hovers) for that check to pass, then crosses, unless even a crossing started right after
        a check could not clear the gap, in which case waiting would not help and it goes.
        """
        angles = np.linspace(-np.pi, np.pi, DIRECTIONS, endpoint=False)
        ring = LOOKAHEAD_M * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
        out = np.zeros(obs.position.shape)
        to_check = self.check_every - obs.step % self.check_every
        for b, j in zip(*np.nonzero(obs.active)):
            p, goal, vmax = obs.position[b, j], obs.goal[b, j], float(obs.max_speed[b, j])
            stride = vmax * dt
            dist = float(np.hypot(*(goal - p)))
            if (to_check < self.check_every and self.cov.is_covered(p)
                    and self._lands_in_gap(p, goal, ring, to_check, stride)
                    and not self._lands_in_gap(p, goal, ring, self.check_every, stride)):
                continue
            out[b, j] = self._direction(p, goal, ring) * min(vmax, dist / dt)
        return out
