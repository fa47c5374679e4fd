"""The reward R = R_c + R_s + R_t of Section IV-B, shared by the lookahead and the training targets."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_cellular_model.levels import DISCONNECTED, MARGINAL


@dataclass(frozen=True)
class RewardConfig:
    """Reward magnitudes; the defaults are the paper's (arrival 2, collision -1, -0.5 / -1 for SINR)."""

    arrival: float = 2.0
    collision: float = -1.0
    comfort_margin_m: float = 3.0
    marginal_sinr: float = -0.5
    disconnected: float = -1.0
    per_step: float = -0.01
    gamma_per_s: float = 0.95
    stuck: float = 0.0
    """Reward at the stuck time limit; 0 (the paper) leaves the limit a truncation, not a terminal."""


def collision_reward(gap: np.ndarray, cfg: RewardConfig) -> np.ndarray:
    """R_c from the smallest gap (distance minus r_i + r_j) inside the step: -1 at contact, linear
    discomfort penalty -(1 - gap/margin) inside the margin, 0 beyond."""
    discomfort = -(1.0 - gap / cfg.comfort_margin_m)
    return np.where(gap <= 0.0, cfg.collision, np.where(gap <= cfg.comfort_margin_m, discomfort, 0.0))


def sinr_reward(level: np.ndarray, cfg: RewardConfig) -> np.ndarray:
    """R_s at a check instant from the (measured or predicted) SINR level."""
    return np.where(level == DISCONNECTED, cfg.disconnected,
                    np.where(level == MARGINAL, cfg.marginal_sinr, 0.0))
