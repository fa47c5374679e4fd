"""Online SINR learning for one UAV: its own D_w and SINR-network updates off the control path.

Algorithm 1 keeps adding the (GBS features at a position, measured SINR level) pairs a UAV
experiences to D_w and refits the SINR-prediction network on minibatches from it. A policy node
with ``online_sinr_learning`` does this for its own UAV with its own measurements only:

- ``add`` (on every SINR message, on the control thread): one pair into a ring buffer (the
  trainer's ``Memory``), the level quantised with the model's own level edges;
- a background thread, woken every ``update_every`` new pairs once ``min_samples`` are held,
  trains a *copy* of the SINR network for ``updates`` minibatches (Adam, cross-entropy, as the
  trainer does) and then swaps the copy in with one attribute assignment, so a decision never
  waits for training and never sees a half-updated network.

Core module (torch, no rclpy). Not used when runs must be deterministic (lockstep parity).
"""

from __future__ import annotations

import copy
import threading
from typing import Callable

import numpy as np
import torch
from torch import nn

from uav_msgs_py.observation import nearest_gbs
from uav_msgs_py.scenario import Scenario
from uav_cellular_model.levels import SinrLevels
from uav_nav_policy.networks.features import sinr_features
from uav_nav_policy.networks.replay import Memory
from uav_nav_policy.node.decision_sync import STAMP_EPS


class OnlineSinrLearner:
    """D_w of one UAV and the background refits of its policy's SINR-prediction network."""

    def __init__(self, model, observed_gbs: int, capacity: int = 20_000, batch_size: int = 64,
                 updates: int = 20, update_every: int = 20, min_samples: int = 100,
                 learning_rate: float = 1e-3, seed: int = 0,
                 report: Callable[[str], None] = print, layout=None):
        """``layout``: the features' layout as the policy builds them (default: the model's)."""
        self.model = model
        self.layout = layout or model.layout
        self.observed_gbs = observed_gbs
        self.levels = SinrLevels(tuple(model.level_edges_linear))
        self.memory = Memory(capacity, model.layout.sinr_size, target_dtype=np.int64)
        self.batch_size, self.updates = batch_size, updates
        self.update_every, self.min_samples = update_every, min_samples
        self.learning_rate = learning_rate
        self.rng = np.random.default_rng(seed)
        self.report = report
        self.lock = threading.Lock()
        self.wake = threading.Event()
        self.stopping = False
        self.added = 0
        self.rounds = 0
        self.last_loss = float("nan")
        self._since = 0
        self._optimiser_state = None
        self._unlabelled = None  # a SINR reading waiting for the own state of its stamp
        self.thread = threading.Thread(target=self._loop, name="online-sinr", daemon=True)
        self.thread.start()

    @classmethod
    def for_policy(cls, policy, scenario: Scenario, **options) -> "OnlineSinrLearner | None":
        """A learner for ``policy``'s SINR network, or None if it has none (ORCA, aw, cadrl...)."""
        model = getattr(policy, "model", None)
        if model is None or not isinstance(getattr(model, "sinr_net", None), nn.Module) \
                or getattr(policy, "variant", "") != "rltcw-sp":
            return None
        return cls(model, scenario.radio.observed_gbs, layout=getattr(policy, "layout", None), **options)

    # --- control thread ----------------------------------------------------------------------
    def offer(self, own, gbs_xy: np.ndarray, reading=None) -> None:
        """Pair the latest SINR ``reading`` with the own state ``own`` of the same stamp (they
        arrive in either order) and add the pair to D_w; a reading waits for its own state."""
        if reading is not None:
            self._unlabelled = reading
        reading = self._unlabelled
        if own is not None and reading is not None and abs(own.stamp_s - reading.stamp_s) <= STAMP_EPS:
            self.add(own.position, gbs_xy, reading.sinr_db)
            self._unlabelled = None

    def status(self) -> str:
        return (f"online SINR learning: {self.memory.size} pairs in D_w ({self.added} measured), "
                f"{self.rounds} refits, last loss {self.last_loss:.3f}")

    def add(self, position: np.ndarray, gbs_xy: np.ndarray, sinr_db: float) -> None:
        """One measurement at ``position`` (map frame) with the GBSs known then."""
        position = np.asarray(position, dtype=float)
        gbs = nearest_gbs(position[None], np.asarray(gbs_xy, dtype=float), self.observed_gbs)
        x = sinr_features(position[None], gbs, self.layout).astype(np.float32)
        y = self.levels.quantise(np.array([10.0 ** (sinr_db / 10.0)]))
        with self.lock:
            self.memory.add(x, y)
            self.added += 1
            self._since += 1
            ready = self.memory.size >= self.min_samples and self._since >= self.update_every
            if ready:
                self._since = 0
        if ready:
            self.wake.set()

    def close(self) -> None:
        self.stopping = True
        self.wake.set()
        self.thread.join(timeout=5.0)

    # --- background thread -------------------------------------------------------------------
    def _loop(self) -> None:
        self._warm_up()
        while True:
            self.wake.wait()
            self.wake.clear()
            if self.stopping:
                return
            try:
                self.last_loss = self.refit()
            except Exception as exc:  # noqa: BLE001 - learning must never take the node down
                self.report(f"online SINR learning: refit failed ({exc}); keeping the current network")

    def _warm_up(self) -> None:
        """One throw-away backward pass: torch's per-thread set-up (about a second) happens
        here, at start-up, not in the first refit."""
        net = copy.deepcopy(self.model.sinr_net)
        x = torch.zeros((2, self.model.layout.sinr_size))
        nn.functional.cross_entropy(net(x), torch.zeros(2, dtype=torch.long)).backward()

    def refit(self) -> float:
        """``updates`` minibatch steps on a copy of the SINR network, then swap it in."""
        net = copy.deepcopy(self.model.sinr_net)
        optimiser = torch.optim.Adam(net.parameters(), lr=self.learning_rate)
        if self._optimiser_state is not None:
            optimiser.load_state_dict(self._optimiser_state)
        net.train()
        losses = []
        for _ in range(self.updates):
            with self.lock:
                x, y = self.memory.sample(self.rng, self.batch_size)
            loss = nn.functional.cross_entropy(net(torch.from_numpy(x)), torch.from_numpy(y))
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            losses.append(loss.item())
        net.eval()
        self._optimiser_state = optimiser.state_dict()
        self.model.sinr_net = net  # one reference swap: decisions use either the old or the new net
        self.rounds += 1
        return float(np.mean(losses))
