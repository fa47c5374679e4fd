"""A family of deployments: seeded random GBS layouts, outages, areas, radios and vehicle lags.

``sample_deployment(base, seed, ...)`` draws one member as a scenario mapping that ``extends``
the base (written to YAML by ``uav-scenario sample``, or built directly with
``scenario_from_mapping``). Training draws members from training seeds and the generalisation
table measures members drawn from test seeds, so no measured deployment was trained on or
ships in the repository. Ranges (issue 21):

- layout: a jittered grid, uniform (with a minimum spacing) or hexagonal, at the paper's GBS
  density (12 per 400 m x 300 m) times 0.8-1.3, in an area 300-800 m wide (aspect 0.6-1);
- outages: 0-3 GBSs switched off;
- radio (``radio=True``): H_V 50-100 m, tilt 6-15 deg, 3 dB beam 15-35 deg, T_s -4 to -3 dB;
- vehicle: velocity time constant tau 0-0.4 s.
"""

from __future__ import annotations

import math

import numpy as np

from uav_msgs_py.scenario import load_scenario

LAYOUTS = ("grid", "uniform", "hexagonal")
PAPER_DENSITY = 12 / (400.0 * 300.0)
"""GBSs per square metre in the paper's deployment."""
DENSITY_SCALE = (0.8, 1.3)
WIDTH_M = (300.0, 800.0)
ASPECT = (0.6, 1.0)
MAX_OUTAGES = 3
ALTITUDE_M = (50.0, 100.0)
TILT_DEG = (6.0, 15.0)
BEAMWIDTH_DEG = (15.0, 35.0)
THRESHOLD_DB = (-4.0, -3.0)
TAU_S = (0.0, 0.4)
EDGE_M = 5.0
"""GBSs stay this far inside the area."""
FAMILY_SPAWN_KEY = 0xDE9
"""Separates a deployment's random stream from the case and fading streams of the same seed."""


def _grid(rng: np.random.Generator, count: int, width: float, height: float) -> np.ndarray:
    cols = max(1, round(math.sqrt(count * width / height)))
    rows = max(1, math.ceil(count / cols))
    sx, sy = width / cols, height / rows
    xy = np.array([[(c + 0.5) * sx, (r + 0.5) * sy] for r in range(rows) for c in range(cols)])
    jitter = rng.uniform(0.0, 0.35) * min(sx, sy)
    return xy + rng.uniform(-jitter, jitter, xy.shape)


def _hexagonal(rng: np.random.Generator, count: int, width: float, height: float) -> np.ndarray:
    """A jittered hexagonal lattice of at least ``count`` sites (the spacing shrinks until whole
    rows and columns of the area hold them)."""
    spacing = math.sqrt(2.0 * width * height / (math.sqrt(3.0) * count))
    while max(1, int(height / (spacing * math.sqrt(3.0) / 2.0))) * max(1, int(width / spacing)) < count:
        spacing *= 0.95
    dy = spacing * math.sqrt(3.0) / 2.0
    rows = [(r, (r + 0.5) * dy) for r in range(max(1, int(height / dy)))]
    xy = np.array([[(c + 0.5 + 0.5 * (r % 2)) * spacing, y] for r, y in rows
                   for c in range(max(1, int(width / spacing)))])
    return xy + rng.uniform(-0.1, 0.1, xy.shape) * spacing


def _uniform(rng: np.random.Generator, count: int, width: float, height: float) -> np.ndarray:
    spacing = 0.5 * math.sqrt(width * height / count)
    xy: list[np.ndarray] = []
    for _ in range(200 * count):
        p = rng.uniform([0.0, 0.0], [width, height])
        if all(np.hypot(*(p - q)) >= spacing for q in xy):
            xy.append(p)
            if len(xy) == count:
                break
    return np.array(xy)


PLACERS = {"grid": _grid, "uniform": _uniform, "hexagonal": _hexagonal}


def sample_deployment(base: str, seed: int, radio: bool = False, layout: str | None = None,
                      size_m: tuple[float, float] | None = None, gbs: int | None = None,
                      outages: int | None = None, tau: bool = True) -> dict:
    """One member of the family as a scenario mapping extending ``base`` (a scenario name or file).

    Every draw comes from ``seed``; the keyword arguments pin what they name (a 3000 x 2000 m
    city with about 100 GBSs: ``size_m=(3000, 2000), gbs=100``). ``radio`` also draws the
    radio; ``tau`` the vehicles' velocity lag."""
    observed = load_scenario(base).radio.observed_gbs
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(FAMILY_SPAWN_KEY,)))
    kind = layout or LAYOUTS[int(rng.integers(len(LAYOUTS)))]
    if kind not in PLACERS:
        raise ValueError(f"layout must be one of {', '.join(LAYOUTS)}, got {kind!r}")
    if size_m is None:
        width = float(rng.uniform(*WIDTH_M))
        size_m = (round(width), round(width * float(rng.uniform(*ASPECT))))
    width, height = (float(v) for v in size_m)
    off = int(rng.integers(0, MAX_OUTAGES + 1)) if outages is None else outages
    count = gbs if gbs is not None else round(PAPER_DENSITY * width * height
                                              * float(rng.uniform(*DENSITY_SCALE)))
    count = max(count, observed + off)
    xy = PLACERS[kind](rng, count, width, height)
    xy = np.clip(xy, EDGE_M, [width - EDGE_M, height - EDGE_M]).round(1)
    switched = sorted(int(i) for i in rng.choice(len(xy), size=min(off, len(xy) - observed),
                                                  replace=False))
    doc: dict = {
        "extends": base,
        "name": f"family-{seed}",
        "description": f"deployment family member {seed}: {kind} layout of {len(xy)} GBSs "
                       f"({len(switched)} off) over {width:g} x {height:g} m"
                       + (", random radio" if radio else ""),
        "area": {"x_min": 0.0, "x_max": width, "y_min": 0.0, "y_max": height},
        "gbs": {"grid": None, "positions": xy.tolist(), "switched_off": switched},
    }
    if radio:
        doc["radio"] = {"tilt_deg": round(float(rng.uniform(*TILT_DEG)), 2),
                        "beamwidth_3db_deg": round(float(rng.uniform(*BEAMWIDTH_DEG)), 2),
                        "sinr_threshold_db": round(float(rng.uniform(*THRESHOLD_DB)), 2)}
        doc["uav"] = {"altitude_m": round(float(rng.uniform(*ALTITUDE_M)), 1)}
    if tau:
        doc.setdefault("uav", {})["velocity_time_constant_s"] = round(float(rng.uniform(*TAU_S)), 2)
    return doc
