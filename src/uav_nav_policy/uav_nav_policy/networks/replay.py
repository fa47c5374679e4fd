"""A fixed-capacity ring buffer of (input row, target) pairs: the replay memories D and D_w."""

from __future__ import annotations

import numpy as np


class Memory:
    """The newest ``capacity`` (x, y) pairs; uniform minibatches; a state dict for checkpoints."""

    def __init__(self, capacity: int, width: int, target_dtype=np.float32):
        self.x = np.zeros((capacity, width), dtype=np.float32)
        self.y = np.zeros(capacity, dtype=target_dtype)
        self.size = 0
        self.head = 0

    def add(self, x: np.ndarray, y: np.ndarray) -> None:
        for start in range(0, len(x), len(self.x)):
            xs, ys = x[start:start + len(self.x)], y[start:start + len(self.x)]
            idx = (self.head + np.arange(len(xs))) % len(self.x)
            self.x[idx], self.y[idx] = xs, ys
            self.head = (self.head + len(xs)) % len(self.x)
            self.size = min(len(self.x), self.size + len(xs))

    def sample(self, rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
        idx = rng.integers(self.size, size=count)
        return self.x[idx], self.y[idx]

    def state(self) -> dict:
        return {"x": self.x[:self.size], "y": self.y[:self.size], "head": self.head}

    def restore(self, state: dict) -> None:
        n = len(state["x"])
        self.x[:n], self.y[:n] = state["x"], state["y"]
        self.size, self.head = n, int(state["head"])
