"""``uav-eval --workers N``: the cases cut into contiguous shares, flown N at a time: by this
process and by N - 1 Ray tasks, each with its own copy of the policy, joined in case order.

Every episode's world draws from its own case seed and the policies decide row by row, so a
share flies exactly as it would inside one process: the per-episode arrays, and so the
metrics, are the same bit for bit whatever N (``test_ray_eval``). The shares are handed out as
the flyers come free, so the Ray workers' start-up (a few seconds) is spent flying here. Local
by default (a Ray instance of N - 1 CPUs for this run); ``address`` joins a running cluster
(docs/scaling.md).
"""

from __future__ import annotations

import logging
import math
import os
from collections import deque
from dataclasses import dataclass

from tqdm import tqdm

from uav_msgs_py.scenario import Scenario
from uav_nav_policy.policies.policy import Policy
from uav_sim_world.cases import Case
from uav_harness.evaluate import EvalResult, join_results, run_policy

SHARES_PER_FLYER = 4
"""Shares per flyer: enough to even out start-up and slow shares, few enough to keep each
share's batch large (100 episodes fly as fast per episode as 256)."""


@dataclass(frozen=True)
class PolicySpec:
    """How a worker builds its own copy of the policy (policies are not shipped between processes)."""

    name: str
    model: str | None
    agents: int

    def build(self) -> Policy:
        from uav_nav_policy.policies.registry import make_policy
        from uav_harness import harness_policies  # noqa: F401  (oracle, sb3-*)

        return make_policy(self.name, model=self.model, agents=self.agents)


def shares(count: int, flyers: int, batch_size: int) -> list[tuple[int, int]]:
    """Contiguous [first, last) ranges of about equal size, at most ``batch_size`` cases each,
    ``SHARES_PER_FLYER`` per flyer where there are that many cases."""
    parts = max(math.ceil(count / batch_size), min(count, flyers * SHARES_PER_FLYER))
    bounds = [round(i * count / parts) for i in range(parts + 1)]
    return [(a, b) for a, b in zip(bounds, bounds[1:]) if b > a]


class Flyer:
    """One Ray worker's policy and cases, built once (a policy keeps per-scenario caches, such
    as its route fields, that a fresh copy per share would rebuild)."""

    def __init__(self, scenario: Scenario, spec: PolicySpec, cases: list[Case], options: dict):
        self.scenario, self.policy, self.cases, self.options = scenario, spec.build(), cases, options

    def fly(self, first: int, last: int, record: int) -> EvalResult:
        return run_policy(self.scenario, self.policy, self.cases[first:last], record=record, **self.options)


def run_policy_on_ray(scenario: Scenario, policy: Policy, spec: PolicySpec, cases: list[Case], workers: int,
                      address: str | None = None, batch_size: int = 256, record: int = 0,
                      progress: bool = False, disconnection_ends_flight: bool = True) -> EvalResult:
    """``run_policy`` with ``workers`` flyers: ``policy`` here, and ``workers - 1`` one-CPU Ray
    tasks built from ``spec``, on this machine or the cluster at ``address``."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    import ray

    address = address or os.environ.get("RAY_ADDRESS") or None   # Ray's own variable
    started_here = not ray.is_initialized()
    if started_here:
        if address is None:  # a local instance for this run: its workers fly at the driver's priority
            os.environ.setdefault("RAY_worker_niceness", "0")
        local = {"num_cpus": workers - 1} if address is None else {}
        ray.init(address=address, include_dashboard=False, logging_level=logging.WARNING, **local)
    try:
        options = {"batch_size": batch_size, "disconnection_ends_flight": disconnection_ends_flight}
        cases_ref = ray.put(cases)
        idle = [ray.remote(num_cpus=1)(Flyer).remote(scenario, spec, cases_ref, options)
                for _ in range(workers - 1)]
        queue = deque(shares(len(cases), workers, batch_size))
        flown: dict[int, EvalResult] = {}
        remote: dict = {}

        def keep(a: int, b: int) -> int:
            return max(0, min(record - a, b - a))

        # one core per flyer: run_policy holds this process's BLAS to one thread
        with tqdm(total=len(cases), unit="episode", disable=not progress, desc=spec.name) as bar:
            while queue or remote:
                while queue and idle:                           # the Ray workers take from the front
                    a, b = queue.popleft()
                    flyer = idle.pop()
                    remote[flyer.fly.remote(a, b, keep(a, b))] = (a, b, flyer)
                if queue:                                       # this process flies from the back
                    a, b = queue.pop()
                    flown[a] = run_policy(scenario, policy, cases[a:b], record=keep(a, b), **options)
                    bar.update(b - a)
                if not remote:
                    continue
                ready, _ = ray.wait(list(remote), num_returns=1, timeout=None if not queue else 0)
                for ref in ready:
                    a, b, flyer = remote.pop(ref)
                    flown[a] = ray.get(ref)
                    idle.append(flyer)
                    bar.update(b - a)
        return join_results(cases, [flown[a] for a in sorted(flown)])
    finally:
        if started_here:
            ray.shutdown()
