"""``uav-analyze BAG``: a recorded flight's outcomes, rates, separations and SINR, from the bag alone.

    uav-analyze runs/bag --json out/flight.json --png out/ --csv out/csv/

Prints the per-UAV table and the fleet's SR, CR, DR, stuck and AMT (``uav-eval``'s JSON keys);
``--png`` writes ``trajectories.png`` and ``sinr.png``, ``--csv`` one ``uav<i>.csv`` per UAV.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

from uav_flight_data.analysis import report as make_report
from uav_flight_data.flight import BagError, Flight, read_flight

CSV_COLUMNS = ("t_s", "x_m", "y_m", "yaw_rad", "vx_mps", "vy_mps", "sinr_db", "serving_gbs",
               "below_threshold")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="uav-analyze", description="A recorded flight's outcomes, rates, "
                                "separations and SINR, from the bag alone (docs/recording.md).")
    p.add_argument("bag", type=Path, help="rosbag2 bag directory (flight_recorder or ros2 bag record)")
    p.add_argument("--json", type=Path, metavar="FILE", help="write the report as JSON here")
    p.add_argument("--png", type=Path, metavar="DIR", help="write trajectories.png and sinr.png here")
    p.add_argument("--csv", type=Path, metavar="DIR",
                   help="write uav<i>.csv (odometry and SINR per stamp) here")
    return p


def _fmt(value, spec: str) -> str:
    return "-" if value is None or not math.isfinite(value) else format(value, spec)


def table(report: dict) -> str:
    """The launcher's outcome table, from the bag (plus separation and disconnection columns)."""
    cases = len({row["episode"] for row in report["uavs"]}) > 1   # a loop run: say which case
    lines = [("case " if cases else "") + f"{'uav':<6} {'outcome':<14} {'time s':>7} {'straight s':>10} "
             f"{'extra s':>8} {'min sep m':>9} {'disc s':>7} {'SINR min':>8}"]
    for row in report["uavs"]:
        disc = sum(s["duration_s"] for s in row["disconnection_spells"])
        lines.append((f"{row['episode']:<4} " if cases else "") +
                     f"uav{row['uav']:<3} {row['outcome']:<14} {_fmt(row['end_time_s'], '7.2f'):>7} "
                     f"{_fmt(row['straight_time_s'], '10.2f'):>10} {_fmt(row['extra_time_s'], '8.2f'):>8} "
                     f"{_fmt(row['min_separation_m'], '9.2f'):>9} {disc:>7.2f} "
                     f"{_fmt(row['sinr_min_db'], '8.2f'):>8}")
    lines.append(f"SR {_fmt(report['success_rate'], '.3f')}  CR {_fmt(report['collision_rate'], '.3f')}  "
                 f"DR {_fmt(report['disconnection_rate'], '.3f')}  "
                 f"stuck {_fmt(report['stuck_rate'], '.3f')}  AMT {_fmt(report['amt_s'], '.2f')} s  "
                 f"min separation {_fmt(report['min_separation_m'], '.2f')} m  "
                 f"({report['agents']} UAVs, {report['episodes']} case"
                 f"{'s' if report['episodes'] != 1 else ''}, bag {report['bag']})")
    return "\n".join(lines)


def write_csv(flight: Flight, directory: Path) -> list[Path]:
    """One file per UAV: every stamp with odometry or SINR, the other's columns empty if absent."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for uav, track in sorted(flight.tracks.items()):
        odom = {float(t): [repr(float(v)) for v in (*track.xy[k], track.yaw[k], *track.velocity[k])]
                for k, t in enumerate(track.t)}
        sinr = {float(t): [repr(float(track.sinr_db[k])), int(track.serving[k]),
                           int(track.sinr_db[k] < track.threshold_db)] for k, t in enumerate(track.sinr_t)}
        path = directory / f"uav{uav}.csv"
        with path.open("w", newline="") as f:
            out = csv.writer(f)
            out.writerow(CSV_COLUMNS)
            for t in sorted(set(odom) | set(sinr)):
                out.writerow([repr(t), *odom.get(t, [""] * 5), *sinr.get(t, [""] * 3)])
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        flight = read_flight(args.bag)
    except BagError as exc:
        print(f"uav-analyze: error: {exc}", file=sys.stderr)
        return 2
    report = make_report(flight)
    print(table(report))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    if args.png:
        from uav_flight_data.figures import save_sinr, save_trajectories

        save_trajectories(flight, report, args.png / "trajectories.png")
        save_sinr(flight, args.png / "sinr.png")
    if args.csv:
        write_csv(flight, args.csv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
