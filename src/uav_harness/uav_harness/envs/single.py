"""``gymnasium.make("UavNav-v0", scenario=...)``: one UAV learns; the other UAVs of its flight
are flown by a chosen policy (``others``, any ``uav-eval`` policy name, default the shipped
``rltcw-sp``). Observation, action, reward and ``info["outcome"]`` as in ``parallel``."""

from __future__ import annotations

import gymnasium
import numpy as np

from uav_msgs_py.scenario import Scenario
from uav_nav_policy.policies.registry import make_policy
from uav_nav_policy.policies.reward import RewardConfig
from uav_harness.envs.encoding import Encoding
from uav_harness.envs.episode import Flight

EGO = 0
"""The learning UAV's index in its flight."""


class UavNavEnv(gymnasium.Env):
    metadata = {"render_modes": []}

    def __init__(self, scenario: str | Scenario = "paper", agents: int = 2, others: str = "rltcw-sp",
                 case: str = "random", split: str = "train", action: str = "continuous",
                 reward: RewardConfig | None = None, model: str | None = None):
        self.flight = Flight(scenario, agents, case, split, reward)
        self.encoding = Encoding(self.flight.scenario, action)
        self.observation_space = self.encoding.observation_space
        self.action_space = self.encoding.action_space
        self.others = make_policy(others, model=model, agents=agents)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.flight.start(self.np_random, options)
        self.others.reset(self.flight.scenario, 1, self.flight.agents)
        return self._observe(), self.flight.info(EGO)

    def step(self, action):
        obs = self.flight.world.observe()
        command = np.array(self.others.act(obs), dtype=float)[0]
        command[EGO] = self.encoding.command(action, obs, 0, EGO)
        reward, terminated, truncated = self.flight.step(command)
        return (self._observe(), float(reward[EGO]), bool(terminated[EGO]), bool(truncated[EGO]),
                self.flight.info(EGO))

    def _observe(self) -> np.ndarray:
        return self.encoding.observe(self.flight.world.observe(), 0, EGO)
