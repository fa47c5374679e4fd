"""Agents trained with stable-baselines3 on ``UavNav-v0``, flown as a ``uav-eval`` policy.

Every UAV decides alone: its own observation vector (``envs.encoding``, the one the agent was
trained on) in, the agent's deterministic action out, turned into a velocity command the same
way the environment does. stable-baselines3 is imported only when such a policy is made.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from uav_msgs_py.observation import Observation
from uav_msgs_py.scenario import Scenario
from uav_harness.envs.encoding import Encoding

ALGORITHMS = {"sb3-ppo": "PPO", "sb3-a2c": "A2C", "sb3-sac": "SAC", "sb3-td3": "TD3"}
"""Registry name -> the stable-baselines3 algorithm class whose ``.zip`` it loads."""


class Sb3Policy:
    """A stable-baselines3 agent deciding for every UAV from that UAV's observation vector."""

    def __init__(self, name: str, model: str | Path):
        import stable_baselines3
        from gymnasium.spaces import Discrete

        path = Path(model)
        if not path.is_file():
            raise FileNotFoundError(f"{name}: no stable-baselines3 model at {path}")
        self.name = name
        try:
            self.agent = getattr(stable_baselines3, ALGORITHMS[name]).load(path, device="cpu")
        except Exception as exc:  # a zip of another algorithm, or not a zip: say which file
            raise ValueError(f"{name}: cannot load {path} as a stable-baselines3 "
                             f"{ALGORITHMS[name]} agent: {exc}") from exc
        self.action = "discrete" if isinstance(self.agent.action_space, Discrete) else "continuous"
        self.encoding: Encoding | None = None

    def reset(self, scenario: Scenario, batch: int, agents: int) -> None:
        self.encoding = Encoding(scenario, self.action)
        expected = self.agent.observation_space.shape
        if expected != self.encoding.observation_space.shape:
            raise ValueError(f"{self.name}: the agent observes {expected}, this scenario gives "
                             f"{self.encoding.observation_space.shape} (other J_n or K_n)")

    def act(self, obs: Observation) -> np.ndarray:
        vectors = self.encoding.observe_all(obs)
        batch, agents, size = vectors.shape
        actions, _ = self.agent.predict(vectors.reshape(batch * agents, size), deterministic=True)
        commands = self.encoding.command_all(np.asarray(actions).reshape(batch, agents, -1),
                                             obs.heading, obs.max_speed)
        return np.where(obs.active[..., None], commands, 0.0)


def sb3_factory(name: str):
    """The registry factory of one algorithm's agents (``--model`` names the ``.zip``)."""
    def factory(model: str | Path | None = None, **_) -> Sb3Policy:
        if model is None:
            raise ValueError(f"{name} needs --model: the .zip stable-baselines3 saved")
        return Sb3Policy(name, model)
    return factory
