#!/usr/bin/env python3
"""Measure how fast a policy node starts: its module import, and how long a node restarted
after ``kill -9`` takes to command its UAV again, from its process start.

    python scripts/bench_respawn.py [--runs N] [--imports N]

Each run launches a realtime 3-UAV flight (``launch_sim.sh --case circle --rate-hz 10``), kills
the policy node of uav1 with SIGKILL two seconds into the flight and lets the launcher restart
it; the restarted node logs when its first decided command went out, in seconds since its
process started (imports, the model and the ROS graph included). Prints every figure and the
medians.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from uav_bringup.processes import pid_in_run

ROOT = Path(__file__).resolve().parent.parent
LAUNCH = ROOT / "scripts" / "launch_sim.sh"
FIRST = re.compile(r"first decided command ([\d.]+) s after the process started \(first ([^)]*)\)")


def import_seconds() -> float:
    """Wall seconds of a fresh interpreter importing the policy node module (interpreter start
    included, about 20 ms)."""
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import uav_nav_policy.node.policy_node"], check=True)
    return time.perf_counter() - started


def respawn_seconds(run_dir: Path, seed: int) -> tuple[float, str]:
    """One run: the restarted uav1 node's first decided command, seconds after its start, and
    when each of its inputs first arrived (its log line's breakdown)."""
    cmd = ["bash", str(LAUNCH), "--uavs", "3", "--policy", "rltcw-sp", "--case", "circle",
           "--rate-hz", "10", "--timeout", "150", "--seed", str(seed), "--run-dir", str(run_dir)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
    sim_log = run_dir / "logs" / "sim_world_node.log"
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and not (sim_log.is_file() and "starting the flight" in sim_log.read_text()):
            time.sleep(0.2)
        time.sleep(2.0)
        pid = pid_in_run(run_dir, "__ns:=/uav1")
        if pid is None:
            raise SystemExit("bench_respawn: no policy node of uav1 to kill")
        os.kill(pid, signal.SIGKILL)
        out, _ = proc.communicate(timeout=170)
    finally:
        if proc.poll() is None:
            proc.kill()
    starts = FIRST.findall((run_dir / "logs" / "policy_uav1.log").read_text())
    if len(starts) < 2:
        raise SystemExit(f"bench_respawn: the restarted node never commanded its UAV\n{out[-2000:]}")
    return float(starts[-1][0]), starts[-1][1]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=3, help="kill-and-restart flights")
    p.add_argument("--imports", type=int, default=5, help="fresh-interpreter imports timed")
    args = p.parse_args()
    imports = [import_seconds() for _ in range(args.imports)]
    print("import uav_nav_policy.node.policy_node, wall s:", " ".join(f"{t:.3f}" for t in imports),
          f"(median {statistics.median(imports):.3f})")
    seconds = []
    with tempfile.TemporaryDirectory(prefix="bench_respawn_") as tmp:
        for k in range(args.runs):
            took, inputs = respawn_seconds(Path(tmp) / f"run{k}", 2_000_000 + k)
            seconds.append(took)
            print(f"run {k}: the restarted node commanded its UAV {took:.2f} s after it started "
                  f"(first {inputs})")
    print(f"restart to first command, s: median {statistics.median(seconds):.2f}, "
          f"max {max(seconds):.2f} over {len(seconds)} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
