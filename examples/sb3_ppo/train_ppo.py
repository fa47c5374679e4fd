"""Train a stable-baselines3 PPO agent on ``UavNav-v0`` for a few minutes, then fly it through
``uav-eval`` beside the shipped ``rltcw-sp`` on the same test cases.

    python examples/sb3_ppo/train_ppo.py [--minutes 3] [--out runs/sb3_ppo]

The learning UAV shares the paper's world with one other UAV flown by ORCA. Its reward is the
paper's plus a potential-based progress term (Ng et al., 1999: k * (d_before - d_after) metres
toward its destination), which leaves the optimal policy unchanged and gives PPO a signal
before its first arrival. The agent is saved as ``ppo.zip``; ``uav-eval --policy sb3-ppo
--model ppo.zip`` flies every UAV with it, each deciding from its own observation.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, fields
from pathlib import Path

import gymnasium
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

from uav_harness.envs import ENV_ID
from uav_harness.envs.encoding import OWN_FIELDS
from uav_harness.eval_cli import main as uav_eval

GOAL = [OWN_FIELDS.index("goal_dx"), OWN_FIELDS.index("goal_dy")]
"""Where the observation vector holds destination minus position."""


@dataclass
class Args:
    minutes: float = 3.0
    """wall-clock training budget"""
    timesteps: int = 2_000_000
    """upper bound on environment steps (the budget usually ends training first)"""
    scenario: str = "paper"
    agents: int = 2
    """UAVs per flight: the learner and agents - 1 flown by ``others``"""
    others: str = "orca"
    n_envs: int = 8
    progress_per_m: float = 0.02
    """the shaping coefficient k"""
    seed: int = 1
    eval_episodes: int = 300
    out: Path = Path("runs/sb3_ppo")


class ProgressShaping(gymnasium.Wrapper):
    """Adds k * (distance to goal before - after) to the paper's reward each step."""

    def __init__(self, env: gymnasium.Env, per_m: float):
        super().__init__(env)
        self.per_m, self.distance = per_m, 0.0

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.distance = float(np.hypot(*obs[GOAL]))
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        distance = float(np.hypot(*obs[GOAL]))
        shaped = reward + self.per_m * (self.distance - distance)
        self.distance = distance
        return obs, shaped, terminated, truncated, info


class WallClockBudget(BaseCallback):
    """Stops training once ``seconds`` have passed."""

    def __init__(self, seconds: float):
        super().__init__()
        self.deadline = time.monotonic() + seconds

    def _on_step(self) -> bool:
        return time.monotonic() < self.deadline


def parse() -> Args:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for f in fields(Args):
        parser.add_argument(f"--{f.name.replace('_', '-')}", type=type(f.default), default=f.default)
    return Args(**vars(parser.parse_args()))


def main() -> None:
    args = parse()
    args.out.mkdir(parents=True, exist_ok=True)
    def make_env() -> gymnasium.Env:
        env = gymnasium.make(ENV_ID, scenario=args.scenario, agents=args.agents, others=args.others)
        return ProgressShaping(env, args.progress_per_m)

    envs = make_vec_env(make_env, n_envs=args.n_envs, seed=args.seed)
    agent = PPO("MlpPolicy", envs, seed=args.seed, device="cpu", verbose=0, n_steps=256, batch_size=512)
    started = time.monotonic()
    agent.learn(args.timesteps, callback=WallClockBudget(60.0 * args.minutes), progress_bar=False)
    model = args.out / "ppo.zip"
    agent.save(model)
    print(f"trained {agent.num_timesteps} steps in {time.monotonic() - started:.0f} s -> {model}")
    for policy, extra in (("sb3-ppo", ["--model", str(model)]), ("rltcw-sp", [])):
        uav_eval(["--policy", policy, *extra, "--scenario", args.scenario, "--agents", str(args.agents),
                  "--episodes", str(args.eval_episodes), "--no-progress",
                  "--json", str(args.out / f"eval_{policy}.json")])


if __name__ == "__main__":
    main()
