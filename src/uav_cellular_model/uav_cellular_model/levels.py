"""Quantised SINR levels L_w: the classes the SINR-prediction network learns (Section IV-D).

Level 0 is "disconnected" (SINR < T_s), level 1 "marginal" (T_s <= SINR < T_s + margin, the band
the reward penalises with -0.5), and levels 2.. split the connected range at fixed dB edges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_msgs_py.scenario import RadioConfig

UPPER_EDGES_DB = (0.0, 3.0, 6.0)
"""Edges (dB) above the marginal band; SINRs past the last edge share the top level."""

DISCONNECTED, MARGINAL = 0, 1


@dataclass(frozen=True)
class SinrLevels:
    """Bin edges on the linear SINR scale; ``quantise`` maps SINRs to integer levels."""

    edges_linear: tuple[float, ...]

    @classmethod
    def from_radio(cls, radio: RadioConfig) -> "SinrLevels":
        return cls.for_threshold(radio.sinr_threshold_db, radio.margin_linear)

    @classmethod
    def for_threshold(cls, threshold_db: float, margin_linear: float) -> "SinrLevels":
        """The levels of a threshold T_s (dB) and the reward's marginal band width (linear)."""
        threshold = 10.0 ** (threshold_db / 10.0)
        marginal_top = threshold + margin_linear
        upper = tuple(10.0 ** (e / 10.0) for e in UPPER_EDGES_DB if 10.0 ** (e / 10.0) > marginal_top)
        return cls((threshold, marginal_top) + upper)

    @property
    def margin_linear(self) -> float:
        """Width of the marginal band, T_s to T_s + margin (linear)."""
        return self.edges_linear[1] - self.edges_linear[0]

    @property
    def count(self) -> int:
        return len(self.edges_linear) + 1

    @property
    def edges_db(self) -> tuple[float, ...]:
        return tuple(float(10.0 * np.log10(e)) for e in self.edges_linear)

    def quantise(self, sinr_linear: np.ndarray) -> np.ndarray:
        """Integer level per SINR: 0 disconnected, 1 marginal, 2.. connected bands."""
        return np.searchsorted(np.asarray(self.edges_linear), sinr_linear, side="right").astype(np.int64)
