"""``uav-eval``: fly a policy on seeded cases with the batched world and print Section VI metrics.

Beyond 8 UAVs a fleet flies its dense-fleet setting (``uav_msgs_py.fleets``): J_n = 10 observed
neighbours."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from uav_msgs_py.heap import keep_freed_memory
from uav_msgs_py.fleets import for_fleet
from uav_msgs_py.scenario import ScenarioError, load_scenario
from uav_nav_policy.networks.nets import ModelFileError
from uav_nav_policy.policies.registry import make_policy, policy_names
from uav_sim_world.cases import KINDS, SPLITS, CaseError, CaseGenerator
from uav_harness.evaluate import EvalResult, run_policy
from uav_harness.online_eval import BatchSinrLearning
from uav_harness.ray_eval import PolicySpec, run_policy_on_ray
from uav_harness import harness_policies  # noqa: F401  (registers oracle and the sb3-* agents)
from uav_sim_world.plotting import save_trajectory_png

JSON_KEYS = ("policy", "scenario", "agents", "episodes", "seed", "success_rate", "collision_rate",
             "disconnection_rate", "stuck_rate", "amt_s", "extra_time_p50_s", "extra_time_p90_s",
             "min_separation_m", "wall_time_s")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="uav-eval", description=__doc__)
    p.add_argument("--scenario", default="paper", help="shipped scenario name or YAML path")
    p.add_argument("--agents", type=int, default=2, help="UAVs per episode")
    p.add_argument("--episodes", type=int, default=100, help="number of test cases")
    p.add_argument("--seed", type=int, default=SPLITS["test"][0],
                   help="first case seed (episode e uses seed + e); default: start of the test range")
    p.add_argument("--policy", default="orca", help=f"one of {', '.join(policy_names())}")
    p.add_argument("--cases", choices=KINDS, default="random", help="case generator")
    p.add_argument("--model", default=None, help="model file for learned policies")
    p.add_argument("--batch", type=int, default=256, help="episodes simulated together")
    p.add_argument("--ignore-connectivity", action="store_true",
                   help="a failed connectivity check does not end a flight (collision avoidance alone)")
    p.add_argument("--json", type=Path, help="write the metrics as JSON here")
    p.add_argument("--plot", type=Path, help="draw the first episodes' trajectories to this PNG")
    p.add_argument("--plot-episodes", type=int, default=6, help="episodes drawn by --plot")
    p.add_argument("--online-sinr", action="store_true",
                   help="refit the SINR network on everything measured after each --batch of "
                        "episodes (the node's online learning, pooled) and report SR by batch")
    p.add_argument("--workers", type=int, default=1,
                   help="fly shares of the cases N at a time: here and as N - 1 Ray tasks "
                        "(1: all here); the metrics are the same whatever N")
    p.add_argument("--ray-address", default=None,
                   help="with --workers: join this Ray cluster (auto, or HOST:6379 of "
                        "`ray start --head`) instead of starting a local one; RAY_ADDRESS does "
                        "the same (docs/scaling.md)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return p


def report(result: EvalResult, args: argparse.Namespace, wall: float) -> dict:
    m = result.metrics
    return {"policy": args.policy, "scenario": args.scenario, "agents": args.agents,
            "episodes": args.episodes, "seed": args.seed, **m.as_dict(), "wall_time_s": wall}


def print_table(row: dict) -> None:
    print(f"{'policy':<10} {'scenario':<10} {'J':>2} {'eps':>5} {'SR':>6} {'CR':>6} {'DR':>6} "
          f"{'stuck':>6} {'AMT s':>6} {'p50 s':>6} {'p90 s':>6} {'minsep':>7} {'wall s':>7}")
    print(f"{row['policy']:<10} {Path(str(row['scenario'])).stem:<10} {row['agents']:>2} "
          f"{row['episodes']:>5} {row['success_rate']:>6.3f} {row['collision_rate']:>6.3f} "
          f"{row['disconnection_rate']:>6.3f} {row['stuck_rate']:>6.3f} {row['amt_s']:>6.2f} "
          f"{row['extra_time_p50_s']:>6.2f} {row['extra_time_p90_s']:>6.2f} "
          f"{row['min_separation_m']:>7.2f} {row['wall_time_s']:>7.1f}")


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if min(args.agents, args.episodes, args.batch, args.workers) < 1 or args.plot_episodes < 0:
        print("uav-eval: error: --agents, --episodes, --batch and --workers must be >= 1, "
              "--plot-episodes >= 0", file=sys.stderr)
        return 2
    keep_freed_memory()
    on_ray = args.workers > 1
    if on_ray and args.online_sinr:
        print("uav-eval: error: --online-sinr learns batch after batch in one process; "
              "it cannot run with --workers", file=sys.stderr)
        return 2
    try:
        scenario = for_fleet(load_scenario(args.scenario), args.agents)
        policy = make_policy(args.policy, model=args.model, agents=args.agents,
                             trainable=args.online_sinr)   # online learning refits its SINR network
        generator = CaseGenerator(scenario)
        cases = generator.make_many(args.cases, args.agents, args.seed, args.episodes)
    except (ScenarioError, CaseError, ValueError, FileNotFoundError, ModelFileError) as exc:
        print(f"uav-eval: error: {exc}", file=sys.stderr)
        return 2
    learner = None
    if args.online_sinr:
        try:
            learner = BatchSinrLearning(policy, seed=args.seed)
        except ValueError as exc:
            print(f"uav-eval: error: {exc}", file=sys.stderr)
            return 2
    started = time.perf_counter()
    flight = {"batch_size": args.batch, "record": args.plot_episodes if args.plot else 0,
              "progress": not args.no_progress and sys.stderr.isatty(),
              "disconnection_ends_flight": not args.ignore_connectivity}
    if on_ray:
        spec = PolicySpec(args.policy, args.model, args.agents)
        result = run_policy_on_ray(scenario, policy, spec, cases, args.workers, args.ray_address, **flight)
    else:
        result = run_policy(scenario, policy, cases, learner=learner, **flight)
    row = report(result, args, time.perf_counter() - started)
    print_table(row)
    document = {k: row[k] for k in JSON_KEYS}
    if learner is not None:
        print("online SINR learning, SR by batch of " f"{args.batch}: "
              + " ".join(f"{b['success_rate']:.3f}" for b in learner.batches))
        document["online_sinr_batches"] = learner.batches
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(document, indent=2) + "\n")
    if args.plot:
        save_trajectory_png(scenario, cases, result.trajectories, args.plot,
                            title=f"{args.policy} on {scenario.name}, {args.agents} UAVs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
