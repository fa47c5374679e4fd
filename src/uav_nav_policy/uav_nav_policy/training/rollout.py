"""Flying a batched episode for learning: the rewards received, the value targets, the measurements.

The trainer never imports a simulator: a ``World`` is anything with the batched world's
interface. Targets are the discounted sum of the rewards actually received (CrowdNav), blended
with bootstrapped values by TD(λ) and bounded as ``value.py`` documents. A flight cut off by the
stuck limit is a truncation, not a terminal event: the state carries no clock, so its last target
bootstraps from the value of where it was.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from uav_msgs_py.observation import Observation
from uav_msgs_py.outcomes import Outcome
from uav_msgs_py.scenario import Scenario
from uav_cellular_model.levels import SinrLevels
from uav_nav_policy.networks.features import sinr_features
from uav_nav_policy.policies.reward import RewardConfig, collision_reward, sinr_reward
from uav_nav_policy.policies.rltcw import RltcwPolicy
from uav_nav_policy.policies.value import bounded_correction, straight_line_value, value_floor

TERMINAL_EVENTS = (Outcome.SUCCESS, Outcome.COLLISION, Outcome.DISCONNECTION)


class World(Protocol):
    """The batched-world interface the trainer needs (``uav_sim_world.world.BatchedWorld`` has it)."""

    scenario: Scenario
    step_index: int
    check_every: int
    outcome: np.ndarray
    end_time: np.ndarray
    sinr_db: np.ndarray

    @property
    def done(self) -> bool: ...

    def observe(self) -> Observation: ...

    def step(self, command: np.ndarray): ...


@dataclass
class Rollout:
    """What one batched episode produced for learning."""

    state_x: np.ndarray     # (N, F) features of s_t of every flying UAV-step
    correction: np.ndarray  # (N,) bounded value-correction targets (value.py)
    sinr_x: np.ndarray      # (M, S) SINR features at measured positions
    sinr_level: np.ndarray  # (M,) measured levels
    outcome: np.ndarray     # (B, J)
    end_time: np.ndarray    # (B, J)
    initial_value: float    # mean V of the start states


def actual_reward(report, world: World, active: np.ndarray, levels: SinrLevels,
                  cfg: RewardConfig) -> tuple[np.ndarray, np.ndarray]:
    """The reward each flying UAV received in the step just taken, and whether it was terminal."""
    events = report.events
    reward = np.where(events == Outcome.SUCCESS, cfg.arrival,
                      np.where(events == Outcome.COLLISION, cfg.collision,
                               collision_reward(report.min_gap, cfg)))
    if world.step_index % world.check_every == 0:
        measured = ~np.isin(events, (Outcome.SUCCESS, Outcome.COLLISION))
        level = levels.quantise(10.0 ** (world.sinr_db / 10.0))
        reward = reward + np.where(measured, sinr_reward(level, cfg), 0.0)
    reward = reward + cfg.per_step
    terminal = np.isin(events, TERMINAL_EVENTS)
    return np.where(active, reward, 0.0), terminal


def lambda_returns(reward: np.ndarray, terminal: np.ndarray, flying_next: np.ndarray,
                   next_value: np.ndarray, discount: float, lam: float) -> np.ndarray:
    """TD(λ) targets over (T, ...) arrays; λ = 0 gives the paper's R_t + γ V(s_{t+1}).

    A flight that ends without a terminal event (the stuck limit) bootstraps from V(s_{t+1}).
    """
    target = np.zeros_like(reward)
    after = np.zeros_like(reward[0])
    for t in range(len(reward) - 1, -1, -1):
        blended = np.where(flying_next[t], (1.0 - lam) * next_value[t] + lam * after, next_value[t])
        target[t] = reward[t] + np.where(terminal[t], 0.0, discount * blended)
        after = target[t]
    return target


def fly(world: World, policy: RltcwPolicy, target_values: Callable[[np.ndarray], np.ndarray],
        td_lambda: float = 0.0) -> Rollout:
    """Fly one batched episode with ``policy``; bootstrap with ``target_values``.

    ``target_values`` maps feature rows to V (the trainer passes its target network).
    """
    levels, layout, cfg = policy.levels, policy.layout, policy.reward
    xs, rewards, terminals, actives, sinr_x, sinr_y = [], [], [], [], [], []

    def measure(obs: Observation, who: np.ndarray) -> None:
        sinr_x.append(sinr_features(obs.position[who], obs.gbs_position[who], layout))
        sinr_y.append(levels.quantise(10.0 ** (obs.sinr_db[who] / 10.0)))

    obs = world.observe()
    start_active = obs.active.copy()
    while True:
        active = obs.active.copy()
        xs.append(policy.state_features(obs))
        actives.append(active)
        measure(obs, active)
        if world.done:
            break
        report = world.step(policy.act(obs))
        reward, terminal = actual_reward(report, world, active, levels, cfg)
        rewards.append(reward)
        terminals.append(terminal)
        obs = world.observe()
        departed = active & ~obs.active & np.isin(report.events, (Outcome.DISCONNECTION, Outcome.STUCK))
        if departed.any():  # measured at their last instant, then gone
            measure(obs, departed)
    x = np.stack(xs)                      # (T+1, B, J, F)
    next_value = target_values(x[1:])     # (T, B, J)
    r, term, act = np.stack(rewards), np.stack(terminals), np.stack(actives)
    target = lambda_returns(r, term, act[1:], next_value, policy.discount, td_lambda)
    act = act[:-1]
    rows = x[:-1][act]
    floor = value_floor(cfg, world.scenario.timing.step_s)
    correction = bounded_correction(target[act], straight_line_value(rows, cfg, world.scenario.timing.step_s), floor)
    initial = float(policy.values(x[0][start_active]).mean()) if start_active.any() else 0.0
    return Rollout(rows.astype(np.float32), correction.astype(np.float32),
                   np.concatenate(sinr_x).astype(np.float32), np.concatenate(sinr_y),
                   world.outcome.copy(), world.end_time.copy(), initial)


def summary(outcome: np.ndarray, end_time: np.ndarray, straight_time: np.ndarray | None = None) -> dict:
    """SR, CR, DR, stuck (and AMT when straight-line times are given) of a batch of flights."""
    out = {"sr": float(np.mean(outcome == Outcome.SUCCESS)),
           "cr": float(np.mean(outcome == Outcome.COLLISION)),
           "dr": float(np.mean(outcome == Outcome.DISCONNECTION)),
           "stuck": float(np.mean(outcome == Outcome.STUCK))}
    if straight_time is not None:
        ok = outcome == Outcome.SUCCESS
        out["amt"] = float(np.mean((end_time - straight_time)[ok])) if ok.any() else float("nan")
    return out
