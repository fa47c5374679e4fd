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


def min_separations(tracks: dict[int, Track]) -> dict[int, float]:
    """Each UAV's smallest distance to any other UAV (inf: never seen with another)."""
    uavs = sorted(tracks)
    out = {u: math.inf for u in uavs}
    for i, u in enumerate(uavs):
        for v in uavs[i + 1:]:
            d = pair_separation(tracks[u], tracks[v])
            out[u], out[v] = min(out[u], d), min(out[v], d)
    return out


@dataclass(frozen=True)
class Episode:
    """One case: from its first ``/world/outcomes`` message to the next case's (a loop run flies
    several), with its final outcome table."""

    start_s: float
    end_s: float
    outcomes: dict


def episodes(flight: Flight) -> list[Episode]:
    """The cases of the flight: a new one starts where every UAV flies again after all had ended."""
    log = flight.outcome_log
    if not log:
        return [Episode(-math.inf, math.inf, {})]

    def ended(table: dict) -> bool:
        return bool(table) and all(row.outcome is not Outcome.FLYING for row in table.values())

    starts = [0] + [k for k in range(1, len(log)) if ended(log[k - 1][1])
                    and all(row.outcome is Outcome.FLYING for row in log[k][1].values())]
    bounds = [-math.inf] + [log[k][0] for k in starts[1:]] + [math.inf]
    ends = starts[1:] + [len(log)]
    return [Episode(bounds[n], bounds[n + 1], log[ends[n] - 1][1]) for n in range(len(starts))]


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def uav_row(uav: int, row, track: Track | None, separation: float) -> dict:
    """One UAV's entry of the report (``row`` its outcome record, None while flying)."""
    outcome = row.outcome if row else Outcome.FLYING
    end, straight = (row.end_time_s, row.straight_time_s) if row else (math.nan, math.nan)
    has_sinr = track is not None and track.sinr_t.size > 0
    return {
        "uav": uav, "outcome": outcome.label, "end_time_s": _finite(end), "straight_time_s": _finite(straight),
        "extra_time_s": _finite(end - straight) if outcome is Outcome.SUCCESS else None,
        "min_separation_m": _finite(separation),
        "odometry_samples": 0 if track is None else int(track.t.size),
        "path_length_m": 0.0 if track is None or track.t.size < 2 else
        float(np.sqrt((np.diff(track.xy, axis=0) ** 2).sum(axis=1)).sum()),
        "sinr_samples": 0 if track is None else int(track.sinr_t.size),
        "sinr_threshold_db": None if track is None else _finite(track.threshold_db),
        "sinr_min_db": float(track.sinr_db.min()) if has_sinr else None,
        "sinr_mean_db": float(track.sinr_db.mean()) if has_sinr else None,
        "disconnection_spells": [{"start_s": sp.start_s, "end_s": sp.end_s, "duration_s": sp.duration_s,
                                  "samples": sp.samples, "min_sinr_db": sp.min_sinr_db}
                                 for sp in (disconnection_spells(track) if has_sinr else [])],
    }


def report(flight: Flight) -> dict:
    """The JSON report: ``uav-eval``'s keys over the finished cases (all cases if none finished),
    then one entry per UAV and case (``episode`` counts the cases from 0)."""
    rows = []
    for n, episode in enumerate(episodes(flight)):
        tracks = {u: t.window(episode.start_s, episode.end_s) for u, t in flight.tracks.items()}
        tracks = {u: t for u, t in tracks.items() if t.t.size or t.sinr_t.size}
        seps = min_separations(tracks)
        for u in sorted(set(tracks) | set(episode.outcomes)):
            row = uav_row(u, episode.outcomes.get(u), tracks.get(u), seps.get(u, math.inf))
            rows.append({"episode": n, **row})
    unfinished = {r["episode"] for r in rows if Outcome.from_label(r["outcome"]) is Outcome.FLYING}
    counted = [r for r in rows if r["episode"] not in unfinished] or rows
    codes = np.array([Outcome.from_label(r["outcome"]) for r in counted], dtype=np.int8)

    def column(key: str) -> np.ndarray:
        return np.array([math.inf if r[key] is None and key == "min_separation_m" else
                         math.nan if r[key] is None else r[key] for r in counted], dtype=float)

    metrics = summarise(codes, column("end_time_s"), column("straight_time_s"), column("min_separation_m"))
    custom = flight.custom_data
    fleet = {"policy": custom.get("policy"), "scenario": custom.get("scenario"),
             "agents": len({r["uav"] for r in rows}), "episodes": len({r["episode"] for r in counted}) or 1,
             "seed": int(custom["seed"]) if custom.get("seed", "").isdigit() else None,
             **{k: _finite(v) for k, v in metrics.as_dict().items()}, "wall_time_s": flight.duration_s}
    return {**fleet, "bag": str(flight.path), "case": custom.get("case"), "uavs": rows,
            "bad_messages": flight.bad_messages}
