"""Coverage-map figures in the style of the paper's Section VI plots, and the trajectory figure
of a flight over its coverage (``uav-analyze``'s and the demo's: ``trajectory_figure``).

Covered zones (no-fading SINR >= T_s) are yellow, uncovered ones dark (or white), active GBSs
are blue triangles, switched-off GBSs black triangles and obstacles / no-fly zones grey discs.
Only matplotlib's object API is used (``matplotlib.figure.Figure``), never ``pyplot``, so the
helpers are safe in nodes, tests and headless CI (Agg) and keep no global state.

``draw_coverage`` only draws on the axes it is given, so later layers (trajectories as dots,
destinations as crosses) can be drawn on top of it::

    fig = Figure(figsize=(6, 4.8)); ax = fig.add_subplot()
    draw_coverage(ax, scenario, cov)
    ax.scatter(xs, ys, s=4, label="UAV 0"); ax.plot(gx, gy, "x", ms=9)
    ax.legend(loc="upper right", fontsize=7)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib import rcParams
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from uav_msgs_py.outcomes import Outcome
from uav_msgs_py.scenario import Scenario
from uav_cellular_model.coverage import CoverageMap

COVERED_COLOR = "#fde725"
"""Yellow of the covered zones (the top of matplotlib's viridis, as in the paper's figures)."""
UNCOVERED_COLORS = {"dark": "#440154", "white": "#ffffff"}
"""Background of the uncovered zones: viridis' dark purple (default) or plain white."""
ACTIVE_GBS_COLOR = "#1f4fd8"
OFF_GBS_COLOR = "black"
OBSTACLE_COLOR = "#8c8c8c"

# z-order of the layers; trajectories drawn later with the default z-order (~2) sit above the
# map but below the GBS markers unless given a larger zorder.
_Z_MAP, _Z_OBSTACLE, _Z_GBS = 0, 1.5, 3


def draw_coverage(ax: Axes, scenario: Scenario, cov: CoverageMap, *, background: str = "dark",
                  legend: bool = True, gbs_size: float = 70.0) -> Axes:
    """Draw ``cov`` (a coverage map of ``scenario``) on ``ax`` and return ``ax``.

    ``background`` is ``"dark"`` (viridis purple, like the paper) or ``"white"``. Every layer
    carries a legend label, so a later ``ax.legend()`` (after adding trajectories) still lists
    the covered zone, the GBSs and the obstacles. Axes are in metres with equal aspect and
    limited to the scenario area.
    """
    if background not in UNCOVERED_COLORS:
        raise ValueError(f"background must be one of {sorted(UNCOVERED_COLORS)}, got {background!r}")
    area = scenario.area
    half = cov.resolution_m / 2.0
    extent = (float(cov.xs[0] - half), float(cov.xs[-1] + half),
              float(cov.ys[0] - half), float(cov.ys[-1] + half))
    cmap = ListedColormap([UNCOVERED_COLORS[background], COVERED_COLOR])
    ax.imshow(cov.covered.astype(np.uint8), origin="lower", extent=extent, cmap=cmap, vmin=0,
              vmax=1, interpolation="nearest", zorder=_Z_MAP)
    # A zero-size proxy patch, so the covered zone appears in any legend built from the axes.
    ax.add_patch(Rectangle((area.x_min, area.y_min), 0.0, 0.0, facecolor=COVERED_COLOR,
                           edgecolor="none", label=f"covered (SINR \u2265 {cov.threshold_db:g} dB)"))

    for i, (x, y, r) in enumerate(np.asarray(scenario.obstacles, dtype=float).reshape(-1, 3)):
        ax.add_patch(Circle((x, y), r, facecolor=OBSTACLE_COLOR, edgecolor="#4d4d4d", lw=0.8,
                            zorder=_Z_OBSTACLE, label="obstacle" if i == 0 else "_nolegend_"))

    edge = "white" if background == "dark" else "none"
    on, off = scenario.gbs_xy[scenario.gbs_active], scenario.gbs_xy[~scenario.gbs_active]
    if len(on):
        ax.scatter(on[:, 0], on[:, 1], marker="^", s=gbs_size, c=ACTIVE_GBS_COLOR, edgecolors=edge,
                   linewidths=0.6, zorder=_Z_GBS, label="GBS")
    if len(off):
        ax.scatter(off[:, 0], off[:, 1], marker="^", s=gbs_size, c=OFF_GBS_COLOR, edgecolors=edge,
                   linewidths=0.6, zorder=_Z_GBS, label="GBS (switched off)")

    ax.set_xlim(area.x_min, area.x_max)
    ax.set_ylim(area.y_min, area.y_max)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if legend:
        outside_legend(ax)
    return ax


def outside_legend(ax: Axes, ncol: int = 4, **kwargs):
    """Legend of every labelled layer, below the x label so it never hides the map."""
    opts = dict(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=ncol, fontsize=8,
                frameon=False, handletextpad=0.4, columnspacing=1.2)
    opts.update(kwargs)
    return ax.legend(**opts)


def coverage_figure(scenario: Scenario, cov: CoverageMap, title: str | None = None,
                    **draw_kwargs) -> Figure:
    """A new Figure with the coverage map on one axes (``draw_kwargs`` go to draw_coverage)."""
    width, height = scenario.area.size
    fig = Figure(figsize=(6.0, max(2.5, 6.0 * height / width * 0.95 + 0.6)))
    ax = fig.add_subplot()
    draw_coverage(ax, scenario, cov, **draw_kwargs)
    if title is None:
        title = (f"{scenario.name}: {cov.covered_fraction:.1%} covered "
                 f"(SINR \u2265 {cov.threshold_db:g} dB)")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def save_coverage_png(scenario: Scenario, cov: CoverageMap, path: str | Path,
                      title: str | None = None, *, dpi: int = 80, **draw_kwargs) -> Path:
    """Render the coverage map to a PNG at ``path`` (parent folders are created); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = coverage_figure(scenario, cov, title, **draw_kwargs)
    fig.savefig(path, dpi=dpi, format="png")
    return path


END_MARKERS = {Outcome.SUCCESS: "o", Outcome.COLLISION: "X", Outcome.DISCONNECTION: "v", Outcome.STUCK: "s",
               Outcome.FLYING: ">"}
"""How a track's end is marked, by its outcome."""


@dataclass(frozen=True)
class FlownTrack:
    """One UAV's flown path for a trajectory figure (map frame, metres)."""

    uav: int
    xy: np.ndarray
    goal: np.ndarray | None
    outcome: Outcome


@dataclass(frozen=True)
class CoverageGrid:
    """A covered/uncovered grid to draw under the tracks: ``covered[row, col]``, rows along +y,
    spanning ``extent`` = (x_min, x_max, y_min, y_max)."""

    covered: np.ndarray
    extent: tuple[float, float, float, float]

    @classmethod
    def of_map(cls, cov: CoverageMap) -> "CoverageGrid":
        half = cov.resolution_m / 2.0
        return cls(cov.covered, (float(cov.xs[0] - half), float(cov.xs[-1] + half),
                                 float(cov.ys[0] - half), float(cov.ys[-1] + half)))


def trajectory_figure(tracks: list[FlownTrack], title: str, coverage: CoverageGrid | None = None,
                      gbs_xy: np.ndarray | None = None) -> Figure:
    """Each UAV's path (a ring at its start, its end marked by outcome, a star at its goal) over
    the coverage grid and the GBSs: ``uav-analyze``'s figure and the demo's."""
    fig = Figure(figsize=(8, 6.5))
    ax = fig.add_subplot()
    if coverage is not None:
        ax.imshow(coverage.covered.astype(np.uint8), origin="lower", vmin=0, vmax=1,
                  cmap=ListedColormap(["#2b2d5c", "#f2d64b"]), extent=coverage.extent,
                  interpolation="nearest", alpha=0.85)
    if gbs_xy is not None and len(gbs_xy):
        ax.scatter(gbs_xy[:, 0], gbs_xy[:, 1], marker="^", s=70, c=ACTIVE_GBS_COLOR, edgecolors="white",
                   label="GBS", zorder=3)
    colours = rcParams["axes.prop_cycle"].by_key()["color"]
    labelled: set[int] = set()
    for track in tracks:
        colour = colours[track.uav % len(colours)]
        label = None if track.uav in labelled else f"uav{track.uav} ({track.outcome.label})"
        labelled.add(track.uav)
        ax.plot(track.xy[:, 0], track.xy[:, 1], lw=1.8, color=colour, zorder=4, label=label)
        ax.plot(*track.xy[0], "o", mfc="none", color=colour, ms=8, zorder=5)
        ax.plot(*track.xy[-1], END_MARKERS.get(track.outcome, "."), color=colour, ms=8, zorder=5)
        if track.goal is not None:
            ax.plot(*track.goal, "*", color=colour, ms=13, mec="black", zorder=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, map)")
    ax.set_ylabel("y (m, map)")
    ax.set_title(title + "\n(yellow: covered; o start, * goal, the end marked by outcome)", fontsize=10)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
    fig.tight_layout()
    return fig


def save_trajectory_figure(path: str | Path, tracks: list[FlownTrack], title: str, **kwargs) -> Path:
    """``trajectory_figure`` as a PNG at ``path`` (parent folders created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    trajectory_figure(tracks, title, **kwargs).savefig(path, dpi=110, format="png")
    return path
