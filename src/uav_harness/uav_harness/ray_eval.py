"""``uav-eval --workers N``: the cases cut into contiguous shares, flown N at a time: by this
process and by N - 1 Ray tasks, each with its own copy of the policy, joined in case order.

Every episode's world draws from its own case seed and the policies decide row by row, so a
share flies exactly as it would inside one process: the per-episode arrays, and so the
metrics, are the same bit for bit whatever N (``test_ray_eval``). The shares are handed out as
the flyers come free: a thread hands the Ray workers theirs the moment one finishes, while this
process flies its own (and the workers' start-up, a few seconds, is spent flying here). Local
by default (a Ray instance of N - 1 CPUs for this run); ``address`` joins a running cluster
(docs/scaling.md).
"""

from __future__ import annotations

import logging
import math
import os
import threading
from collections import deque
from dataclasses import dataclass

from tqdm import tqdm

from uav_msgs_py.heap import keep_freed_memory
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
        keep_freed_memory()
        self.scenario, self.policy, self.cases, self.options = scenario, spec.build(), cases, options

    def fly(self, first: int, last: int, record: int) -> EvalResult:
        return run_policy(self.scenario, self.policy, self.cases[first:last], record=record, **self.options)


class Shares:
    """The shares not yet flown, taken under a lock by this process (from the back) and by the
    thread that feeds the Ray flyers (from the front); ``error`` is the feeder's failure."""

    def __init__(self, parts: list[tuple[int, int]]):
        self._parts, self._lock = deque(parts), threading.Lock()
        self.error: BaseException | None = None

    def take(self, front: bool) -> tuple[int, int] | None:
        with self._lock:
            if not self._parts or self.error is not None:
                return None
            return self._parts.popleft() if front else self._parts.pop()


def _kept(record: int, first: int, last: int) -> int:
    """How many of the share [first, last) fall among the first ``record`` episodes kept."""
    return max(0, min(record - first, last - first))


def _feed_ray_flyers(flyers: list, queue: Shares, record: int, flown: dict[int, EvalResult], bar: tqdm) -> None:
    """Hand each Ray flyer the next share the moment it comes free (in a thread, so a worker never
    waits for this process to finish a share of its own), and file the results."""
    import ray

    remote: dict = {}

    def hand(flyer) -> None:
        if (share := queue.take(front=True)) is not None:
            a, b = share
            remote[flyer.fly.remote(a, b, _kept(record, a, b))] = (a, b, flyer)

    try:
        for flyer in flyers:
            hand(flyer)
        while remote:
            (ref,), _ = ray.wait(list(remote), num_returns=1)
            a, b, flyer = remote.pop(ref)
            flown[a] = ray.get(ref)
            bar.update(b - a)
            hand(flyer)
    except BaseException as error:  # noqa: BLE001  (re-raised by the caller's thread)
        queue.error = error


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
        flyers = [ray.remote(num_cpus=1)(Flyer).remote(scenario, spec, cases_ref, options)
                  for _ in range(workers - 1)]
        queue = Shares(shares(len(cases), workers, batch_size))
        flown: dict[int, EvalResult] = {}
        with tqdm(total=len(cases), unit="episode", disable=not progress, desc=spec.name) as bar:
            feeder = threading.Thread(target=_feed_ray_flyers, args=(flyers, queue, record, flown, bar),
                                      name="ray-feeder", daemon=True)
            feeder.start()
            # one core per flyer: run_policy holds this process's BLAS to one thread
            while (share := queue.take(front=False)) is not None:   # this process flies from the back
                a, b = share
                flown[a] = run_policy(scenario, policy, cases[a:b], record=_kept(record, a, b), **options)
                bar.update(b - a)
            feeder.join()
        if queue.error is not None:
            raise queue.error
        return join_results(cases, [flown[a] for a in sorted(flown)])
    finally:
        if started_here:
            ray.shutdown()
