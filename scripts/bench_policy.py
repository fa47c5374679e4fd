#!/usr/bin/env python3
"""Benchmark one UAV's RLTCW-SP decision on one thread, and batched decisions per second.

A decision is what a policy node runs (``decide_together`` of its one ``Decider``): the
velocity-filter update of its neighbours (filterpy's equations over the stacked tracks),
building the features of every candidate, the SINR prediction and the value network's forward
pass over the full action set: 4 neighbours, 8 GBSs. Prints p50/p99 latency back to back (each
observation decided once before, as a node mid-flight has its destination's route field; those
first decisions are reported apart) and with the thread asleep ``--gap-ms`` between decisions
(a node at 10 Hz: what a decision needs is evicted from the caches meanwhile, so a live decision
costs more), and the batched throughput (B = 256 episodes x J = 2 UAVs, as training and
uav-eval use it).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from uav_msgs_py.heap import keep_freed_memory  # noqa: E402
from uav_msgs_py.scenario import load_scenario  # noqa: E402
from uav_nav_policy.node.batch_decider import decide_together  # noqa: E402
from uav_nav_policy.node.decider import Decider  # noqa: E402
from uav_nav_policy.networks.nets import RltcwModel  # noqa: E402
from uav_nav_policy.policies.registry import shipped_model  # noqa: E402
from uav_nav_policy.policies.rltcw import RltcwPolicy  # noqa: E402
from uav_sim_world.cases import SPLITS, CaseGenerator  # noqa: E402
from uav_sim_world.world import BatchedWorld  # noqa: E402


def crowded_observations(scenario, count: int):
    """Observations of UAV 0 among 5 UAVs (so 4 neighbours), from flights of test cases."""
    generator = CaseGenerator(scenario)
    rng = np.random.default_rng(0)
    observations = []
    first = SPLITS["test"][0]
    while len(observations) < count:
        cases = generator.make_many("circle", 5, first, 16)
        first += 16
        world = BatchedWorld(scenario, cases, disconnection_ends_flight=False)
        for _ in range(20):
            obs = world.observe()
            observations += [slice_obs(obs, b) for b in range(len(cases)) if obs.neighbour_mask[b, 0].sum() == 4]
            world.step(rng.normal(0, 3, world.position.shape) + (world.goal - world.position) * 0.05)
    return observations[:count]


def slice_obs(obs, b):
    from dataclasses import fields, replace

    kw = {f.name: getattr(obs, f.name)[b:b + 1, :1] for f in fields(obs)
          if isinstance(getattr(obs, f.name), np.ndarray)}
    return replace(obs, **kw)


def decision_ms(decider: Decider, observations, gap_s: float = 0.0) -> np.ndarray:
    """Wall ms of one decision on each observation, the thread asleep ``gap_s`` before each."""
    out = []
    for obs in observations:
        if gap_s:
            time.sleep(gap_s)
        started = time.perf_counter()
        decide_together([decider], [obs])
        out.append(time.perf_counter() - started)
    return np.array(out) * 1000.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--model", type=Path, default=None)
    parser.add_argument("--decisions", type=int, default=2000)
    parser.add_argument("--gap-ms", type=float, default=100.0, help="sleep between the spaced decisions")
    parser.add_argument("--spaced", type=int, default=50, help="decisions timed --gap-ms apart")
    parser.add_argument("--rounds", type=int, default=20, help="batched decisions timed")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--default-heap", action="store_true",
                        help="leave glibc's allocator as it is (uav-eval and uav-train keep freed memory)")
    args = parser.parse_args()
    heap_kept = not args.default_heap and keep_freed_memory()
    torch.set_num_threads(1)
    scenario = load_scenario("paper")
    model = RltcwModel.load(args.model or shipped_model("rltcw-sp", 5))
    single = Decider("rltcw-sp", str(args.model) if args.model else None, scenario, fallback="",
                     fleet_size=5)
    observations = crowded_observations(scenario, args.decisions)
    # A node computes its destination's route field at its first decision, once a flight: the
    # first decision on each observation is timed apart, the others see the field cached.
    first = decision_ms(single, observations)
    lat = decision_ms(single, observations)
    spaced = decision_ms(single, observations[:args.spaced], args.gap_ms / 1000.0)
    cases = CaseGenerator(scenario).make_many("random", 2, SPLITS["test"][0], 256)
    world = BatchedWorld(scenario, cases)
    batched = RltcwPolicy(model, "rltcw-sp")
    batched.reset(scenario, *world.shape)
    obs = world.observe()
    batched.act(obs)
    acts = []
    for _ in range(args.rounds):
        started = time.perf_counter()
        batched.act(obs)
        acts.append(time.perf_counter() - started)
    per_s = args.rounds * obs.active.sum() / sum(acts)
    fastest_per_s = obs.active.sum() / min(acts)
    result = {"p50_ms": round(float(np.percentile(lat, 50)), 3), "p99_ms": round(float(np.percentile(lat, 99)), 3),
              "first_p50_ms": round(float(np.percentile(first, 50)), 3),
              "first_p99_ms": round(float(np.percentile(first, 99)), 3),
              "spaced_p50_ms": round(float(np.percentile(spaced, 50)), 3),
              "spaced_p99_ms": round(float(np.percentile(spaced, 99)), 3), "gap_ms": args.gap_ms,
              "decisions_per_s": round(float(per_s)), "fastest_decisions_per_s": round(float(fastest_per_s)),
              "decisions_timed": len(lat), "threads": 1, "freed_memory_kept": heap_kept,
              "actions": single.policy.actions.size, "neighbours": int(observations[0].neighbour_mask.sum())}
    print(f"single UAV decision ({result['actions']} actions, {result['neighbours']} neighbours, 8 GBSs, the node's path): "
          f"p50 {result['p50_ms']:.3f} ms, p99 {result['p99_ms']:.3f} ms over {len(lat)} decisions")
    print(f"  first decisions (a new destination's route field computed on some): p50 {result['first_p50_ms']:.3f} ms, "
          f"p99 {result['first_p99_ms']:.3f} ms over {len(first)} decisions")
    print(f"  {args.gap_ms:g} ms apart (a live node's cold start): p50 {result['spaced_p50_ms']:.3f} ms, "
          f"p99 {result['spaced_p99_ms']:.3f} ms over {len(spaced)} decisions")
    print(f"batched (256 episodes x 2 UAVs): {result['decisions_per_s']:,} decisions/s over {args.rounds} rounds, "
          f"{result['fastest_decisions_per_s']:,} in the fastest"
          + ("" if heap_kept else " (glibc's default heap)"))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
