"""``uav-eval --online-sinr``: the policy node's online SINR learning, measured in the batched core.

A policy node with ``online_sinr_learning`` refits its SINR network on the SINR its UAV measures
as it flies. Here the episodes fly in consecutive batches and, after each, the policy's SINR
network is refitted on every measurement flown so far (D_w grows batch by batch), so SR by batch
shows what learning in a new deployment buys. One network learns from every UAV's measurements
(a fleet pooling them); a node alone learns from its own UAV's only, so it learns slower.
"""

from __future__ import annotations

import numpy as np

from uav_msgs_py.observation import Observation
from uav_msgs_py.outcomes import Outcome
from uav_nav_policy.policies.rltcw import RltcwPolicy
from uav_nav_policy.training.sinr_pairs import measured_pairs
from uav_nav_policy.training.sinr_refit import refit_sinr_network

EPOCHS = 5
"""Passes over D_w after each batch."""


class BatchSinrLearning:
    """Collects each step's measurements; refits the SINR network after each batch."""

    def __init__(self, policy: RltcwPolicy, seed: int = 0):
        if not isinstance(policy, RltcwPolicy) or policy.variant != "rltcw-sp":
            raise ValueError("--online-sinr needs a learned rltcw-sp policy (it has a SINR network)")
        self.policy, self.seed = policy, seed
        self.x: list[np.ndarray] = []
        self.y: list[np.ndarray] = []
        self.batches: list[dict] = []

    def observe(self, obs: Observation) -> None:
        measured = obs.active & np.isfinite(obs.sinr_db)
        if measured.any():
            x, y = measured_pairs(self.policy.model, obs.position[measured],
                                  self.policy.scenario.active_gbs_xy, obs.sinr_db[measured])
            self.x.append(x)
            self.y.append(y)

    def end_batch(self, outcome: np.ndarray) -> None:
        report = refit_sinr_network(self.policy.model, np.concatenate(self.x), np.concatenate(self.y),
                                    epochs=EPOCHS, seed=self.seed + len(self.batches))
        self.batches.append({"episodes": int(outcome.shape[0]),
                             "success_rate": float(np.mean(outcome == Outcome.SUCCESS)),
                             "sinr_accuracy_before_refit": report.accuracy_before,
                             "sinr_accuracy_after_refit": report.accuracy_after,
                             "measurements": report.pairs})
