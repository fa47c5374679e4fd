"""Measured (position, SINR) pairs as the SINR network's inputs and level labels (D_w rows)."""

from __future__ import annotations

import numpy as np

from uav_msgs_py.observation import nearest_gbs
from uav_cellular_model.levels import SinrLevels
from uav_nav_policy.networks.features import sinr_features
from uav_nav_policy.networks.nets import RltcwModel


def measured_pairs(model: RltcwModel, positions: np.ndarray, gbs_xy: np.ndarray,
                   sinr_db: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """SINR-network inputs (N, F) float32 and level labels (N,) of measurements at positions
    (N, 2) with the GBSs (K, 2), in the model's feature layout (as the policy builds them)."""
    gbs = nearest_gbs(positions, gbs_xy, model.layout.gbs)
    x = sinr_features(positions, gbs, model.layout).astype(np.float32)
    levels = SinrLevels(model.level_edges_linear).quantise(10.0 ** (np.asarray(sinr_db) / 10.0))
    return x, levels.astype(np.int64)
