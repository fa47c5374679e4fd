"""The policy interface: a batched, decentralised decision from each UAV's own observation."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from uav_msgs_py.observation import Observation
from uav_msgs_py.scenario import Scenario


class Policy(Protocol):
    """Maps observations (B, J) to world-frame velocity commands (B, J, 2).

    ``reset`` starts B new episodes of J UAVs; policies with memory (velocity filters) keep it
    per episode and UAV. A policy sees the scenario's static description (limits, radio
    parameters) but the world only through ``Observation``.
    """

    name: str

    def reset(self, scenario: Scenario, batch: int, agents: int) -> None: ...

    def act(self, obs: Observation) -> np.ndarray: ...
