#!/usr/bin/env python3
"""Benchmark the batched core on one core: simulator agent-steps/s and measured SINRs/s.

Simulator: B = 256 episodes x J = 8 UAVs, ``straight`` policy, SINR measured every step with
N_m = 100 (disconnection not terminal, so every UAV keeps flying). Prints the figures and
optionally writes them as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from uav_msgs_py.scenario import load_scenario  # noqa: E402
from uav_cellular_model.radio import RadioModel  # noqa: E402
from uav_nav_policy.baselines import StraightPolicy  # noqa: E402
from uav_sim_world.cases import SPLITS, CaseGenerator  # noqa: E402
from uav_sim_world.world import BatchedWorld  # noqa: E402


def bench_simulator(scenario, batch: int, agents: int, steps: int) -> float:
    cases = CaseGenerator(scenario).make_many("random", agents, SPLITS["test"][0], batch)
    world = BatchedWorld(scenario, cases, disconnection_ends_flight=False)
    policy = StraightPolicy()
    policy.reset(scenario, batch, agents)
    world.step(policy.act(world.observe()))  # warm-up
    done = 0
    started = time.perf_counter()
    for _ in range(steps):
        done += int(world.active.sum())
        world.step(policy.act(world.observe()))
    return done / (time.perf_counter() - started)


def bench_measurements(scenario, positions: int, repeats: int) -> float:
    radio = RadioModel(scenario)
    rng = np.random.default_rng(0)
    xy = rng.uniform([0, 0], [400, 300], size=(positions // 8, 8, 2))
    seeds = np.arange(len(xy))
    started = time.perf_counter()
    for step in range(repeats):
        radio.measure_episodes(xy, seeds, step)
    return positions * repeats / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenario", default="paper")
    parser.add_argument("--steps", type=int, default=24,
                        help="steps timed (24 steps = 12 s, before any UAV can arrive)")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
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
