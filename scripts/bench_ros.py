#!/usr/bin/env python3
"""Benchmark the ROS 2 stack in realtime mode: latency, on-time cycles, CPU and memory per node.

    .venv/bin/python scripts/bench_ros.py --uavs 8 [--container K] [--policy V] [--json FILE]

Runs the whole stack through uav-launch (realtime, ``--rate-hz`` steps per second, default 10;
``disconnection_ends_flight`` off so every UAV keeps flying until it arrives, collides or is
stuck) for ``--episodes`` cases and reports:

- odometry-to-command latency p50 / p99: from the simulator publishing a step's odometry to it
  receiving that UAV's command for the step (the full loop: DDS out, peer sync, the policy,
  DDS back), as the simulator measures it;
- the fraction of control cycles on time: commands that came back within one period (1 /
  rate_hz), over every odometry message the simulator sent a flying UAV (a run stopped between
  sending a step and stepping counts that step's unanswered commands as late);
- CPU (percent of one core, averaged over the flight, start-up excluded) and peak resident
  memory of every node process, read from /proc.

``--loop S`` instead flies one long run of S seconds that starts the next case whenever every
UAV has finished (``uav-launch --loop``) and adds each node's memory growth: its resident memory
at the end against a minute into the flight (the start-up allocations done).

Ctrl-C stops the episode in flight and the benchmark: the summary covers the episodes flown to
their end (with ``--loop``, the loop flown so far), and the exit status is 130.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np

try:
    from uav_bringup import launcher
    from uav_bringup.executables import NO_ENVIRONMENT, find_ros_environment
    from uav_bringup.launcher import INTERRUPTED, LauncherOptions
    from uav_bringup.plan import CPU_AFFINITIES, LaunchConfig
    from uav_msgs_py.executors import DEFAULT_EXECUTOR, EXECUTORS
except ImportError:
    sys.exit("bench_ros: error: the project's packages are not importable: source scripts/env.sh "
             "(or your ROS 2 / colcon install)")

ROOT = Path(__file__).resolve().parents[1]

CLK_TCK = os.sysconf("SC_CLK_TCK")
SETTLED_S = 60.0
"""Memory growth is measured from this long into the flight (start-up allocations done)."""


def _tree(pid: int) -> list[int]:
    """pid and all its descendants (a `ros2 run` wrapper's node included)."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        try:
            for task in Path(f"/proc/{p}/task").iterdir():
                todo += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            pass
    return out


PAGE_KB = os.sysconf("SC_PAGE_SIZE") // 1024
TREE_REFRESH_S = 5.0
"""How often a child's process tree is walked again (a `ros2 run` wrapper's node appears late)."""


def _cpu_rss(pids: list[int]) -> tuple[float, int, int] | None:
    """(CPU seconds, RSS kB, major page faults) of these processes, from one read of each one's
    /proc/<pid>/stat; None if one of them could not be read (exiting: its figures would be torn)."""
    cpu, rss, faults = 0.0, 0, 0
    for p in pids:
        try:
            fd = os.open(f"/proc/{p}/stat", os.O_RDONLY)
            try:
                fields = os.read(fd, 4096).rsplit(b")", 1)[1].split()
            finally:
                os.close(fd)
            if fields[0] == b"Z":  # exited, not yet reaped: its counters are gone
                return None
            faults += int(fields[9])
            cpu += (int(fields[11]) + int(fields[12])) / CLK_TCK
            rss += int(fields[21]) * PAGE_KB
        except (OSError, IndexError, ValueError):
            return None
    return cpu, rss, faults


class Sampler(threading.Thread):
    """Samples CPU time and RSS of every child every ``period`` s; marks the flight's start.

    It runs beside the processes it measures, so a sample is kept cheap: one /proc read per
    process, and each child's process tree walked again only every ``TREE_REFRESH_S`` or when
    the child was restarted (walking every thread's children took about 9 ms of CPU a sample at
    8 UAVs, in bursts that landed in the control loop's window)."""

    def __init__(self, children, sim_log: Path, period: float = 0.25):
        super().__init__(daemon=True)
        self.children, self.sim_log, self.period = children, sim_log, period
        self.samples: list[tuple[float, dict[str, tuple[float, int, int]]]] = []  # (CPU s, RSS kB, faults)
        self.flight_start: float | None = None
        self.stop_flag = threading.Event()
        self.trees: dict[str, tuple[int, float, list[int]]] = {}  # name: (pid, walked at, tree)

    def tree(self, name: str, pid: int, now: float) -> list[int]:
        known = self.trees.get(name)
        if known is None or known[0] != pid or now - known[1] >= TREE_REFRESH_S:
            known = self.trees[name] = (pid, now, _tree(pid))
        return known[2]

    def run(self):
        while not self.stop_flag.is_set():
            now = time.monotonic()
            if self.flight_start is None and self.sim_log.is_file() \
                    and "starting the flight" in self.sim_log.read_text(errors="replace"):
                self.flight_start = now
            running = {c.name: _cpu_rss(self.tree(c.name, c.proc.pid, now)) for c in self.children
                       if c.proc is not None and c.proc.poll() is None}
            self.samples.append((now, {name: s for name, s in running.items() if s is not None}))
            if not running:
                return
            self.stop_flag.wait(self.period)

    def per_node(self) -> dict[str, dict[str, float]]:
        """CPU % of one core over the flight, peak RSS (MB) and major page faults in the flight
        (each one a stall on disk) per node."""
        start = self.flight_start if self.flight_start is not None else self.samples[0][0]
        flight = [(t, s) for t, s in self.samples if t >= start]
        out = {}
        names = {n for _, s in flight for n in s}
        for name in sorted(names):
            seen = [(t, s[name]) for t, s in flight if name in s]
            if len(seen) < 2:
                continue
            (t0, (c0, _, f0)), (t1, (c1, _, f1)) = seen[0], seen[-1]
            out[name] = {"cpu_percent": 100.0 * (c1 - c0) / max(t1 - t0, 1e-9),
                         "rss_mb": max(r for _, (_, r, _) in seen) / 1024.0,
                         "major_faults": f1 - f0}
            settled = [r for t, (_, r, _) in seen if t >= start + SETTLED_S]
            if len(settled) >= 2:
                out[name].update(rss_mb_settled=settled[0] / 1024.0, rss_mb_end=settled[-1] / 1024.0,
                                 rss_growth_percent=100.0 * (settled[-1] - settled[0]) / settled[0])
        return out


def run_once(args, seed: int, run_dir: Path) -> dict:
    config = LaunchConfig(uavs=args.uavs, scenario=args.scenario, policy=args.policy, seed=seed,
                          case=args.case, rate_hz=args.rate_hz, container=args.container,
                          executor=args.executor, cpu_affinity=args.cpu_affinity, loop=bool(args.loop),
                          sim_params={"disconnection_ends_flight": False, "startup_timeout": 300.0})
    options = LauncherOptions(run_dir=str(run_dir), quiet=True, timeout=args.timeout,
                              cpu_dma_latency=args.cpu_dma_latency, duration=args.loop)
    holder = {}

    def on_started(children):
        holder["sampler"] = Sampler(children, run_dir / "logs" / "sim_world_node.log",
                                    period=1.0 if args.loop else 0.25)
        holder["sampler"].start()

    status = launcher.run(config, options, on_started=on_started)
    sampler = holder["sampler"]
    sampler.stop_flag.set()
    sampler.join(5)
    record = json.loads((run_dir / "record.json").read_text()) if (run_dir / "record.json").is_file() else {}
    return {"status": status, "record": record, "nodes": sampler.per_node()}


def summarise(runs: list[dict], args) -> dict:
    latency = np.concatenate([np.array(l, dtype=float) for r in runs for l in r["record"].get("latency_s", [])]
                             or [np.array([])]) * 1000.0
    cycles = sum(sum(r["record"].get("cycles", [])) for r in runs)
    on_time = sum(sum(r["record"].get("on_time_cycles", [])) for r in runs)
    held = sum(sum(r["record"].get("held_steps", [])) for r in runs)
    roles: dict[str, list[dict]] = {}
    for r in runs:
        for name, stats in r["nodes"].items():
            role = ("policy_container" if name.startswith("policy_container")
                    else "policy_node" if name.startswith("policy_uav") else name)
            roles.setdefault(role, []).append(stats)
    nodes = {role: {"processes_per_run": len(v) // len(runs),
                    "cpu_percent_mean": float(np.mean([s["cpu_percent"] for s in v])),
                    "cpu_percent_max": float(np.max([s["cpu_percent"] for s in v])),
                    "rss_mb_mean": float(np.mean([s["rss_mb"] for s in v])),
                    "rss_mb_max": float(np.max([s["rss_mb"] for s in v])),
                    "major_faults": int(np.sum([s["major_faults"] for s in v])),
                    **({"rss_growth_percent_max": float(np.max([s["rss_growth_percent"] for s in v]))}
                       if all("rss_growth_percent" in s for s in v) else {})}
             for role, v in roles.items()}
    total_cpu = float(np.mean([sum(s["cpu_percent"] for s in r["nodes"].values()) for r in runs]))
    total_rss = float(np.mean([sum(s["rss_mb"] for s in r["nodes"].values()) for r in runs]))
    outcomes: dict[str, int] = {}
    for r in runs:  # a loop run's finished cases, else the run's one case
        for case in r["record"].get("episodes") or [r["record"]]:
            for o in case.get("outcomes", []):
                outcomes[o] = outcomes.get(o, 0) + 1
    return {
        "uavs": args.uavs, "policy": args.policy, "container": args.container, "rate_hz": args.rate_hz,
        "executor": args.executor, "cpu_affinity": args.cpu_affinity,
        "cpu_dma_latency_us": args.cpu_dma_latency,
        "scenario": args.scenario, "case": args.case, "episodes": len(runs),
        "status": [r["status"] for r in runs],
        "latency_ms_p50": float(np.percentile(latency, 50)) if latency.size else float("nan"),
        "latency_ms_p99": float(np.percentile(latency, 99)) if latency.size else float("nan"),
        "latency_ms_max": float(latency.max()) if latency.size else float("nan"),
        "latency_samples": int(latency.size),
        "cycles": int(cycles), "on_time_fraction": on_time / cycles if cycles else float("nan"),
        "held_fraction": held / cycles if cycles else float("nan"),
        "total_cpu_percent": total_cpu, "total_rss_mb": total_rss, "nodes": nodes,
        "outcomes": outcomes,
    }


def print_summary(s: dict) -> None:
    how = f"{s['container']} per container" if s["container"] else "one process each"
    print(f"\nROS stack, {s['uavs']} UAVs ({s['policy']}, policy nodes {how}, {s['executor']} executor, "
          f"CPU affinity {s['cpu_affinity']}"
          + ("" if s.get("cpu_dma_latency_us") is None else f", CPU latency held at {s['cpu_dma_latency_us']} us")
          + "), "
          f"realtime {s['rate_hz']:g} Hz, "
          f"{s['episodes']} episode(s) of {s['scenario']}/{s['case']}")
    print(f"  odometry-to-command latency: p50 {s['latency_ms_p50']:.1f} ms, p99 {s['latency_ms_p99']:.1f} ms, "
          f"max {s['latency_ms_max']:.1f} ms ({s['latency_samples']} commands)")
    print(f"  cycles on time: {100 * s['on_time_fraction']:.2f} % of {s['cycles']} UAV-steps "
          f"(held for lack of a fresh command: {100 * s['held_fraction']:.2f} %)")
    print(f"  {'node':<18} {'procs':>5} {'CPU % mean':>10} {'CPU % max':>9} {'RSS MB mean':>11} {'RSS MB max':>10}"
          f" {'major faults':>12}")
    for role, n in s["nodes"].items():
        print(f"  {role:<18} {n['processes_per_run']:>5} {n['cpu_percent_mean']:>10.1f} "
              f"{n['cpu_percent_max']:>9.1f} {n['rss_mb_mean']:>11.0f} {n['rss_mb_max']:>10.0f}"
              f" {n['major_faults']:>12}")
    print(f"  total: CPU {s['total_cpu_percent']:.0f} % of one core, RSS {s['total_rss_mb']:.0f} MB; "
          f"outcomes {s['outcomes']}; exit status {s['status']}")
    growth = {role: n["rss_growth_percent_max"] for role, n in s["nodes"].items() if "rss_growth_percent_max" in n}
    if growth:
        print("  memory growth, end against a minute in (largest process of each kind): "
              + ", ".join(f"{role} {g:+.1f} %" for role, g in growth.items()))


def default_policy(agents: int) -> str:
    try:
        from uav_nav_policy.policies.registry import make_policy

        make_policy("rltcw-sp", agents=agents)
        return "rltcw-sp"
    except Exception:  # noqa: BLE001 - no trained model: benchmark ORCA
        return "orca"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--uavs", type=int, required=True)
    p.add_argument("--policy", default="", help="default: rltcw-sp if its model loads, else orca")
    p.add_argument("--container", type=int, default=0, help="policy nodes per process (0: one each)")
    p.add_argument("--rate-hz", type=float, default=10.0)
    p.add_argument("--executor", choices=EXECUTORS, default=DEFAULT_EXECUTOR,
                   help="rclpy executor of every node process")
    p.add_argument("--cpu-affinity", choices=CPU_AFFINITIES, default="auto",
                   help="uav-launch --cpu-affinity: which processes are pinned to the CPUs in turn")
    p.add_argument("--cpu-dma-latency", type=int, default=None, metavar="US",
                   help="uav-launch --cpu-dma-latency: the CPUs' wake-up latency held at most US us")
    p.add_argument("--scenario", default="paper")
    p.add_argument("--case", default="circle")
    p.add_argument("--seed", type=int, default=2_000_000)
    p.add_argument("--episodes", type=int, default=1)
    p.add_argument("--loop", type=float, default=0.0, metavar="S",
                   help="one long run of S s flying case after case (memory growth reported)")
    p.add_argument("--timeout", type=float, default=600.0)
    p.add_argument("--run-dir", default="", help="default: runs/bench-<time>")
    p.add_argument("--json", type=Path, help="write the summary here")
    args = p.parse_args(argv)
    if not find_ros_environment():
        print(f"bench_ros: error: {NO_ENVIRONMENT}", file=sys.stderr)
        return 2
    args.policy = args.policy or default_policy(args.uavs)
    base = Path(args.run_dir or ROOT / "runs" / time.strftime("bench-%Y%m%d-%H%M%S"))
    runs, interrupted = [], False
    for e in range(args.episodes):
        run_dir = base / f"n{args.uavs}-c{args.container}-e{e}"
        try:
            run = run_once(args, args.seed + e, run_dir)
        except KeyboardInterrupt:  # Ctrl-C between two runs, outside the launcher's own handler
            run = {"status": INTERRUPTED}
        if run["status"] == INTERRUPTED:
            interrupted = True
            if args.loop and "record" in run:  # a loop's figures up to the interruption
                runs.append(run)
                print("bench_ros: interrupted: the summary covers the loop flown so far", file=sys.stderr)
            else:
                print(f"bench_ros: interrupted in episode {e}; "
                      + (f"the summary covers the {len(runs)} episode(s) before it" if runs
                         else "nothing to summarise"), file=sys.stderr, flush=True)
            break
        runs.append(run)
        print(f"episode {e}: exit {run['status']}, outcomes {run['record'].get('outcomes')}", flush=True)
    if not runs:
        return INTERRUPTED
    summary = summarise(runs, args)
    print_summary(summary)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(summary, indent=2) + "\n")
    if interrupted:
        return INTERRUPTED
    return 0 if all(r["status"] == 0 for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
