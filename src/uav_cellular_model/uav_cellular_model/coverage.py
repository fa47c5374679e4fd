"""Coverage maps: where the no-fading SINR of eq. (Eq:SINR) reaches T_s, on a raster at any altitude."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_msgs_py.scenario import Scenario
from uav_cellular_model.radio import RadioModel, to_db

CROSSABLE_FRACTION = 0.45
"""Cells within this fraction of v_max T_t of coverage are passable: a gap up to 0.9 v_max T_t
wide is crossed between two connectivity checks, with a little to spare."""


@dataclass(frozen=True)
class CoverageMap:
    """A raster of no-fading SINR over the scenario area; cell (i, j) is centred at (xs[j], ys[i])."""

    xs: np.ndarray
    ys: np.ndarray
    sinr_db: np.ndarray
    threshold_db: float
    resolution_m: float

    @property
    def covered(self) -> np.ndarray:
        return self.sinr_db >= self.threshold_db

    @property
    def covered_fraction(self) -> float:
        return float(self.covered.mean())

    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row and column of the cell containing each position (..., 2), clipped to the raster."""
        xy = np.asarray(xy, dtype=float)
        col = np.clip(np.floor((xy[..., 0] - self.xs[0]) / self.resolution_m + 0.5).astype(int),
                      0, len(self.xs) - 1)
        row = np.clip(np.floor((xy[..., 1] - self.ys[0]) / self.resolution_m + 0.5).astype(int),
                      0, len(self.ys) - 1)
        return row, col

    def is_covered(self, xy: np.ndarray) -> np.ndarray:
        row, col = self.cell_of(xy)
        return self.covered[row, col]

    def percentiles_db(self, qs: tuple[float, ...] = (10, 50, 90)) -> dict[str, float]:
        return {f"sinr_db_p{int(q)}": float(np.percentile(self.sinr_db, q)) for q in qs}


def coverage_map(scenario: Scenario, altitude_m: float | None = None,
                 resolution_m: float = 2.0) -> CoverageMap:
    """Rasterise the scenario's no-fading serving SINR at ``altitude_m`` (default: the UAVs' H_V)."""
    area = scenario.area
    xs = np.arange(area.x_min + resolution_m / 2, area.x_max, resolution_m)
    ys = np.arange(area.y_min + resolution_m / 2, area.y_max, resolution_m)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1)
    sinr, _ = RadioModel(scenario, altitude_m).sinr(grid)
    return CoverageMap(xs, ys, to_db(sinr), scenario.radio.sinr_threshold_db, resolution_m)


def crossable(covered: np.ndarray, resolution_m: float, max_speed_mps: float,
              window_s: float) -> np.ndarray:
    """The cells (rows, cols) a UAV may pass: covered ones, and gap cells within
    ``CROSSABLE_FRACTION`` x v_max T_t of coverage (the case generator's winnability and every
    route planner use the same rule)."""
    from scipy import ndimage  # only the generator and planners need it, not the cellular node

    if not covered.any():
        return np.zeros(covered.shape, dtype=bool)
    to_cover = ndimage.distance_transform_edt(~covered) * resolution_m
    return to_cover <= CROSSABLE_FRACTION * max_speed_mps * window_s
