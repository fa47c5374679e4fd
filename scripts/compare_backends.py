#!/usr/bin/env python3
"""Fly the same cases on both backends and print how far apart they fly and end.

    .venv/bin/python scripts/compare_backends.py --uavs 2 --scenario autopilot --seeds 2000000 2000001

Per case (random, one seed each): ``launch_sim --lockstep`` (the simulator) and ``launch_sim
--backend mavlink`` (emulated vehicles behind MAVLink bridges, judged by the referee), both with
the same policy and scenario. Prints each UAV's outcome on both, the largest position gap over
the first steps and over the whole common flight, and the share of UAV outcomes that agree;
``--json`` keeps the figures. The mavlink flights run in real time, so keep the machine quiet.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from uav_sim_world.run_record import read_record

ROOT = Path(__file__).resolve().parents[1]

EARLY_STEPS = 8


def fly(run_dir: Path, common: list[str], backend: list[str], timeout_s: float) -> dict:
    """One launch_sim run; its record, or an error naming the run's output."""
    cmd = ["bash", str(ROOT / "scripts" / "launch_sim.sh"), "--run-dir", str(run_dir),
           "--timeout", str(timeout_s), *common, *backend]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s + 60, cwd=ROOT)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {done.returncode}:\n{done.stdout[-2000:]}{done.stderr[-2000:]}")
    return read_record(run_dir / "record.json")


def gaps(simulated: dict, flown: dict) -> np.ndarray:
    """Distance (steps, J) between the two backends' positions over their common steps."""
    a, b = np.array(simulated["positions"]), np.array(flown["positions"])
    steps = min(len(a), len(b))
    return np.hypot(*(a[:steps] - b[:steps]).transpose(2, 0, 1))


def compare(seed: int, args: argparse.Namespace, work: Path) -> dict:
    common = ["--uavs", str(args.uavs), "--policy", args.policy, "--scenario", args.scenario,
              "--seed", str(seed), "--case", "random"]
    simulated = fly(work / f"sim_{seed}", common, ["--lockstep"], args.timeout)
    flown = fly(work / f"mavlink_{seed}", common, ["--backend", "mavlink"], args.timeout)
    gap = gaps(simulated, flown)
    return {"seed": seed, "simulator": simulated["outcomes"], "mavlink": flown["outcomes"],
            "agree": [a == b for a, b in zip(simulated["outcomes"], flown["outcomes"])],
            "early_gap_max_m": float(gap[:EARLY_STEPS].max()), "gap_max_m": float(gap.max()),
            "gap_median_m": float(np.median(gap))}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--uavs", type=int, default=2)
    p.add_argument("--policy", default="rltcw-sp")
    p.add_argument("--scenario", default="autopilot")
    p.add_argument("--seeds", type=int, nargs="+", default=[2_000_000 + i for i in range(5)])
    p.add_argument("--timeout", type=float, default=200.0, help="s per run")
    p.add_argument("--json", type=Path)
    p.add_argument("--keep", type=Path, metavar="DIR", help="keep every run's directory here")
    args = p.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory(prefix="compare_backends_") as tmp:
        for seed in args.seeds:
            row = compare(seed, args, args.keep or Path(tmp))
            rows.append(row)
            print(f"seed {seed}: simulator {', '.join(row['simulator'])} | mavlink {', '.join(row['mavlink'])}"
                  f" | gap first {EARLY_STEPS} steps max {row['early_gap_max_m']:.2f} m, whole flight "
                  f"median {row['gap_median_m']:.2f} m, max {row['gap_max_m']:.2f} m", flush=True)
    agree = [a for row in rows for a in row["agree"]]
    cases = sum(all(row["agree"]) for row in rows)
    summary = {"uavs": args.uavs, "policy": args.policy, "scenario": args.scenario, "cases": rows,
               "uav_outcomes_agreeing": f"{sum(agree)}/{len(agree)}",
               "cases_agreeing": f"{cases}/{len(rows)}"}
    print(f"outcomes agree for {sum(agree)} of {len(agree)} UAVs; {cases} of {len(rows)} cases agree "
          f"for every UAV (scenario {args.scenario}, policy {args.policy}, {args.uavs} UAVs)")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(summary, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
