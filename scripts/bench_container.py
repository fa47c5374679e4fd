#!/usr/bin/env python3
"""Time one policy container's control step in one process, without DDS, and say where it goes.

    .venv/bin/python scripts/bench_container.py [--uavs 64] [--hosted 32] [--policy rltcw-sp]

Builds a container as ``policy_container`` does (``InputHub``, ``DecisionBatch``, ``--hosted``
``PolicyNode``s, the batched warm-up) on wall-clock time, and feeds it every UAV's serialized
odometry of a random test case (``--uavs`` UAVs at their starts, one step every 0.1 s) through
``InputHub.on_odom``, as its raw subscriptions would; each step ends with the batch flushed.
Prints the median wall time of a step over ``--steps`` steps and, from timing wrappers around
them, the median time a step spends in each part: reading odometry (``state_of``), what each
decision waits for (``waiting_for``), the observation snapshots, the one observation build, the
batched decisions and publishing the commands. What DDS and the executor add is not in it
(``bench_ros.py`` measures the whole loop).
"""

from __future__ import annotations

import argparse
import functools
import os
import time
from collections import defaultdict

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from uav_msgs_py import outgoing  # noqa: E402
from uav_msgs_py.node_main import ScanBackoff  # noqa: E402
from uav_msgs_py.scenario import load_scenario  # noqa: E402
from uav_nav_policy.node import fleet_view  # noqa: E402
from uav_nav_policy.node import policy_container  # noqa: E402
from uav_nav_policy.node import policy_core  # noqa: E402
from uav_nav_policy.node import policy_node  # noqa: E402
from uav_nav_policy.node.decision_inputs import warm_up  # noqa: E402
from uav_sim_world.cases import SPLITS, CaseGenerator  # noqa: E402

PARTS = {  # label: (object, attribute) timed per step
    "read odometry (state_of)": (policy_node.PolicyNode, "state_of"),
    "what to wait for (waiting_for)": (fleet_view.FleetView, "waiting_for"),
    "observation snapshots": (fleet_view.FleetView, "snapshot"),
    "one observation build": (policy_core.PolicyCore, "observe"),
    "batched decisions": (policy_container, "decide_together"),
    "publish commands": (policy_node.PolicyNode, "send"),
}


def timed(spent: dict, label: str, func):
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        started = time.perf_counter()
        try:
            return func(*args, **kwargs)
        finally:
            spent[label] += time.perf_counter() - started
    return wrapper


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--uavs", type=int, default=64)
    parser.add_argument("--hosted", type=int, default=32)
    parser.add_argument("--policy", default="rltcw-sp")
    parser.add_argument("--steps", type=int, default=30)
    args = parser.parse_args()
    spent: dict[str, float] = defaultdict(float)
    for label, (owner, name) in PARTS.items():
        setattr(owner, name, timed(spent, label, getattr(owner, name)))

    rclpy.init()
    scenario = load_scenario("paper")
    case = CaseGenerator(scenario).make("random", args.uavs, SPLITS["test"][0])
    host = Node("policy_container")
    hub = policy_container.InputHub(host, ScanBackoff(0.5, 0.5))
    batch = policy_container.DecisionBatch(host, 0.01)
    overrides = [Parameter("variant", value=args.policy), Parameter("fleet_size", value=args.uavs)]
    nodes = [policy_node.PolicyNode(namespace=f"/uav{i}", input_hub=hub, batcher=batch,
                                    parameter_overrides=overrides) for i in range(args.hosted)]
    cores = [node.core for node in nodes]
    for core in cores:
        batch.register(core)
        core.on_goal(case.goals[core.own_id].copy())  # as the latched goal arrives: its route field now
        for j in range(args.uavs):
            core.view.add_known(j)
    warm_up(cores, host.get_logger().warning)

    def step() -> float:
        stamp = round(time.time(), 1)
        messages = [outgoing.to_bytes(outgoing.odometry(f"uav{j}", stamp, case.starts[j], scenario.uav.altitude_m,
                                               0.0, np.zeros(2))) for j in range(args.uavs)]
        started = time.perf_counter()
        for j, data in enumerate(messages):
            hub.on_odom(j, data)
        batch.flush()
        return time.perf_counter() - started

    for _ in range(3):
        step()
        time.sleep(0.1 - time.time() % 0.1 + 0.001)
    totals, parts = [], defaultdict(list)
    for _ in range(args.steps):
        time.sleep(0.1 - time.time() % 0.1 + 0.001)
        spent.clear()
        totals.append(step())
        for label in PARTS:
            parts[label].append(spent[label])
    print(f"{args.policy}, {args.hosted} hosted of {args.uavs} UAVs: step {np.median(totals) * 1e3:.1f} ms "
          f"(median of {args.steps}; min {min(totals) * 1e3:.1f})")
    for label in PARTS:
        print(f"  {label:<32} {np.median(parts[label]) * 1e3:6.2f} ms")
    for node in nodes + [host]:
        node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
