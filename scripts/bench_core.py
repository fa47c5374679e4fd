#!/usr/bin/env python3
"""Benchmark the batched core on one core: simulator agent-steps/s and measured SINRs/s.

Simulator: B = 256 episodes x J = 8 UAVs, ``straight`` policy, SINR measured every step with
N_m = 100 (disconnection not terminal, so every UAV keeps flying; collisions still end flights,
and agent-steps count flying UAVs only). Prints the figures and optionally writes them as JSON;
``--profile`` prints instead where the simulator's time goes (cProfile, by own time).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from uav_msgs_py.heap import keep_freed_memory  # noqa: E402
from uav_msgs_py.scenario import load_scenario  # noqa: E402
from uav_cellular_model.radio import RadioModel  # noqa: E402
from uav_nav_policy.policies.baselines import StraightPolicy  # noqa: E402
from uav_sim_world.cases import SPLITS, CaseGenerator  # noqa: E402
from uav_sim_world.world import BatchedWorld  # noqa: E402


def simulator(scenario, batch: int, agents: int) -> tuple[BatchedWorld, StraightPolicy]:
    """The benchmarked world (test-split random cases) and its policy, one step in."""
    cases = CaseGenerator(scenario).make_many("random", agents, SPLITS["test"][0], batch)
    world = BatchedWorld(scenario, cases, disconnection_ends_flight=False)
    policy = StraightPolicy()
    policy.reset(scenario, batch, agents)
    world.step(policy.act(world.observe()))  # warm-up
    return world, policy


def fly(world: BatchedWorld, policy: StraightPolicy, steps: int) -> int:
    """Observe, decide and step ``steps`` times; returns the agent-steps flown."""
    done = 0
    for _ in range(steps):
        done += int(world.active.sum())
        world.step(policy.act(world.observe()))
    return done


def bench_simulator(scenario, batch: int, agents: int, steps: int) -> float:
    world, policy = simulator(scenario, batch, agents)
    started = time.perf_counter()
    done = fly(world, policy, steps)
    return done / (time.perf_counter() - started)


def bench_measurements(scenario, positions: int, repeats: int) -> float:
    radio = RadioModel(scenario)
    rng = np.random.default_rng(0)
    xy = rng.uniform([0, 0], [400, 300], size=(positions // 8, 8, 2))
    fading = radio.fading(list(range(len(xy))), 8)
    everyone = np.ones(xy.shape[:2], dtype=bool)
    started = time.perf_counter()
    for step in range(repeats):
        radio.measure_episodes(xy, fading, step, everyone)
    return positions * repeats / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenario", default="paper")
    parser.add_argument("--steps", type=int, default=24,
                        help="steps timed (24 steps = 12 s, before any UAV can arrive)")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--profile", action="store_true", help="profile the simulator instead")
    parser.add_argument("--default-heap", action="store_true",
                        help="leave glibc's allocator as it is (uav-eval and uav-train keep freed memory)")
    args = parser.parse_args()
    if not args.default_heap:
        keep_freed_memory()
    scenario = load_scenario(args.scenario)
    if args.profile:
        profile = cProfile.Profile()
        profile.runcall(fly, *simulator(scenario, 256, 8), args.steps)
        pstats.Stats(profile).sort_stats("tottime").print_stats(16)
        return
    steps_per_s = bench_simulator(scenario, 256, 8, args.steps)
    sinr_per_s = bench_measurements(scenario, 2048, args.steps)
    result = {"agent_steps_per_s": round(steps_per_s), "measured_sinr_per_s": round(sinr_per_s),
              "batch": 256, "agents": 8, "measurements": scenario.radio.measurements,
              "omp_num_threads": os.environ["OMP_NUM_THREADS"]}
    print(f"simulator: {steps_per_s:,.0f} agent-steps/s (B=256, J=8, straight, N_m="
          f"{scenario.radio.measurements} every step)")
    print(f"radio:     {sinr_per_s:,.0f} measured SINRs/s")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
