"""``uav-analyze``'s figures (matplotlib, Agg): trajectories over the recorded coverage grid
(``uav_cellular_model.plotting``'s trajectory figure, the demo's too), and each UAV's SINR
against time with its threshold."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from uav_cellular_model.plotting import CoverageGrid, FlownTrack, save_trajectory_figure  # noqa: E402
from uav_flight_data.analysis import disconnection_spells, episodes  # noqa: E402
from uav_flight_data.flight import Flight  # noqa: E402
from uav_msgs_py.outcomes import Outcome  # noqa: E402

def save_trajectories(flight: Flight, report: dict, path: Path) -> Path:
    """Trajectories (start, goal, end marked by outcome) over ``/coverage`` with the ``/gbs``;
    a loop run draws every case, one colour per UAV."""
    cov = flight.coverage
    grid = None if cov is None else CoverageGrid(cov.covered, (
        cov.x0, cov.x0 + cov.covered.shape[1] * cov.resolution, cov.y0, cov.y0 + cov.covered.shape[0] * cov.resolution))
    tracks = []
    for n, episode in enumerate(episodes(flight)):
        outcomes = {row["uav"]: row["outcome"] for row in report["uavs"] if row["episode"] == n}
        for uav, whole in sorted(flight.tracks.items()):
            track = whole.window(episode.start_s, episode.end_s)
            if track.t.size:
                tracks.append(FlownTrack(uav, track.xy, whole.goal,
                                         Outcome.from_label(outcomes.get(uav, "flying"))))
    title = (f"{report['agents']} UAVs: SR {_pct(report['success_rate'])}, CR {_pct(report['collision_rate'])}, "
             f"DR {_pct(report['disconnection_rate'])}")
    return save_trajectory_figure(path, tracks, title, coverage=grid, gbs_xy=flight.gbs if len(flight.gbs) else None)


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
