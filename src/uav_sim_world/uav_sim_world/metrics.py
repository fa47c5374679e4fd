"""Section VI metrics over UAV trajectories: SR, CR, DR, stuck rate, AMT, extra time, separation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_msgs_py.outcomes import Outcome


@dataclass(frozen=True)
class Metrics:
    """Rates are fractions (0-1) of UAV trajectories; times in seconds; distances in metres."""

    trajectories: int
    success_rate: float
    collision_rate: float
    disconnection_rate: float
    stuck_rate: float
    amt_s: float
    extra_time_p50_s: float
    extra_time_p90_s: float
    min_separation_m: float

    def as_dict(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "trajectories"}


def summarise(outcome: np.ndarray, end_time: np.ndarray, straight_time: np.ndarray,
              min_separation: np.ndarray) -> Metrics:
    """Metrics from per-UAV arrays of any shape (flattened).

    AMT is the mean over successful UAVs of T_i minus the lower bound, the time to reach the
    arrival disc flying straight at v_max; the extra-time percentiles are over the same set.
    """
    outcome = np.asarray(outcome).ravel()
    n = outcome.size
    ok = outcome == Outcome.SUCCESS
    extra = (np.asarray(end_time).ravel() - np.asarray(straight_time).ravel())[ok]
    sep = np.asarray(min_separation).ravel()
    sep = sep[np.isfinite(sep)]

    def rate(kind: Outcome) -> float:
        return float(np.mean(outcome == kind)) if n else float("nan")

    return Metrics(
        trajectories=n,
        success_rate=rate(Outcome.SUCCESS),
        collision_rate=rate(Outcome.COLLISION),
        disconnection_rate=rate(Outcome.DISCONNECTION),
        stuck_rate=rate(Outcome.STUCK),
        amt_s=float(extra.mean()) if extra.size else float("nan"),
        extra_time_p50_s=float(np.percentile(extra, 50)) if extra.size else float("nan"),
        extra_time_p90_s=float(np.percentile(extra, 90)) if extra.size else float("nan"),
        min_separation_m=float(sep.min()) if sep.size else float("nan"),
    )
