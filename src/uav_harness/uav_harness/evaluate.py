"""Closed-loop evaluation of a policy on many cases with the batched world."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from uav_msgs_py.scenario import Scenario
from uav_nav_policy.policies.policy import Policy
from uav_sim_world.cases import Case
from uav_sim_world.metrics import Metrics, summarise
from uav_sim_world.world import BatchedWorld


@dataclass
class EvalResult:
    """Per-UAV outcomes of every case, their metrics, and recorded trajectories if asked."""

    cases: list[Case]
    outcome: np.ndarray         # (E, J)
    end_time: np.ndarray        # (E, J)
    straight_time: np.ndarray   # (E, J)
    min_separation: np.ndarray  # (E, J)
    trajectories: list[np.ndarray]  # per recorded case: (T+1, J, 2)
    metrics: Metrics


def run_policy(scenario: Scenario, policy: Policy, cases: list[Case], batch_size: int = 256,
               record: int = 0, progress: bool = False,
               disconnection_ends_flight: bool = True, learner=None) -> EvalResult:
    """Fly ``policy`` on every case, ``batch_size`` episodes at a time; record the first ``record``.

    ``disconnection_ends_flight=False`` measures collision avoidance alone (CADRL's setting).
    ``learner`` (``online_eval.BatchSinrLearning``) sees every observation and learns after
    each batch. BLAS and OpenMP run on one thread: the networks' matrices are small (two BLAS
    threads made an 8-UAV evaluation 1.4x slower here), OpenBLAS's last bits depend on its thread
    count, and a Ray flyer must not spin threads on its neighbours' cores (``ray_eval``).
    """
    with threadpool_limits(limits=1):
        return _run(scenario, policy, cases, batch_size, record, progress, disconnection_ends_flight, learner)


def _run(scenario: Scenario, policy: Policy, cases: list[Case], batch_size: int, record: int,
         progress: bool, disconnection_ends_flight: bool, learner) -> EvalResult:
    parts: list[EvalResult] = []
    bar = tqdm(total=len(cases), unit="episode", disable=not progress, desc=policy.name)
    for first in range(0, len(cases), batch_size):
        chunk = cases[first:first + batch_size]
        keep = max(0, min(record - first, len(chunk)))
        world = BatchedWorld(scenario, chunk, record=keep > 0,
                             disconnection_ends_flight=disconnection_ends_flight)
        policy.reset(scenario, *world.shape)
        while not world.done:
            obs = world.observe()
            if learner is not None:
                learner.observe(obs)
            world.step(policy.act(obs))
        if learner is not None:
            learner.end_batch(world.outcome)
        stacked = np.stack(world.trajectory) if keep else None
        parts.append(_result(chunk, world.outcome, world.end_time, world.straight_time,
                             world.min_separation, [stacked[:, b] for b in range(keep)]))
        bar.update(len(chunk))
    bar.close()
    return join_results(cases, parts)


def _result(cases: list[Case], outcome: np.ndarray, end: np.ndarray, straight: np.ndarray,
            sep: np.ndarray, trajectories: list[np.ndarray]) -> EvalResult:
    return EvalResult(cases, outcome, end, straight, sep, trajectories, summarise(outcome, end, straight, sep))


def join_results(cases: list[Case], parts: list[EvalResult]) -> EvalResult:
    """One result of consecutive parts (their cases in order, together ``cases``)."""
    outcome, end, straight, sep = (np.concatenate([getattr(r, k) for r in parts])
                                   for k in ("outcome", "end_time", "straight_time", "min_separation"))
    return _result(cases, outcome, end, straight, sep, [t for r in parts for t in r.trajectories])
