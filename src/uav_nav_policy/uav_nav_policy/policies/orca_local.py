"""ORCA decided by each UAV from its own observation (the form a per-UAV policy node runs).

``JointOrcaPolicy`` holds all J UAVs of an episode in one RVO2 simulator, which a single UAV cannot
do: a policy node knows only itself and the J_n neighbours its observation lists.
``PerUavOrcaPolicy`` gives every UAV its own RVO2 simulator with 1 + J_n agents, refreshed each
step from the observation (masked slots parked far out of range); obstacles are the scenario's
polygons, as in ``JointOrcaPolicy``.

RVO2 picks an agent's neighbours itself (the ``maxNeighbors`` nearest within ``neighborDist``,
sorted by distance) and processes their ORCA lines in that order, and the observation's J_n
nearest within sensing range always contain that set, so both classes compute the same
velocities from the same states (the core parity test checks it step by step).
"""

from __future__ import annotations

import numpy as np

from uav_msgs_py.observation import OBSTACLE_ID_BASE, Observation
from uav_msgs_py.scenario import Scenario
from uav_nav_policy.policies.baselines import JointOrcaPolicy

PARK_XY = 1e7
"""Masked slots are parked around (PARK_XY, PARK_XY), far beyond any sensing range."""


class PerUavOrcaPolicy(JointOrcaPolicy):
    """ORCA per UAV from its own observation: itself plus its observed UAV neighbours."""

    name = "orca"

    def reset(self, scenario: Scenario, batch: int, agents: int) -> None:
        self.slots = scenario.uav.observed_neighbours
        super().reset(scenario, batch * agents, 1 + self.slots)

    def act(self, obs: Observation) -> np.ndarray:
        return self.avoid(obs, self.preferred(obs, self.dt))

    def avoid(self, obs: Observation, preferred: np.ndarray) -> np.ndarray:
        """Each flying UAV's ORCA velocity nearest its ``preferred`` one (B, J, 2), from its own
        observation alone. The simulators hold no state between calls (every agent is set anew),
        so any number of rows may come; more simulators are made as more rows do."""
        batch, agents = obs.shape
        while len(self._sims) < batch * agents:
            self._sims.append(self.simulator(1 + self.slots))
        uav = obs.neighbour_mask & (obs.neighbour_id < OBSTACLE_ID_BASE)
        out = np.zeros((batch, agents, 2))
        for b in range(batch):
            for j in range(agents):
                if not obs.active[b, j]:
                    continue
                sim = self._sims[b * agents + j]
                sim.set_agent_position(0, tuple(obs.position[b, j]))
                sim.set_agent_velocity(0, tuple(obs.velocity[b, j]))
                sim.set_agent_pref_velocity(0, tuple(preferred[b, j]))
                for s in range(self.slots):
                    if s < uav.shape[-1] and uav[b, j, s]:
                        sim.set_agent_position(s + 1, tuple(obs.neighbour_position[b, j, s]))
                        sim.set_agent_velocity(s + 1, tuple(obs.neighbour_velocity[b, j, s]))
                    else:
                        sim.set_agent_position(s + 1, (PARK_XY + 1e4 * s, PARK_XY))
                        sim.set_agent_velocity(s + 1, (0.0, 0.0))
                    sim.set_agent_pref_velocity(s + 1, (0.0, 0.0))
                sim.do_step()
                out[b, j] = sim.get_agent_velocity(0).to_tuple()
        return out
