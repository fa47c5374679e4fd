"""One flight in the batched world as the environments run it: a case drawn from a split's
seeds, the paper's reward for each step, and each UAV's outcome in the one vocabulary."""

from __future__ import annotations

import numpy as np

from uav_msgs_py.outcomes import OUTCOME_NAMES, Outcome
from uav_msgs_py.scenario import Scenario, load_scenario
from uav_cellular_model.levels import SinrLevels
from uav_nav_policy.policies.reward import RewardConfig
from uav_nav_policy.training.rollout import actual_reward
from uav_sim_world.cases import SPLITS, CaseGenerator
from uav_sim_world.world import BatchedWorld

ENDED = (Outcome.SUCCESS, Outcome.COLLISION, Outcome.DISCONNECTION)
"""Outcomes that terminate a UAV's episode; STUCK (the time limit) truncates it."""


class Flight:
    """Draws cases and flies one at a time; ``step`` returns rewards and per-UAV end flags."""

    def __init__(self, scenario: str | Scenario, agents: int, case: str = "random",
                 split: str = "train", reward: RewardConfig | None = None):
        if split not in SPLITS:
            raise ValueError(f"split must be one of {', '.join(SPLITS)}, got {split!r}")
        if agents < 1:
            raise ValueError(f"agents must be >= 1, got {agents}")
        self.scenario = load_scenario(scenario) if isinstance(scenario, str) else scenario
        self.agents, self.case, self.split = agents, case, split
        self.generator = CaseGenerator(self.scenario)
        self.reward = reward or RewardConfig()
        self.levels = SinrLevels.from_radio(self.scenario.radio)
        self.world: BatchedWorld | None = None
        self.case_seed = -1

    def start(self, rng: np.random.Generator, options: dict | None = None) -> None:
        """A new flight: the case of ``options["case_seed"]``, else one drawn from the split."""
        lo, hi = SPLITS[self.split]
        seed = (options or {}).get("case_seed")
        self.case_seed = int(rng.integers(lo, hi)) if seed is None else int(seed)
        case = self.generator.make(self.case, self.agents, self.case_seed, split=self.split)
        self.world = BatchedWorld(self.scenario, [case])

    def step(self, command: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Fly one step under velocity commands (J, 2); rewards (J,), terminated and truncated (J,)."""
        active = self.world.active.copy()
        report = self.world.step(command[None])
        reward, _ = actual_reward(report, self.world, active, self.levels, self.reward)
        events = report.events[0]
        return reward[0], np.isin(events, ENDED), events == Outcome.STUCK

    def info(self, uav: int) -> dict:
        return {"outcome": OUTCOME_NAMES[int(self.world.outcome[0, uav])], "case_seed": self.case_seed,
                "time_s": self.world.time_s}
