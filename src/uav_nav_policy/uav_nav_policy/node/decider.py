"""The decision a policy node runs: one policy for one UAV, with a clear fallback (no rclpy).

``build_node_policy`` makes a registry policy in the form a single UAV can run from its own
(1, 1) observation: ``orca`` becomes ``PerUavOrcaPolicy`` (the registry's ``JointOrcaPolicy`` needs
every UAV of the episode in one simulator) and learned policies use the per-neighbour filterpy
velocity filter (``filter_backend = 'filterpy'``: filterpy's equations per track, computed
without importing filterpy; the same filter as the batched one).

``Decider`` builds the requested variant; if it is unavailable (unknown name, missing or
incompatible model file) it reports the reason and falls back to ``fallback`` (default ``orca``),
or holds (zero velocity) if that fails too or no fallback is given.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from uav_msgs_py.observation import Observation
from uav_msgs_py.scenario import Scenario
from uav_nav_policy.policies.orca_local import PerUavOrcaPolicy
from uav_nav_policy.policies.policy import Policy
from uav_nav_policy.policies.registry import SHIPPED_MODELS, STRAIGHT_VALUE_BASELINES, make_policy, policy_names

PER_UAV_FORMS: dict[str, Callable[[], Policy]] = {"orca": PerUavOrcaPolicy}
HOLD = "hold"
LEARNED = frozenset(SHIPPED_MODELS) | frozenset(STRAIGHT_VALUE_BASELINES)
"""Variants that run networks (the straight-line-value baselines run the SINR network)."""


def node_variants() -> list[str]:
    """Variants a policy node accepts (the registry's names)."""
    return sorted(set(policy_names()) | set(PER_UAV_FORMS))


def build_node_policy(variant: str, model: str | None = None, fleet_size: int = 2,
                      inference: str = "numpy", trainable: bool = False) -> Policy:
    """The policy ``variant`` for one UAV of a fleet of ``fleet_size``; raises if unavailable.

    ``fleet_size`` only picks the shipped weights (as ``uav-eval --agents`` does); the policy
    itself always runs on one UAV's observation. ``inference`` is the backend a learned
    variant runs its networks with (``inference.INFERENCE``); the others have none.
    ``trainable`` (online SINR learning) loads the torch networks instead of their numpy form.
    """
    if variant in PER_UAV_FORMS:
        return PER_UAV_FORMS[variant]()
    options = {"inference": inference, "trainable": trainable} if variant in LEARNED else {}
    return make_policy(variant, model=model or None, agents=fleet_size, filter_backend="filterpy",
                       **options)


class Decider:
    """Runs one UAV's policy on its (1, 1) observations and returns world velocities (2,)."""

    def __init__(self, variant: str, model: str | None, scenario: Scenario, fallback: str = "orca",
                 report: Callable[[str], None] = print, fleet_size: int = 2, inference: str = "numpy",
                 trainable: bool = False):
        self.scenario = scenario
        self.requested = variant
        self.error: str | None = None
        self.policy: Policy | None = None
        self.variant = HOLD
        self.built: tuple = (HOLD,)  # what the policy was built from (equal: the same decision)
        try:
            self.policy = build_node_policy(variant, model, fleet_size, inference, trainable)
            self.variant = variant
            self.built = (variant, model, fleet_size, inference)
        except Exception as exc:  # noqa: BLE001 - any failure to load means: fall back, loudly
            self.error = f"{type(exc).__name__}: {exc}"
            target = fallback if fallback and fallback != HOLD else None
            report(f"policy variant {variant!r} is unavailable ({self.error}); "
                   + (f"falling back to {target!r}" if target else "holding the UAV (zero velocity)"))
            if target:
                try:
                    self.policy, self.variant = build_node_policy(target, None, fleet_size), target
                    self.built = (target, None, fleet_size)
                except Exception as exc2:  # noqa: BLE001
                    report(f"fallback variant {target!r} is unavailable too ({exc2}); holding the UAV")
        self.reset()

    def reset(self) -> None:
        if self.policy is not None:
            self.policy.reset(self.scenario, 1, 1)

    def prepare(self, goal: np.ndarray) -> None:
        """Let the policy precompute what a destination needs (a route field) as the goal arrives."""
        prepare = getattr(self.policy, "prepare", None)
        if prepare is not None:
            prepare(goal)

    def act(self, obs: Observation) -> np.ndarray:
        if self.policy is None:
            return np.zeros(2)
        return self.checked(np.asarray(self.policy.act(obs), dtype=float)[0, 0])

    def checked(self, command: np.ndarray) -> np.ndarray:
        """The command (2,) if finite; raises otherwise."""
        if not np.all(np.isfinite(command)):
            raise FloatingPointError(f"policy {self.variant!r} returned {command!r}")
        return command
