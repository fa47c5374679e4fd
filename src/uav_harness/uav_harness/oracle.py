"""``oracle``: ORCA along coverage-aware routes. Privileged: it reads the whole coverage map.

No UAV may fly it: it measures the ceiling a world allows (what a planner that knows every
coverage hole reaches), so a learned policy's success rate can be read against it.
"""

from __future__ import annotations

import numpy as np

from uav_msgs_py.observation import Observation
from uav_msgs_py.scenario import Scenario
from uav_nav_policy.baselines import OrcaPolicy
from uav_sim_world.cases import CaseGenerator
from uav_harness.planner import RoutePlanner


class OraclePolicy:
    """RVO2 ORCA whose preferred velocity follows the planner's route on the coverage raster."""

    name = "oracle"

    def __init__(self) -> None:
        self._planners: dict[int, RoutePlanner] = {}
        self._orca = OrcaPolicy(preferred=self._preferred)
        self._planner: RoutePlanner | None = None

    def _preferred(self, obs: Observation, dt: float) -> np.ndarray:
        return self._planner.preferred_velocity(obs, dt)

    def reset(self, scenario: Scenario, batch: int, agents: int) -> None:
        key = id(scenario)
        if key not in self._planners:
            self._planners = {key: RoutePlanner(CaseGenerator(scenario))}
        self._planner = self._planners[key]
        self._orca.reset(scenario, batch, agents)

    def act(self, obs: Observation) -> np.ndarray:
        return self._orca.act(obs)
