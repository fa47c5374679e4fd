"""Refit a model's SINR-prediction network on measured (position, SINR) pairs; the value network stays.

The paper learns its SINR network from the SINR a UAV measures where it flies. Given positions,
the GBS positions and measured SINRs (from recorded bags, say), ``sinr_pairs.measured_pairs``
builds the network's inputs and level labels exactly as the trainer's D_w holds them, and
``refit_sinr_network`` refits the network with the trainer's
optimiser settings, reporting its accuracy on held-out pairs before and after.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from uav_nav_policy.networks.nets import RltcwModel
from uav_nav_policy.networks.replay import Memory
from uav_nav_policy.training.trainer import _fit

HOLDOUT_FRACTION = 0.2


@dataclass(frozen=True)
class RefitReport:
    pairs: int
    held_out: int
    accuracy_before: float
    accuracy_after: float
    updates: int


def _accuracy(model: RltcwModel, x: np.ndarray, y: np.ndarray) -> float:
    if len(x) == 0:
        return float("nan")
    with torch.no_grad():
        return float(np.mean(model.sinr_net(torch.from_numpy(x)).argmax(dim=-1).numpy() == y))


def refit_sinr_network(model: RltcwModel, x: np.ndarray, y: np.ndarray, epochs: int = 20,
                       learning_rate: float = 0.01, weight_decay: float = 1e-4, batch_size: int = 200,
                       seed: int = 0) -> RefitReport:
    """Refit ``model.sinr_net`` in place on pairs (x, y), ``epochs`` passes of minibatches;
    a seeded ``HOLDOUT_FRACTION`` of the pairs is kept out to measure the accuracy."""
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    order = rng.permutation(len(x))
    held = order[:int(round(HOLDOUT_FRACTION * len(x)))]
    train = order[len(held):]
    if len(train) == 0:
        raise ValueError("no measurements to fit the SINR network on")
    before = _accuracy(model, x[held], y[held])
    net = model.sinr_net  # its standardisation stays: a few flights cover too little of the area
    memory = Memory(len(train), x.shape[1], target_dtype=np.int64)
    memory.add(x[train], y[train])
    optimiser = torch.optim.Adam(net.parameters(), lr=learning_rate, weight_decay=weight_decay)
    updates = max(1, epochs * len(train) // batch_size)
    _fit(net, optimiser, lambda: memory.sample(rng, batch_size), nn.functional.cross_entropy, updates)
    return RefitReport(len(x), len(held), before, _accuracy(model, x[held], y[held]), updates)
