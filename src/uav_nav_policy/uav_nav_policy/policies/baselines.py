"""Baseline policies: ``straight`` (fly at the destination) and ``orca`` (the real RVO2 library).

Neither knows about connectivity. ORCA runs through ``pyrvo`` (bindings of RVO2): for each
episode one RVO2 simulator holds the UAVs, refreshed every step from the observations, and each
UAV's new velocity comes from its own J_n nearest neighbours within sensing range, as RVO2's
neighbour search gives them; obstacles become polygon obstacles.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import pyrvo

from uav_msgs_py.observation import Observation
from uav_msgs_py.scenario import Scenario

OBSTACLE_SIDES = 16


def goal_velocity(obs: Observation, dt: float) -> np.ndarray:
    """Preferred velocity: v_max toward the destination, slowing so as not to overshoot in dt."""
    to_goal = obs.goal - obs.position
    dist = np.hypot(to_goal[..., 0], to_goal[..., 1])
    speed = np.minimum(obs.max_speed, dist / dt)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(dist[..., None] > 1e-9, to_goal / dist[..., None], 0.0)
    return unit * speed[..., None]


class StraightPolicy:
    """Fly straight at the destination at full speed; ignores everyone and the network."""

    name = "straight"

    def reset(self, scenario: Scenario, batch: int, agents: int) -> None:
        self.dt = scenario.timing.step_s

    def act(self, obs: Observation) -> np.ndarray:
        return goal_velocity(obs, self.dt)


class JointOrcaPolicy:
    """ORCA (van den Berg et al.) through the RVO2 library, every UAV of an episode in one simulator:
    the batched form (a policy node runs ``PerUavOrcaPolicy``, which flies the same, tested)."""

    name = "orca"

    def __init__(self, time_horizon_s: float = 5.0, obstacle_horizon_s: float = 2.0,
                 safety_m: float = 0.5,
                 preferred: Callable[[Observation, float], np.ndarray] | None = None):
        """``preferred`` maps (observation, Δt) to preferred velocities (B, J, 2); by default
        v_max straight at the destination. Training passes a coverage-aware route instead."""
        self.preferred = preferred or goal_velocity
        self.time_horizon_s = time_horizon_s
        self.obstacle_horizon_s = obstacle_horizon_s
        self.safety_m = safety_m
        self._sims: list[pyrvo.RVOSimulator] = []

    def reset(self, scenario: Scenario, batch: int, agents: int) -> None:
        self.scenario = scenario
        self.dt = scenario.timing.step_s
        self._sims = [self.simulator(agents) for _ in range(batch)]

    def simulator(self, agents: int) -> pyrvo.RVOSimulator:
        """An RVO2 simulator of the scenario's UAV limits with ``agents`` agents and its obstacles."""
        uav, scenario = self.scenario.uav, self.scenario
        sim = pyrvo.RVOSimulator(self.dt, uav.sensing_range_m, uav.observed_neighbours,
                                 self.time_horizon_s, self.obstacle_horizon_s,
                                 uav.radius_m + self.safety_m, uav.max_speed_mps)
        for _ in range(agents):
            sim.add_agent((0.0, 0.0))
        for x, y, radius in scenario.obstacles:
            angles = np.linspace(0, 2 * np.pi, OBSTACLE_SIDES, endpoint=False)  # counter-clockwise (RVO2)
            ring = radius / np.cos(np.pi / OBSTACLE_SIDES)
            sim.add_obstacle([(float(x + ring * np.cos(a)), float(y + ring * np.sin(a)))
                              for a in angles])
        if len(scenario.obstacles):
            sim.process_obstacles()
        return sim

    def act(self, obs: Observation) -> np.ndarray:
        batch, agents = obs.shape
        pref = self.preferred(obs, self.dt)
        out = np.zeros((batch, agents, 2))
        for b, sim in enumerate(self._sims):
            if not obs.active[b].any():
                continue
            for j in range(agents):
                if obs.active[b, j]:
                    sim.set_agent_position(j, tuple(obs.position[b, j]))
                else:  # departed UAVs are parked far apart, out of everyone's range
                    sim.set_agent_position(j, (1e7 + 1e4 * j, 1e7))
                sim.set_agent_velocity(j, tuple(obs.velocity[b, j]))
                sim.set_agent_pref_velocity(j, tuple(pref[b, j]))
            sim.do_step()
            for j in range(agents):
                if obs.active[b, j]:
                    out[b, j] = sim.get_agent_velocity(j).to_tuple()
        return out
