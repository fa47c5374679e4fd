"""Trajectory figures drawn like the paper's: dots per UAV over the coverage map, crosses at goals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from uav_msgs_py.scenario import Scenario
from uav_cellular_model.coverage import coverage_map
from uav_cellular_model.plotting import draw_coverage
from uav_sim_world.cases import Case

COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown",
           "tab:pink", "tab:cyan", "tab:olive", "tab:gray")


def flown_path(path: np.ndarray) -> np.ndarray:
    """A UAV's recorded positions (T, 2) up to the step after its last move (a finished UAV stays put)."""
    moved = np.flatnonzero(np.any(np.diff(path, axis=0) != 0, axis=1))
    return path[:moved[-1] + 2] if moved.size else path[:1]


def draw_trajectories(ax, case: Case, trajectory: np.ndarray, every: int = 2) -> None:
    """Dots along each UAV's path (every ``every`` steps), a ring at its start, a cross at its goal."""
    for j in range(case.agents):
        colour = COLOURS[j % len(COLOURS)]
        path = flown_path(trajectory[:, j])[::every]
        ax.plot(path[:, 0], path[:, 1], ".", color=colour, markersize=3)
        ax.plot(*case.starts[j], "o", mfc="none", color=colour, markersize=7)
        ax.plot(*case.goals[j], "x", color=colour, markersize=9, mew=2)


def save_trajectory_png(scenario: Scenario, cases: list[Case], trajectories: list[np.ndarray],
                        path: str | Path, title: str = "", columns: int = 3) -> Path:
    """One panel per recorded episode over the scenario's coverage map."""
    count = len(trajectories)
    if count == 0:
        raise ValueError("no recorded trajectories to plot")
    cols = min(columns, count)
    rows = int(np.ceil(count / cols))
    fig = Figure(figsize=(4.2 * cols, 3.4 * rows), dpi=90)
    cov = coverage_map(scenario)
    for k, (case, traj) in enumerate(zip(cases, trajectories)):
        ax = fig.add_subplot(rows, cols, k + 1)
        draw_coverage(ax, scenario, cov)
        draw_trajectories(ax, case, traj)
        ax.set_title(f"case seed {case.seed}", fontsize=9)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path
