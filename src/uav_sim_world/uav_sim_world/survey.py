"""Survey measurements: the SINR a UAV measures at seeded points spread over a deployment.

The SINR network learns where coverage is from measured (position, SINR) pairs. Flights from
start to destination measure only along their lines, so they leave most of the area, and most
holes, unmeasured; a survey (in the field, a lawnmower flight at the UAVs' altitude) measures it
evenly. The trainer's D_w starts with a survey of the training deployment and, optionally, of
members of the deployment family, so the SINR network predicts coverage from GBS geometry it
never flew in (``TrainConfig.sinr_survey_points``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_msgs_py.scenario import Scenario
from uav_cellular_model.radio import RadioModel, to_db


@dataclass(frozen=True)
class Survey:
    """Measured SINR (dB) at positions (N, 2) with the deployment's active GBSs (K, 2)."""

    positions: np.ndarray
    sinr_db: np.ndarray
    gbs_xy: np.ndarray


def survey(scenario: Scenario, points: int, seed: int) -> Survey:
    """The SINR measured (N_m fading draws averaged, as a UAV measures) at ``points`` uniform
    positions over the scenario's area at the UAVs' altitude, all drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    area = scenario.area
    positions = np.stack([rng.uniform(area.x_min, area.x_max, points),
                          rng.uniform(area.y_min, area.y_max, points)], axis=-1)
    sinr, _ = RadioModel(scenario).measure(positions, rng)
    return Survey(positions, to_db(sinr), scenario.active_gbs_xy)
