"""``oracle``: ORCA along coverage-aware routes. Privileged: it reads the whole coverage map.

No UAV may fly it: it measures the ceiling a world allows (what a planner that knows every
coverage hole reaches), so a learned policy's success rate can be read against it.
"""

from __future__ import annotations

import numpy as np

from uav_msgs_py.observation import Observation
from uav_msgs_py.scenario import Scenario
from uav_nav_policy.policies.baselines import JointOrcaPolicy
from uav_sim_world.cases import CaseGenerator
from uav_harness.planner import RoutePlanner


class OraclePolicy:
    """RVO2 ORCA whose preferred velocity follows the planner's route on the coverage raster."""

    name = "oracle"

    def __init__(self) -> None:
        self._orca = JointOrcaPolicy(preferred=self._preferred)
        self._planner: RoutePlanner | None = None
        self._scenario: Scenario | None = None

    def _preferred(self, obs: Observation, dt: float) -> np.ndarray:
        return self._planner.preferred_velocity(obs, dt)

    def reset(self, scenario: Scenario, batch: int, agents: int) -> None:
        if scenario is not self._scenario:  # the route fields are kept across batches
            self._planner, self._scenario = RoutePlanner(CaseGenerator(scenario)), scenario
        self._orca.reset(scenario, batch, agents)

    def act(self, obs: Observation) -> np.ndarray:
        return self._orca.act(obs)
