"""Direct tests of uav-analyze's core (no bag): disconnection spells and separations between
recorded tracks, including the closest approach between two samples."""

from __future__ import annotations

import math

import numpy as np

from uav_flight_data.analysis import disconnection_spells, min_separations, pair_separation
from uav_flight_data.flight import Track


def track(uav: int, t, xy, sinr_db=(), threshold_db: float = -3.0) -> Track:
    t, xy = np.asarray(t, dtype=float), np.asarray(xy, dtype=float)
    sinr_t = t[:len(sinr_db)]
    return Track(uav, t, xy, np.zeros(len(t)), np.zeros((len(t), 2)), sinr_t, np.asarray(sinr_db, dtype=float),
                 np.zeros(len(sinr_db), dtype=int), threshold_db, None)


def test_spells_run_from_the_first_sample_below_to_the_first_back_above_or_the_end():
    t = np.arange(8) * 0.5
    a = track(0, t, np.zeros((8, 2)), sinr_db=[0, -4, -5, 0, 0, -6, -3.5, -4])
    spells = disconnection_spells(a)
    assert [(s.start_s, s.end_s, s.samples, s.min_sinr_db) for s in spells] == [
        (0.5, 1.5, 2, -5.0), (2.5, 3.5, 3, -6.0)]           # the last one ends with the recording
    assert spells[0].duration_s == 1.0
    assert disconnection_spells(track(0, t, np.zeros((8, 2)), sinr_db=[0.0] * 8)) == []


def test_separation_takes_the_closest_approach_between_samples_and_only_common_stamps():
    t = [0.0, 1.0, 2.0]
    a = track(0, t, [[0, 0], [10, 0], [20, 0]])
    b = track(1, t, [[20, 1], [10, 1], [0, 1]])            # head-on, crossing between samples
    c = track(2, [5.0, 6.0], [[0, 50], [0, 60]])            # never recorded with the others
    assert math.isclose(pair_separation(a, b), 1.0, abs_tol=1e-9)
    assert pair_separation(a, c) == math.inf
    assert min_separations({0: a, 1: b, 2: c}) == {0: pair_separation(a, b), 1: pair_separation(a, b), 2: math.inf}
