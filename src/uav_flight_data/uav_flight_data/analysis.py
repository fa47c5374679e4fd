"""What a recorded flight amounts to (no rclpy): per-UAV outcomes, separations, disconnection
spells, and the fleet's Section VI rates computed by the simulator's own ``metrics.summarise``
(so SR, CR, DR, stuck and AMT carry ``uav-eval``'s JSON keys and formula)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uav_flight_data.flight import Flight, Track
from uav_msgs_py.geometry import min_distance_in_step
from uav_msgs_py.outcomes import Outcome
from uav_sim_world.metrics import summarise

STEP_SLACK = 1.5
"""Consecutive common samples at most this many median steps apart are joined by straight flight."""


@dataclass(frozen=True)
class Spell:
    """A run of SINR samples below the threshold: from its first one to the first one back above
    (or to its last one, if the recording ends disconnected)."""

    start_s: float
    end_s: float
    samples: int
    min_sinr_db: float

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


def disconnection_spells(track: Track) -> list[Spell]:
    """The UAV's spells with measured SINR below its ``threshold_db``."""
    below = track.sinr_db < track.threshold_db
    spells, k, n = [], 0, len(below)
    while k < n:
        if not below[k]:
            k += 1
            continue
        j = k
        while j < n and below[j]:
            j += 1
        end = track.sinr_t[j] if j < n else track.sinr_t[j - 1]
        spells.append(Spell(float(track.sinr_t[k]), float(end), j - k, float(track.sinr_db[k:j].min())))
        k = j
    return spells


def pair_separation(a: Track, b: Track) -> float:
    """Smallest centre distance of two UAVs over their common samples, straight flight between
    consecutive ones (the simulator's within-step closest approach); inf without any."""
    common, ia, ib = np.intersect1d(a.t, b.t, return_indices=True)
    if not common.size:
        return math.inf
    rel = a.xy[ia] - b.xy[ib]
    best = float(np.sqrt((rel ** 2).sum(axis=1)).min())
    if common.size > 1:
        gaps = np.diff(common)
        joined = gaps <= STEP_SLACK * np.median(gaps)
        velocity = np.diff(rel, axis=0) / gaps[:, None]
        closest = min_distance_in_step(rel[:-1][joined], velocity[joined], gaps[joined])
        if closest.size:
            best = min(best, float(closest.min()))
    return best


def min_separations(flight: Flight) -> dict[int, float]:
    """Each UAV's smallest distance to any other UAV (inf: never seen with another)."""
    uavs = sorted(flight.tracks)
    out = {u: math.inf for u in uavs}
    for i, u in enumerate(uavs):
        for v in uavs[i + 1:]:
            d = pair_separation(flight.tracks[u], flight.tracks[v])
            out[u], out[v] = min(out[u], d), min(out[v], d)
    return out


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def report(flight: Flight) -> dict:
    """The JSON report: ``uav-eval``'s keys for the fleet, then one entry per UAV."""
    uavs = sorted(set(flight.tracks) | set(flight.outcomes))
    seps = min_separations(flight)
    rows = [flight.outcomes.get(u) for u in uavs]
    names = [r.outcome if r else "flying" for r in rows]
    end = np.array([r.end_time_s if r else math.nan for r in rows], dtype=float)
    straight = np.array([r.straight_time_s if r else math.nan for r in rows], dtype=float)
    sep = np.array([seps.get(u, math.inf) for u in uavs], dtype=float)
    metrics = summarise(np.array([Outcome[n.upper()] for n in names], dtype=np.int8), end, straight, sep)
    custom = flight.custom_data
    per_uav = []
    for u, name, e, s in zip(uavs, names, end, straight):
        track = flight.tracks.get(u)
        spells = disconnection_spells(track) if track is not None else []
        per_uav.append({
            "uav": u, "outcome": name, "end_time_s": _finite(e), "straight_time_s": _finite(s),
            "extra_time_s": _finite(e - s) if name == "success" else None,
            "min_separation_m": _finite(seps.get(u, math.inf)),
            "odometry_samples": 0 if track is None else int(track.t.size),
            "path_length_m": 0.0 if track is None or track.t.size < 2 else
            float(np.sqrt((np.diff(track.xy, axis=0) ** 2).sum(axis=1)).sum()),
            "sinr_samples": 0 if track is None else int(track.sinr_t.size),
            "sinr_threshold_db": None if track is None else _finite(track.threshold_db),
            "sinr_min_db": None if track is None or not track.sinr_t.size else float(track.sinr_db.min()),
            "sinr_mean_db": None if track is None or not track.sinr_t.size else float(track.sinr_db.mean()),
            "disconnection_spells": [{"start_s": sp.start_s, "end_s": sp.end_s, "duration_s": sp.duration_s,
                                      "samples": sp.samples, "min_sinr_db": sp.min_sinr_db} for sp in spells],
        })
    fleet = {"policy": custom.get("policy"), "scenario": custom.get("scenario"), "agents": len(uavs),
             "episodes": 1, "seed": int(custom["seed"]) if custom.get("seed", "").isdigit() else None,
             **{k: _finite(v) for k, v in metrics.as_dict().items()}, "wall_time_s": flight.duration_s}
    return {**fleet, "bag": str(flight.path), "case": custom.get("case"), "uavs": per_uav,
            "bad_messages": flight.bad_messages}
