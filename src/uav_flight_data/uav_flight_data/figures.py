"""``uav-analyze``'s figures (matplotlib, Agg): trajectories over the recorded coverage grid, and
each UAV's SINR against time with its threshold."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

from uav_flight_data.analysis import disconnection_spells, episodes  # noqa: E402
from uav_flight_data.flight import Flight  # noqa: E402

END_MARKERS = {"success": "o", "collision": "X", "disconnection": "v", "stuck": "s", "flying": ">"}


def save_trajectories(flight: Flight, report: dict, path: Path) -> Path:
    """Trajectories (start, goal, end marked by outcome) over ``/coverage`` with the ``/gbs``."""
    fig, ax = plt.subplots(figsize=(8, 6.5))
    cov = flight.coverage
    if cov is not None:
        h, w = cov.covered.shape
        ax.imshow(cov.covered, origin="lower", cmap=ListedColormap(["#2b2d5c", "#f2d64b"]), vmin=0, vmax=1,
                  extent=(cov.x0, cov.x0 + w * cov.resolution, cov.y0, cov.y0 + h * cov.resolution),
                  interpolation="nearest", alpha=0.85)
    if len(flight.gbs):
        ax.scatter(flight.gbs[:, 0], flight.gbs[:, 1], marker="^", s=70, c="#1f4fd8", edgecolors="white",
                   label="GBS", zorder=3)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for n, episode in enumerate(episodes(flight)):   # a loop run: every case, one colour per UAV
        outcomes = {row["uav"]: row["outcome"] for row in report["uavs"] if row["episode"] == n}
        for uav, whole in sorted(flight.tracks.items()):
            track = whole.window(episode.start_s, episode.end_s)
            if not track.t.size:
                continue
            colour = colours[uav % len(colours)]
            ax.plot(track.xy[:, 0], track.xy[:, 1], lw=1.8, color=colour, zorder=4,
                    label=f"uav{uav} ({outcomes.get(uav, '?')})" if n == 0 else None)
            ax.plot(*track.xy[0], "o", mfc="none", color=colour, ms=8, zorder=5)
            ax.plot(*track.xy[-1], END_MARKERS.get(outcomes.get(uav), "."), color=colour, ms=8, zorder=5)
    for uav, track in sorted(flight.tracks.items()):
        if track.goal is not None:
            ax.plot(*track.goal, "*", color=colours[uav % len(colours)], ms=13, mec="black", zorder=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, map)")
    ax.set_ylabel("y (m, map)")
    ax.set_title(f"{report['agents']} UAVs: SR {_pct(report['success_rate'])}, "
                 f"CR {_pct(report['collision_rate'])}, "
                 f"DR {_pct(report['disconnection_rate'])} (yellow: covered; o start, * goal)")
    ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
    return _save(fig, path)


def save_sinr(flight: Flight, path: Path) -> Path:
    """One panel per UAV: measured SINR, the threshold, disconnection spells shaded."""
    tracks = [t for _, t in sorted(flight.tracks.items()) if t.sinr_t.size]
    fig, axes = plt.subplots(max(len(tracks), 1), 1, figsize=(8, 1.9 * max(len(tracks), 1) + 0.6),
                             sharex=True, squeeze=False)
    for ax, track in zip(axes[:, 0], tracks):
        ax.plot(track.sinr_t, track.sinr_db, lw=1.2, label="SINR")
        ax.axhline(track.threshold_db, color="red", ls="--", lw=1,
                   label=f"threshold {track.threshold_db:g} dB")
        for spell in disconnection_spells(track):
            ax.axvspan(spell.start_s, spell.end_s, color="red", alpha=0.15)
        ax.set_ylabel(f"uav{track.uav} dB")
        ax.legend(loc="upper right", fontsize=7)
    axes[-1, 0].set_xlabel("sim time (s)")
    fig.suptitle("Measured SINR (shaded: below the threshold)")
    return _save(fig, path)


def _pct(rate) -> str:
    return "-" if rate is None else f"{rate:.2f}"


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
