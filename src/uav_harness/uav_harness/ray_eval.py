"""``uav-eval --workers N``: the cases cut into contiguous shares, each flown as a Ray task by
a worker with its own copy of the policy, joined in case order.

Every episode's world draws from its own case seed and the policies decide row by row, so a
share flies exactly as it would inside one process: the per-episode arrays, and so the
metrics, are the same bit for bit whatever N (``test_ray_eval``). Local by default (a Ray
instance of N CPUs for this run); ``address`` joins a running cluster (docs/scaling.md).
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass

from tqdm import tqdm

from uav_msgs_py.scenario import Scenario
from uav_sim_world.cases import Case
from uav_harness.evaluate import EvalResult, join_results, run_policy


@dataclass(frozen=True)
class PolicySpec:
    """How a worker builds its own copy of the policy (policies are not shipped between processes)."""

    name: str
    model: str | None
    agents: int

    def build(self):
        from uav_nav_policy.registry import make_policy
        from uav_harness import harness_policies  # noqa: F401  (oracle, sb3-*)

        return make_policy(self.name, model=self.model, agents=self.agents)


def shares(count: int, workers: int, batch_size: int) -> list[tuple[int, int]]:
    """Contiguous [first, last) ranges of at most ``batch_size`` cases, about equal, at least
    ``workers`` of them where there are that many cases."""
    size = max(1, min(batch_size, math.ceil(count / workers)))
    parts = math.ceil(count / size)
    bounds = [round(i * count / parts) for i in range(parts + 1)]
    return [(a, b) for a, b in zip(bounds, bounds[1:]) if b > a]


def _fly_share(scenario: Scenario, spec: PolicySpec, cases: list[Case], batch_size: int, record: int,
               disconnection_ends_flight: bool) -> EvalResult:
    return run_policy(scenario, spec.build(), cases, batch_size=batch_size, record=record,
                      disconnection_ends_flight=disconnection_ends_flight)


def run_policy_on_ray(scenario: Scenario, spec: PolicySpec, cases: list[Case], workers: int,
                      address: str | None = None, batch_size: int = 256, record: int = 0,
                      progress: bool = False, disconnection_ends_flight: bool = True) -> EvalResult:
    """``run_policy`` over Ray: ``workers`` one-CPU tasks at a time, on this machine or ``address``."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    import ray

    address = address or os.environ.get("RAY_ADDRESS") or None   # Ray's own variable
    started_here = not ray.is_initialized()
    if started_here:
        local = {"num_cpus": workers} if address is None else {}
        ray.init(address=address, include_dashboard=False, logging_level=logging.WARNING,
                 log_to_driver=True, **local)
    try:
        fly = ray.remote(num_cpus=1)(_fly_share)
        scenario_ref = ray.put(scenario)
        pending = {fly.remote(scenario_ref, spec, cases[a:b], batch_size, max(0, min(record - a, b - a)),
                              disconnection_ends_flight): (a, b) for a, b in shares(len(cases), workers, batch_size)}
        done: dict[int, EvalResult] = {}
        with tqdm(total=len(cases), unit="episode", disable=not progress, desc=spec.name) as bar:
            waiting = list(pending)
            while waiting:
                ready, waiting = ray.wait(waiting, num_returns=1)
                first, last = pending[ready[0]]
                done[first] = ray.get(ready[0])
                bar.update(last - first)
        return join_results(cases, [done[first] for first in sorted(done)])
    finally:
        if started_here:
            ray.shutdown()

