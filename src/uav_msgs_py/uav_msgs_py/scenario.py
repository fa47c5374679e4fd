"""Scenario files: the shared description of one world (area, GBSs, radio, UAVs, timing, obstacles).

A scenario is a YAML file validated into frozen dataclasses. Every node and tool takes the same
file, so the simulator, the cellular model and the policies agree on the world they share.
Files may ``extends:`` another scenario by name and override any field (``null`` removes an
inherited field). The schema is in
``docs/scenarios.md``.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

SCENARIO_DIR_PACKAGE = "uav_msgs_py.scenarios"


class ScenarioError(ValueError):
    """A scenario file is missing, malformed or inconsistent; the message names the file and field."""


@dataclass(frozen=True)
class Area:
    """Rectangular flight area in the ``map`` frame (ENU, metres)."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    @property
    def size(self) -> tuple[float, float]:
        return (self.x_max - self.x_min, self.y_max - self.y_min)


@dataclass(frozen=True)
class RadioConfig:
    """Radio parameters of Section II of the paper (plus our documented assumptions)."""

    tx_power_dbw: float
    gbs_height_m: float
    tilt_deg: float
    beamwidth_3db_deg: float
    max_attenuation_db: float
    pathloss_exponent: float
    noise_power_w: float
    sinr_threshold_db: float
    margin_linear: float
    measurements: int
    observed_gbs: int

    @property
    def tx_power_w(self) -> float:
        return 10.0 ** (self.tx_power_dbw / 10.0)

    @property
    def sinr_threshold_linear(self) -> float:
        return 10.0 ** (self.sinr_threshold_db / 10.0)


@dataclass(frozen=True)
class UavConfig:
    """Physical and sensing limits shared by all UAVs (P1.d, P1.e and the collision disc)."""

    altitude_m: float
    radius_m: float
    max_speed_mps: float
    max_turn_rate_dps: float
    comfort_margin_m: float
    observed_neighbours: int
    sensing_range_m: float
    velocity_time_constant_s: float = 0.0
    """τ of the vehicle's first-order velocity loop; 0 (the paper's kinematics): commands act at once."""


@dataclass(frozen=True)
class TimingConfig:
    """Discrete time: step Δt, connectivity window T_t (= n_t Δt) and the stuck limit."""

    step_s: float
    connectivity_window_s: float
    stuck_factor: float

    @property
    def check_every(self) -> int:
        """n_t: connectivity is checked at steps t with t divisible by n_t."""
        return int(round(self.connectivity_window_s / self.step_s))


@dataclass(frozen=True)
class Scenario:
    """One validated world description."""

    name: str
    source: str
    description: str
    area: Area
    radio: RadioConfig
    uav: UavConfig
    timing: TimingConfig
    gbs_xy: np.ndarray = field(repr=False)
    gbs_active: np.ndarray = field(repr=False)
    obstacles: np.ndarray = field(repr=False)
    min_start_goal_distance_m: float = 150.0
    gbs_height_m: np.ndarray | None = field(default=None, repr=False)
    """Per-GBS mast heights H_B (K,) where the file gives them (``gbs.heights_m``); None: all
    masts at ``radio.gbs_height_m``."""
    gbs_tilt_deg: np.ndarray | None = field(default=None, repr=False)
    """Per-GBS down-tilts (K,) where the file gives them (``gbs.tilts_deg``); None: ``radio.tilt_deg``."""

    @property
    def active_gbs_xy(self) -> np.ndarray:
        """Positions (K_on, 2) of the GBSs that serve UAVs; switched-off ones are not broadcast."""
        return self.gbs_xy[self.gbs_active]

    @property
    def active_gbs_height_m(self) -> np.ndarray:
        """Mast heights (K_on,) of the active GBSs (the radio's H_B where none are given)."""
        heights = self.gbs_height_m if self.gbs_height_m is not None else np.full(
            len(self.gbs_xy), self.radio.gbs_height_m)
        return heights[self.gbs_active]

    @property
    def active_gbs_tilt_deg(self) -> np.ndarray:
        """Down-tilts (K_on,) of the active GBSs (the radio's tilt where none are given)."""
        tilts = self.gbs_tilt_deg if self.gbs_tilt_deg is not None else np.full(
            len(self.gbs_xy), self.radio.tilt_deg)
        return tilts[self.gbs_active]


def available_scenarios() -> list[str]:
    """Names of the scenarios shipped with the package."""
    folder = resources.files(SCENARIO_DIR_PACKAGE)
    return sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name, or any scenario file by path."""
    raw, source = _read_with_extends(str(name_or_path), seen=())
    return _build(raw, source)


def scenario_from_mapping(raw: dict, source: str) -> Scenario:
    """A scenario from a mapping as a file would hold it (``extends`` included); ``source``
    names it in errors. Lets tools build scenarios (``deployments.py``) without a file."""
    raw = copy.deepcopy(raw)
    parent = raw.pop("extends", None)
    if parent is not None:
        if not isinstance(parent, str):
            raise ScenarioError(f"{source}: field 'extends': expected a scenario name or path")
        base, _ = _read_with_extends(parent, seen=(source,))
        raw = _deep_merge(base, raw)
    return _build(raw, source)


def _resolve(name_or_path: str) -> Path:
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        if not path.is_file():
            raise ScenarioError(f"{path}: scenario file not found")
        return path
    shipped = resources.files(SCENARIO_DIR_PACKAGE) / f"{name_or_path}.yaml"
    if not shipped.is_file():
        raise ScenarioError(
            f"{name_or_path}: no such scenario; shipped ones are {', '.join(available_scenarios())}"
        )
    return Path(str(shipped))


def _read_with_extends(name_or_path: str, seen: tuple[str, ...]) -> tuple[dict, str]:
    path = _resolve(name_or_path)
    source = str(path)
    if source in seen:
        raise ScenarioError(f"{source}: field 'extends': circular chain {' -> '.join(seen)}")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{source}: not valid YAML: {exc}") from exc
    if not isinstance(raw, dict):
        raise ScenarioError(f"{source}: top level must be a mapping of fields")
    parent = raw.pop("extends", None)
    if parent is None:
        return raw, source
    if not isinstance(parent, str):
        raise ScenarioError(f"{source}: field 'extends': expected a scenario name or path")
    if not Path(parent).is_absolute() and Path(parent).suffix in (".yaml", ".yml"):
        parent = str(path.parent / parent)
    base, _ = _read_with_extends(parent, seen + (source,))
    return _deep_merge(base, raw), source


def _deep_merge(base: dict, override: dict) -> dict:
    merged = copy.deepcopy(base)
    for key, value in override.items():
        if value is None:
            merged.pop(key, None)
        elif isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _deep_merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


class _Fields:
    """Reads typed fields out of one mapping, naming file and dotted field path on error."""

    def __init__(self, source: str, data: Any, prefix: str):
        if not isinstance(data, dict):
            raise ScenarioError(f"{source}: field '{prefix}': expected a mapping")
        self.source, self.data, self.prefix, self.used = source, data, prefix, set()

    def path(self, key: str) -> str:
        return f"{self.prefix}.{key}" if self.prefix else key

    def fail(self, key: str, why: str) -> ScenarioError:
        return ScenarioError(f"{self.source}: field '{self.path(key)}': {why}")

    def get(self, key: str, default: Any = ...) -> Any:
        self.used.add(key)
        if key not in self.data:
            if default is ...:
                raise self.fail(key, "missing")
            return default
        return self.data[key]

    def number(self, key: str, default: Any = ..., check: Callable[[float], bool] | None = None,
               rule: str = "") -> float:
        value = self.get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(key, f"expected a finite number, got {value!r}")
        if check is not None and not check(float(value)):
            raise self.fail(key, f"must be {rule}, got {value!r}")
        return float(value)

    def positive(self, key: str, default: Any = ...) -> float:
        return self.number(key, default, lambda v: v > 0, "> 0")

    def integer(self, key: str, default: Any = ..., minimum: int = 0) -> int:
        value = self.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.fail(key, f"expected an integer >= {minimum}, got {value!r}")
        return int(value)

    def sub(self, key: str, default: Any = ...) -> "_Fields":
        value = self.get(key, default)
        return _Fields(self.source, value, self.path(key))

    def reject_unknown(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise self.fail(unknown[0], f"unknown field (known: {', '.join(sorted(self.used))})")


def _build(raw: dict, source: str) -> Scenario:
    top = _Fields(source, raw, "")
    name = str(top.get("name", Path(source).stem))
    description = str(top.get("description", ""))

    a = top.sub("area")
    area = Area(a.number("x_min"), a.number("x_max"), a.number("y_min"), a.number("y_max"))
    a.reject_unknown()
    if area.x_max <= area.x_min or area.y_max <= area.y_min:
        raise a.fail("x_max", "area must have x_max > x_min and y_max > y_min")

    r = top.sub("radio")
    radio = RadioConfig(
        tx_power_dbw=r.number("tx_power_dbw"),
        gbs_height_m=r.number("gbs_height_m", check=lambda v: v >= 0, rule=">= 0"),
        tilt_deg=r.number("tilt_deg"),
        beamwidth_3db_deg=r.positive("beamwidth_3db_deg"),
        max_attenuation_db=r.number("max_attenuation_db", check=lambda v: v >= 0, rule=">= 0"),
        pathloss_exponent=r.positive("pathloss_exponent"),
        noise_power_w=r.positive("noise_power_w"),
        sinr_threshold_db=r.number("sinr_threshold_db"),
        margin_linear=r.number("margin_linear", check=lambda v: v >= 0, rule=">= 0"),
        measurements=r.integer("measurements", minimum=1),
        observed_gbs=r.integer("observed_gbs", minimum=1),
    )
    r.reject_unknown()

    u = top.sub("uav")
    uav = UavConfig(
        altitude_m=u.positive("altitude_m"),
        radius_m=u.positive("radius_m"),
        max_speed_mps=u.positive("max_speed_mps"),
        max_turn_rate_dps=u.positive("max_turn_rate_dps"),
        comfort_margin_m=u.number("comfort_margin_m", check=lambda v: v >= 0, rule=">= 0"),
        observed_neighbours=u.integer("observed_neighbours", minimum=1),
        sensing_range_m=u.positive("sensing_range_m"),
        velocity_time_constant_s=u.number("velocity_time_constant_s", 0.0, check=lambda v: v >= 0,
                                          rule=">= 0"),
    )
    u.reject_unknown()
    if uav.altitude_m == radio.gbs_height_m:
        raise u.fail("altitude_m", "must differ from radio.gbs_height_m (the UAV antenna gain is 0 there)")

    t = top.sub("timing")
    timing = TimingConfig(
        step_s=t.positive("step_s"),
        connectivity_window_s=t.positive("connectivity_window_s"),
        stuck_factor=t.number("stuck_factor", check=lambda v: v >= 1, rule=">= 1"),
    )
    t.reject_unknown()
    ratio = timing.connectivity_window_s / timing.step_s
    if abs(ratio - round(ratio)) > 1e-9:
        raise t.fail("connectivity_window_s", "must be a whole multiple of timing.step_s (T_t = n_t Δt)")

    gbs_xy, gbs_active, heights, tilts = _build_gbs(top.sub("gbs"), area)
    if heights is not None and np.any(heights == uav.altitude_m):
        raise top.fail("gbs", f"GBS {int(np.argmax(heights == uav.altitude_m))}'s height equals "
                              "uav.altitude_m (the UAV antenna gain is 0 there)")
    if radio.observed_gbs > int(gbs_active.sum()):
        raise r.fail("observed_gbs", f"exceeds the {int(gbs_active.sum())} active GBSs")

    obstacles = _build_obstacles(top, area)
    min_dist = top.positive("min_start_goal_distance_m", 150.0)
    top.reject_unknown()
    return Scenario(name, source, description, area, radio, uav, timing, gbs_xy, gbs_active,
                    obstacles, min_dist, heights, tilts)


def _per_gbs(g: _Fields, key: str, count: int, check: Callable[[float], bool],
             rule: str) -> np.ndarray | None:
    """An optional list of one number per GBS (``heights_m``, ``tilts_deg``), or None."""
    values = g.get(key, None)
    if values is None:
        return None
    if not isinstance(values, list) or len(values) != count:
        raise g.fail(key, f"expected a list of {count} numbers, one per GBS")
    for i, v in enumerate(values):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise g.fail(f"{key}[{i}]", f"expected a finite number, got {v!r}")
        if not check(float(v)):
            raise g.fail(f"{key}[{i}]", f"must be {rule}, got {v!r}")
    return np.asarray(values, dtype=float)


def _build_gbs(g: _Fields, area: Area
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    has_grid, has_list = "grid" in g.data, "positions" in g.data
    if has_grid == has_list:
        raise g.fail("grid", "give exactly one of 'grid' or 'positions'")
    if has_grid:
        grid = g.sub("grid")
        rows, cols = grid.integer("rows", minimum=1), grid.integer("cols", minimum=1)
        spacing = grid.positive("spacing_m")
        origin = grid.get("origin_xy")
        if not (isinstance(origin, list) and len(origin) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in origin)):
            raise grid.fail("origin_xy", f"expected [x, y], got {origin!r}")
        jitter = grid.number("jitter_m", 0.0, lambda v: v >= 0, ">= 0")
        seed = grid.integer("seed", 0)
        grid.reject_unknown()
        xs = origin[0] + spacing * np.arange(cols)
        ys = origin[1] + spacing * np.arange(rows)
        xy = np.array([[x, y] for y in ys for x in xs], dtype=float)
        xy += np.random.default_rng(seed).uniform(-jitter, jitter, size=xy.shape)
    else:
        pos = g.get("positions")
        arr = np.asarray(pos, dtype=object)
        if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0:
            raise g.fail("positions", "expected a non-empty list of [x, y] pairs")
        try:
            xy = np.asarray(pos, dtype=float)
        except (TypeError, ValueError) as exc:
            raise g.fail("positions", f"entries must be numbers ({exc})") from exc
        if not np.all(np.isfinite(xy)):
            raise g.fail("positions", "entries must be finite")
    off = g.get("switched_off", [])
    if not isinstance(off, list) or not all(isinstance(i, int) and not isinstance(i, bool) for i in off):
        raise g.fail("switched_off", f"expected a list of GBS indices, got {off!r}")
    active = np.ones(len(xy), dtype=bool)
    for i in off:
        if not 0 <= i < len(xy):
            raise g.fail("switched_off", f"index {i} out of range 0..{len(xy) - 1}")
        active[i] = False
    heights = _per_gbs(g, "heights_m", len(xy), lambda v: v >= 0, ">= 0")
    tilts = _per_gbs(g, "tilts_deg", len(xy), lambda v: -90 <= v <= 90, "within [-90, 90]")
    g.reject_unknown()
    inside = ((xy[:, 0] >= area.x_min) & (xy[:, 0] <= area.x_max)
              & (xy[:, 1] >= area.y_min) & (xy[:, 1] <= area.y_max))
    if not inside.all():
        raise g.fail("positions" if "positions" in g.data else "grid",
                     f"GBS {int(np.argmin(inside))} lies outside the area")
    return xy, active, heights, tilts


def _build_obstacles(top: _Fields, area: Area) -> np.ndarray:
    items = top.get("obstacles", [])
    if not isinstance(items, list):
        raise top.fail("obstacles", "expected a list of {x, y, radius_m}")
    rows = []
    for i, item in enumerate(items):
        o = _Fields(top.source, item, f"obstacles[{i}]")
        rows.append((o.number("x"), o.number("y"), o.positive("radius_m")))
        o.reject_unknown()
    return np.asarray(rows, dtype=float).reshape(-1, 3)
