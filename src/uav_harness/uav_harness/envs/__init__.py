"""Reinforcement-learning environments over the batched world, for researchers' own algorithms.

- ``parallel_env(scenario=..., agents=..., **options)``: a PettingZoo ``ParallelEnv``, one agent
  per UAV;
- ``gymnasium.make("UavNav-v0", scenario=...)``: one learning UAV, the others flown by a chosen
  policy (registered on import of this package).

Observation and action spaces: ``encoding``; episodes, reward and outcomes: ``episode``.
"""

import gymnasium

from uav_harness.envs.parallel import UavParallelEnv, parallel_env
from uav_harness.envs.single import UavNavEnv

ENV_ID = "UavNav-v0"
if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point="uav_harness.envs.single:UavNavEnv")

__all__ = ["ENV_ID", "UavNavEnv", "UavParallelEnv", "parallel_env"]
