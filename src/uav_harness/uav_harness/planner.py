"""Coverage-aware routes for the privileged ``oracle``: shortest paths on the passable raster.

The passable raster (coverage grown by a little less than half the distance flown between two
connectivity checks, see ``cases.py``) is turned into an 8-connected grid graph; a Dijkstra
distance field to each destination gives, at any position, the direction that shortens the
remaining route most (``route_follow``). ORCA flying these preferred velocities (``oracle.py``) keeps the link
wherever the world allows it, which makes it the measure of the world's ceiling. The planner
knows the coverage map, so no UAV policy may use it.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import dijkstra

from uav_msgs_py.observation import Observation
from uav_nav_policy.policies.route_follow import RouteFollower
from uav_nav_policy.policies.routing import cell_costs, grid_graph
from uav_sim_world.cases import CaseGenerator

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
        self.follower = RouteFollower(self.route_length, self.cov.is_covered, self.check_every)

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

    def preferred_velocity(self, obs: Observation, dt: float) -> np.ndarray:
        """v_max along the route, timing gaps to the checks (``route_follow.RouteFollower``)."""
        return self.follower.preferred_velocity(obs, dt)
