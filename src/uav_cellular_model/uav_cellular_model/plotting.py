"""Coverage-map figures in the style of the paper's Section VI plots.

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

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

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
