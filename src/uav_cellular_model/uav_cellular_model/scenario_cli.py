"""``uav-scenario``: make scenario files from a real base-station list or the deployment family.

    uav-scenario from-cells FILE --center LAT,LON --size WxH --out FILE.yaml
                 [--radio LTE,NR] [--base paper] [--merge-radius M] [--name NAME]
    uav-scenario sample --seed N --out FILE.yaml [--radio] [--layout KIND] [--size WxH]
                 [--gbs N] [--outages N] [--no-lag]

Reads OpenCellID's CSV or a plain ``lat,lon[,height_m,tilt_deg]`` CSV (``cell_sites.py``), keeps
one GBS per mast inside the W x H m area centred on LAT,LON, and writes a scenario that
``extends`` the base scenario (radio, UAVs, timing) with that area and those GBSs, plus a
coverage PNG beside it. Errors print one line ``uav-scenario: error: ...`` and exit 2; the
output is written only once it validates, so nothing half-written is left.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np
import yaml

from uav_msgs_py.cli import fail, parse_args
from uav_msgs_py.scenario import Scenario, ScenarioError, load_scenario
from uav_cellular_model.cell_sites import (MERGE_RADIUS_M, RADIO_TYPES, CellListError,
                                           LocalProjection, Sites, read_cells, sites_in_area)
from uav_cellular_model.deployments import LAYOUTS, sample_deployment

PROG = "uav-scenario"
MAX_COVERAGE_CELLS = 1_000_000
"""The coverage PNG's raster is coarsened to at most this many cells (a city area at 2 m is 10^7)."""


def _center(text: str) -> tuple[float, float]:
    try:
        lat, lon = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LAT,LON in degrees, got {text!r}") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise argparse.ArgumentTypeError(f"LAT must be in [-90, 90] and LON in [-180, 180], got {text!r}")
    return lat, lon


def _size(text: str) -> tuple[float, float]:
    try:
        w, h = (float(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WxH in metres, e.g. 1200x900, got {text!r}") from None
    if not (0 < w < 1e6 and 0 < h < 1e6):
        raise argparse.ArgumentTypeError(f"W and H must be in (0, 1e6) m, got {text!r}")
    return w, h


def _radios(text: str) -> set[str]:
    radios = {r.strip().upper() for r in text.split(",") if r.strip()}
    unknown = radios - set(RADIO_TYPES)
    if not radios or unknown:
        raise argparse.ArgumentTypeError(f"radio types are {', '.join(RADIO_TYPES)}, got {text!r}")
    return radios


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description="Make scenario files from real data.")
    commands = parser.add_subparsers(dest="command", required=True)
    cells = commands.add_parser(
        "from-cells", help="a scenario from an OpenCellID or lat/lon CSV of base stations",
        description="A scenario whose GBSs are the masts of a base-station list inside an area.")
    cells.add_argument("file", type=Path, metavar="FILE",
                       help="OpenCellID CSV (radio,mcc,net,area,cell,unit,lon,lat,...) or a CSV "
                            "with header lat,lon[,height_m,tilt_deg]")
    cells.add_argument("--center", type=_center, required=True, metavar="LAT,LON",
                       help="centre of the flight area (WGS84 degrees)")
    cells.add_argument("--size", type=_size, required=True, metavar="WxH",
                       help="flight area in metres, east x north")
    cells.add_argument("--out", type=Path, required=True, metavar="FILE.yaml",
                       help="scenario file to write (a coverage PNG is written beside it)")
    cells.add_argument("--radio", type=_radios, default=None, metavar="LTE,NR",
                       help="keep only these radio types (OpenCellID lists; default: all)")
    cells.add_argument("--base", default="paper", metavar="NAME|PATH",
                       help="scenario whose radio, UAVs and timing the new one extends (default: paper)")
    cells.add_argument("--merge-radius", type=float, default=MERGE_RADIUS_M, metavar="M",
                       help=f"cells closer than this are one mast (default: {MERGE_RADIUS_M:g} m)")
    cells.add_argument("--name", default=None, help="scenario name (default: the output file's stem)")
    sample = commands.add_parser(
        "sample", help="a seeded member of the deployment family (layouts, outages, radios)",
        description="A random deployment (deployments.py): layout, GBS count, outages, area, "
                    "optionally the radio, and the vehicles' velocity lag, all drawn from --seed.")
    sample.add_argument("--seed", type=int, required=True, help="the draw (test-range seeds for measuring)")
    sample.add_argument("--out", type=Path, required=True, metavar="FILE.yaml")
    sample.add_argument("--base", default="paper", metavar="NAME|PATH")
    sample.add_argument("--radio", action="store_true", help="draw the radio too (H_V, tilt, beam, T_s)")
    sample.add_argument("--layout", choices=LAYOUTS, default=None, help="pin the layout kind")
    sample.add_argument("--size", type=_size, default=None, metavar="WxH", help="pin the area (m)")
    sample.add_argument("--gbs", type=int, default=None, metavar="N", help="pin the GBS count")
    sample.add_argument("--outages", type=int, default=None, metavar="N",
                        help="pin the number of GBSs switched off")
    sample.add_argument("--no-lag", action="store_true", help="vehicles without velocity lag (tau 0)")
    return parser


def _per_site(values: np.ndarray, default: float) -> list[float]:
    """A per-site list for the YAML; sites whose cells gave no value take the base's."""
    return [round(float(v), 2) for v in np.nan_to_num(values, nan=default)]


def scenario_document(args: argparse.Namespace, sites: Sites, base: Scenario) -> dict:
    """The YAML mapping of the new scenario (extends the base; area and GBSs from the sites)."""
    width, height = args.size
    lat, lon = args.center
    gbs: dict = {"grid": None, "switched_off": None,
                 "positions": [[round(float(x), 2), round(float(y), 2)] for x, y in sites.xy]}
    if sites.height_m is not None:
        gbs["heights_m"] = _per_site(sites.height_m, base.radio.gbs_height_m)
    if sites.tilt_deg is not None:
        gbs["tilts_deg"] = _per_site(sites.tilt_deg, base.radio.tilt_deg)
    return {
        "extends": _extends(args.base),
        "name": args.name or args.out.stem,
        "description": (f"{len(sites.xy)} GBSs (masts) from {args.file.name} in {width:g} x {height:g} m "
                        f"centred on {lat:.6f}, {lon:.6f} (x east, y north from the south-west corner)"),
        "area": {"x_min": 0.0, "x_max": float(width), "y_min": 0.0, "y_max": float(height)},
        "gbs": gbs,
        "obstacles": None,
    }


def from_cells(args: argparse.Namespace) -> int:
    try:
        base = load_scenario(args.base)
    except ScenarioError as exc:
        return fail(PROG, str(exc))
    if not args.merge_radius >= 0:
        return fail(PROG, f"--merge-radius must be >= 0, got {args.merge_radius:g}")
    try:
        cells = read_cells(args.file)
    except CellListError as exc:
        return fail(PROG, str(exc))
    width, height = args.size
    projection = LocalProjection(*args.center, width, height)
    sites = sites_in_area(cells, projection, width, height, args.radio, args.merge_radius)
    if len(sites.xy) < base.radio.observed_gbs:
        return fail(PROG, f"{args.file}: {len(sites.xy)} sites inside the {width:g} x {height:g} m area, "
                    f"fewer than the {base.radio.observed_gbs} GBSs a UAV observes "
                    f"(radio.observed_gbs of {base.name})")
    document = scenario_document(args, sites, base)

    code = write_scenario(args.out, document, f"uav-scenario from-cells {args.file} --center "
                          f"{args.center[0]},{args.center[1]} --size {width:g}x{height:g}", args.base)
    if code == 0:
        print(f"cells read        {sites.cells_read}")
        if args.radio:
            print(f"radio filter      {','.join(sorted(args.radio))}: {sites.cells_filtered} cells dropped")
        print(f"outside the area  {sites.cells_outside} cells dropped")
        print(f"co-sited          {sites.cells_merged} cells merged into their mast")
    return code


def write_scenario(out: Path, document: dict, command: str, base: str) -> int:
    """Validate ``document``, write it to ``out`` with a coverage PNG beside it and print the GBS
    count and covered fraction; nothing is left at ``out`` unless it validates."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.stem}.", suffix=".yaml", dir=out.parent)
    png = out.with_suffix(".png")
    try:
        with os.fdopen(fd, "w") as handle:
            handle.write(f"# Written by: {command}\n")
            yaml.safe_dump(document, handle, sort_keys=False, default_flow_style=None)
        scenario = load_scenario(tmp)
        from uav_cellular_model.coverage import coverage_map
        from uav_cellular_model.plotting import save_coverage_png

        width, height = scenario.area.size
        resolution = max(2.0, float(np.sqrt(width * height / MAX_COVERAGE_CELLS)))
        cov = coverage_map(scenario, resolution_m=resolution)
        count = int(scenario.gbs_active.sum())
        save_coverage_png(scenario, cov, png,
                          title=f"{document['name']}: {count} GBSs, "
                                f"{cov.covered_fraction:.1%} covered at {scenario.uav.altitude_m:g} m")
        os.replace(tmp, out)
    except (ScenarioError, OSError) as exc:
        Path(tmp).unlink(missing_ok=True)
        return fail(PROG, str(exc).replace(tmp, str(out)))
    print(f"GBSs              {count} active of {len(scenario.gbs_xy)} (extends {base})")
    print(f"covered fraction  {cov.covered_fraction:.4f} at {scenario.uav.altitude_m:g} m "
          f"(SINR >= {cov.threshold_db:g} dB)")
    print(f"scenario          {out}")
    print(f"coverage png      {png}")
    return 0


def _extends(base: str) -> str:
    """How a written scenario names its base: shipped names as they are, files by absolute path."""
    return str(Path(base).resolve()) if base.endswith((".yaml", ".yml")) else base


def sample(args: argparse.Namespace) -> int:
    try:
        document = sample_deployment(_extends(args.base), args.seed, radio=args.radio, layout=args.layout,
                                     size_m=args.size, gbs=args.gbs, outages=args.outages,
                                     tau=not args.no_lag)
    except (ScenarioError, ValueError) as exc:
        return fail(PROG, str(exc))
    return write_scenario(args.out, document, f"uav-scenario sample --seed {args.seed}", args.base)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(build_parser(), argv)
    if isinstance(args, int):
        return args
    return from_cells(args) if args.command == "from-cells" else sample(args)


if __name__ == "__main__":
    raise SystemExit(main())
