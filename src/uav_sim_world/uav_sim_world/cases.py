"""Seeded test-case generators: random interacting pairs, swaps (Fig. 5) and circles.

Every case is winnable: starts and destinations lie inside coverage, at least
``min_start_goal_distance_m`` apart, and joined by a path on which every check instant can fall
inside coverage (holes narrower than T_t * v_max can be crossed between two checks). Seeds fall in
disjoint ranges for training, validation and test, so no test case is ever trained on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from uav_msgs_py.scenario import Scenario
from uav_cellular_model.coverage import coverage_map, crossable

SPLITS: dict[str, tuple[int, int]] = {
    "train": (0, 1_000_000),
    "validation": (1_000_000, 2_000_000),
    "test": (2_000_000, 3_000_000),
}
KINDS = ("random", "swap", "circle")
_KIND_CODE = {kind: i for i, kind in enumerate(KINDS)}
MAX_TRIES = 20_000
MAX_REDRAWS = 20
"""A seed whose draw cannot place every UAV draws again from its sub-streams 1, 2, ... (same seed,
same case, always); only a scenario where no draw succeeds fails."""


class CaseError(RuntimeError):
    """No winnable case could be drawn (e.g. a scenario with too little coverage)."""


class _PlacementFailed(CaseError):
    """This draw could not place every UAV; another draw of the same seed may."""


def split_of(seed: int) -> str:
    """The split ('train', 'validation', 'test') a case seed belongs to."""
    for name, (lo, hi) in SPLITS.items():
        if lo <= seed < hi:
            return name
    raise ValueError(f"seed {seed} is outside every split range {SPLITS}")


@dataclass(frozen=True)
class Case:
    """Starts and destinations of one episode, reproducible from (scenario, kind, agents, seed)."""

    seed: int
    kind: str
    starts: np.ndarray  # (J, 2)
    goals: np.ndarray   # (J, 2)

    @property
    def agents(self) -> int:
        return len(self.starts)


class CaseGenerator:
    """Draws winnable cases for one scenario; the passability raster is computed once."""

    def __init__(self, scenario: Scenario, resolution_m: float = 2.0):
        self.scenario = scenario
        self.cov = coverage_map(scenario, resolution_m=resolution_m)
        uav = scenario.uav
        self.clearance = 4.0 * uav.radius_m
        grid_xy = np.stack(np.meshgrid(self.cov.xs, self.cov.ys), axis=-1)
        free = np.ones(self.cov.covered.shape, dtype=bool)
        for x, y, radius in scenario.obstacles:
            free &= np.hypot(grid_xy[..., 0] - x, grid_xy[..., 1] - y) > radius + uav.radius_m
        passable = crossable(self.cov.covered, resolution_m, uav.max_speed_mps,
                             scenario.timing.connectivity_window_s) & free
        self.labels, _ = ndimage.label(passable)
        margin = np.hypot(grid_xy[..., 0] - np.clip(grid_xy[..., 0], scenario.area.x_min + self.clearance,
                                                    scenario.area.x_max - self.clearance),
                          grid_xy[..., 1] - np.clip(grid_xy[..., 1], scenario.area.y_min + self.clearance,
                                                    scenario.area.y_max - self.clearance)) == 0
        endpoint = self.cov.covered & free & margin
        endpoint &= ndimage.binary_erosion(self.cov.covered, iterations=1)
        self.endpoints = grid_xy[endpoint]
        if len(self.endpoints) == 0:
            raise CaseError(f"{scenario.source}: no covered free cell to start or end in")

    def _component(self, xy: np.ndarray) -> np.ndarray:
        row, col = self.cov.cell_of(xy)
        return self.labels[row, col]

    def valid_endpoint(self, xy: np.ndarray) -> np.ndarray:
        """Inside the area with clearance, inside coverage, outside obstacles."""
        a = self.scenario.area
        c = self.clearance
        inside = ((xy[..., 0] >= a.x_min + c) & (xy[..., 0] <= a.x_max - c)
                  & (xy[..., 1] >= a.y_min + c) & (xy[..., 1] <= a.y_max - c))
        row, col = self.cov.cell_of(xy)
        return inside & self.cov.covered[row, col] & (self.labels[row, col] > 0)

    def winnable(self, start: np.ndarray, goal: np.ndarray) -> bool:
        """Both endpoints valid, far enough apart, and in one passable component."""
        ok = self.valid_endpoint(np.stack([start, goal]))
        far = np.hypot(*(goal - start)) >= self.scenario.min_start_goal_distance_m
        return bool(ok.all() and far and self._component(start) == self._component(goal))

    def make(self, kind: str, agents: int, seed: int, split: str | None = None) -> Case:
        """Draw one case; ``split`` (if given) asserts the seed belongs to it."""
        if kind not in _KIND_CODE:
            raise ValueError(f"unknown case kind {kind!r}; choose from {KINDS}")
        if split is not None and split_of(seed) != split:
            raise ValueError(f"seed {seed} is not in the {split} range {SPLITS[split]}")
        maker = {"random": self._random, "swap": self._swap, "circle": self._circle}[kind]
        for redraw in range(MAX_REDRAWS):
            key = (seed, _KIND_CODE[kind], agents) + ((redraw,) if redraw else ())
            try:
                starts, goals = maker(agents, np.random.default_rng(key))
            except _PlacementFailed as failed:
                reason = failed
                continue
            return Case(seed, kind, starts, goals)
        raise CaseError(f"{self.scenario.source}: no winnable {kind} case of {agents} UAVs in "
                        f"{MAX_REDRAWS} draws of seed {seed} ({reason}); the covered area is probably "
                        f"too small or too split for {agents} missions of at least "
                        f"{self.scenario.min_start_goal_distance_m:g} m")

    def make_many(self, kind: str, agents: int, first_seed: int, count: int) -> list[Case]:
        return [self.make(kind, agents, first_seed + i) for i in range(count)]

    def _separated(self, points: list[np.ndarray], candidate: np.ndarray) -> bool:
        return all(np.hypot(*(candidate - p)) >= self.clearance for p in points)

    def _random_pair(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        for _ in range(MAX_TRIES):
            start, goal = self.endpoints[rng.integers(len(self.endpoints), size=2)]
            if self.winnable(start, goal):
                return start, goal
        raise CaseError(f"{self.scenario.source}: no winnable start/destination pair found")

    def _random(self, agents: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Agent 0 random; each later agent's straight path meets an earlier one's at one instant."""
        vmax = self.scenario.uav.max_speed_mps
        start, goal = self._random_pair(rng)
        starts, goals = [start], [goal]
        for _ in range(1, agents):
            for _ in range(MAX_TRIES):
                partner = rng.integers(len(starts))
                s, g = starts[partner], goals[partner]
                travel = np.hypot(*(g - s))
                tau = rng.uniform(0.15, 0.85) * travel / vmax
                meet = s + (g - s) / travel * vmax * tau
                angle = rng.uniform(-np.pi, np.pi)
                u = np.array([np.cos(angle), np.sin(angle)])
                new_start = meet - u * vmax * tau
                length = rng.uniform(max(self.scenario.min_start_goal_distance_m, vmax * tau * 1.15),
                                     max(self.scenario.min_start_goal_distance_m, vmax * tau * 1.15) + 150.0)
                new_goal = new_start + u * length
                if (self.winnable(new_start, new_goal) and self._separated(starts, new_start)
                        and self._separated(goals, new_goal)):
                    starts.append(new_start)
                    goals.append(new_goal)
                    break
            else:
                raise _PlacementFailed(f"could not place agent {len(starts)} of {agents}")
        return np.array(starts), np.array(goals)

    def _swap(self, agents: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Pairs of UAVs that trade places: each one's destination is the other's start."""
        if agents % 2:
            raise ValueError("swap cases need an even number of UAVs")
        starts: list[np.ndarray] = []
        goals: list[np.ndarray] = []
        for _ in range(agents // 2):
            for _ in range(MAX_TRIES):
                a, b = self._random_pair(rng)
                if self._separated(starts, a) and self._separated(starts, b):
                    starts += [a, b]
                    goals += [b, a]
                    break
            else:
                raise _PlacementFailed("could not place a swap pair")
        return np.array(starts), np.array(goals)

    def _circle(self, agents: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """UAVs spread on a circle, each flying to the antipode (small angular jitter allowed)."""
        a = self.scenario.area
        half = self.scenario.min_start_goal_distance_m / 2.0
        for _ in range(MAX_TRIES):
            radius = rng.uniform(half, min(a.size) / 2.0)
            centre = np.array([rng.uniform(a.x_min + radius, a.x_max - radius),
                               rng.uniform(a.y_min + radius, a.y_max - radius)])
            angles = (rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(agents) / agents
                      + rng.uniform(-0.25, 0.25, agents) * np.pi / agents)
            ring = centre + radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
            anti = 2 * centre - ring
            if all(self.winnable(s, g) for s, g in zip(ring, anti)):
                gaps = np.hypot(*(ring[:, None] - ring[None]).transpose(2, 0, 1))
                if agents == 1 or gaps[~np.eye(agents, dtype=bool)].min() >= self.clearance:
                    return ring, anti
        raise CaseError(f"{self.scenario.source}: no winnable circle of {agents} UAVs found")
