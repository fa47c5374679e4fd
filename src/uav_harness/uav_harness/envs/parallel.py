"""``parallel_env``: a PettingZoo ParallelEnv of one flight, one agent per UAV (``uav0`` ...).

Each agent observes what its policy node would (``encoding``), acts with a velocity (or the
paper's discrete action set) and receives the paper's reward; a UAV's episode terminates at
arrival, collision or disconnection and is truncated at the time limit, ``info["outcome"]``
naming which. UAVs never see each other's actions or destinations.
"""

from __future__ import annotations

import functools

import numpy as np
from pettingzoo import ParallelEnv

from uav_msgs_py.scenario import Scenario
from uav_nav_policy.policies.reward import RewardConfig
from uav_harness.envs.encoding import Encoding
from uav_harness.envs.episode import Flight


class UavParallelEnv(ParallelEnv):
    metadata = {"name": "uav_nav_parallel_v0", "render_modes": []}

    def __init__(self, scenario: str | Scenario = "paper", agents: int = 2, case: str = "random",
                 split: str = "train", action: str = "continuous", reward: RewardConfig | None = None):
        self.flight = Flight(scenario, agents, case, split, reward)
        self.encoding = Encoding(self.flight.scenario, action)
        self.possible_agents = [f"uav{j}" for j in range(agents)]
        self.agents: list[str] = []
        self.render_mode = None
        self._rng = np.random.default_rng()

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str):
        return self.encoding.observation_space

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str):
        return self.encoding.action_space

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.flight.start(self._rng, options)
        self.agents = list(self.possible_agents)
        return self._observations(), {a: self.flight.info(j) for j, a in enumerate(self.possible_agents)}

    def step(self, actions: dict):
        obs = self.flight.world.observe()
        command = np.zeros((self.flight.agents, 2))
        for agent, action in actions.items():
            j = self.possible_agents.index(agent)
            command[j] = self.encoding.command(action, obs, 0, j)
        reward, terminated, truncated = self.flight.step(command)
        acting = self.agents
        index = {a: self.possible_agents.index(a) for a in acting}
        observations = self._observations(acting)
        rewards = {a: float(reward[j]) for a, j in index.items()}
        terms = {a: bool(terminated[j]) for a, j in index.items()}
        truncs = {a: bool(truncated[j]) for a, j in index.items()}
        infos = {a: self.flight.info(j) for a, j in index.items()}
        self.agents = [a for a in acting if not (terms[a] or truncs[a])]
        return observations, rewards, terms, truncs, infos

    def _observations(self, agents: list[str] | None = None) -> dict:
        vectors = self.encoding.observe_all(self.flight.world.observe())[0]
        return {a: vectors[self.possible_agents.index(a)]
                for a in (self.possible_agents if agents is None else agents)}

    def render(self):
        return None

    def close(self):
        pass


def parallel_env(**options) -> UavParallelEnv:
    """``parallel_env(scenario=..., agents=..., case=..., split=..., action=..., reward=...)``."""
    return UavParallelEnv(**options)
