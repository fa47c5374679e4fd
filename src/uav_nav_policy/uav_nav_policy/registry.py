"""Policies by name, as ``uav-eval --policy`` and the nodes select them."""

from __future__ import annotations

from typing import Callable

from uav_nav_policy.baselines import OrcaPolicy, StraightPolicy
from uav_nav_policy.policy import Policy

_FACTORIES: dict[str, Callable[..., Policy]] = {
    "straight": lambda **_: StraightPolicy(),
    "orca": lambda **_: OrcaPolicy(),
}


def policy_names() -> list[str]:
    return sorted(_FACTORIES)


def register(name: str, factory: Callable[..., Policy]) -> None:
    """Make a policy selectable by name; factories accept keyword options they may ignore."""
    _FACTORIES[name] = factory


def make_policy(name: str, **options) -> Policy:
    """Build a policy by name; unknown names list the known ones."""
    try:
        factory = _FACTORIES[name]
    except KeyError:
        raise ValueError(f"unknown policy {name!r}; choose from {', '.join(policy_names())}") from None
    return factory(**options)
