"""``uav-coverage``: coverage statistics (and optionally a map) of a scenario at one altitude.

    uav-coverage --scenario NAME|PATH [--altitude M] [--resolution M] [--png FILE] [--json FILE]

Prints a short table; ``--json`` writes the numbers, ``--png`` draws the map
(see ``plotting.draw_coverage``). Coverage is where the no-fading SINR of eq. (Eq:SINR) reaches
T_s. A malformed scenario prints ``uav-coverage: error: <message>`` and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from uav_msgs_py.cli import fail, parse_args
from uav_msgs_py.scenario import ScenarioError, available_scenarios, load_scenario
from uav_cellular_model.coverage import coverage_map

PROG = "uav-coverage"


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Covered fraction and SINR percentiles of a scenario's no-fading SINR map.")
    parser.add_argument("--scenario", required=True, metavar="NAME|PATH",
                        help=f"shipped scenario name ({', '.join(available_scenarios())}) or a YAML file")
    parser.add_argument("--altitude", type=_positive, default=None, metavar="M",
                        help="UAV altitude H_V in metres (default: the scenario's uav.altitude_m)")
    parser.add_argument("--resolution", type=_positive, default=2.0, metavar="M",
                        help="raster cell size in metres (default: 2)")
    parser.add_argument("--png", type=Path, default=None, metavar="FILE", help="draw the map to FILE")
    parser.add_argument("--json", type=Path, default=None, metavar="FILE",
                        help="write the statistics to FILE as JSON")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = parse_args(build_parser(), argv)
    if isinstance(args, int):
        return args

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        return fail(PROG, str(exc))
    altitude = scenario.uav.altitude_m if args.altitude is None else args.altitude
    if altitude == scenario.radio.gbs_height_m:
        return fail(PROG, f"--altitude {altitude:g} equals the GBS height (the UAV antenna gain is 0 there)")
    area_w, area_h = scenario.area.size
    if args.resolution > min(area_w, area_h):
        return fail(PROG, f"--resolution {args.resolution:g} m is larger than the area ({area_w:g} x {area_h:g} m)")

    cov = coverage_map(scenario, altitude, args.resolution)
    stats = {
        "scenario": scenario.name,
        "altitude_m": float(altitude),
        "resolution_m": float(args.resolution),
        "covered_fraction": cov.covered_fraction,
        **cov.percentiles_db((10, 50, 90)),
    }
    active, total = int(scenario.gbs_active.sum()), len(scenario.gbs_active)
    rows = [
        ("scenario", scenario.name),
        ("altitude (m)", f"{altitude:g}"),
        ("resolution (m)", f"{args.resolution:g}"),
        ("threshold T_s (dB)", f"{cov.threshold_db:g}"),
        ("covered fraction", f"{stats['covered_fraction']:.4f}"),
        ("SINR p10 / p50 / p90 (dB)",
         f"{stats['sinr_db_p10']:.2f} / {stats['sinr_db_p50']:.2f} / {stats['sinr_db_p90']:.2f}"),
        ("active GBSs", f"{active} of {total}"),
    ]
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        print(f"{key:<{width}}  {value}")

    try:
        if args.json is not None:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(stats, indent=2) + "\n")
            print(f"{'json':<{width}}  {args.json}")
        if args.png is not None:
            from uav_cellular_model.plotting import save_coverage_png  # matplotlib only when asked

            save_coverage_png(scenario, cov, args.png,
                              title=f"{scenario.name}, H_V = {altitude:g} m: "
                                    f"{cov.covered_fraction:.1%} covered (SINR \u2265 {cov.threshold_db:g} dB)")
            print(f"{'png':<{width}}  {args.png}")
    except OSError as exc:
        return fail(PROG, f"cannot write output: {exc}", 1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
