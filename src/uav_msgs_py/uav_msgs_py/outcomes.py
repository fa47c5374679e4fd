"""The one outcome vocabulary: a UAV is flying, or the terminal event that ended its flight."""

from __future__ import annotations

from enum import IntEnum


class Outcome(IntEnum):
    """Codes used by the world, the trainer, the metrics and (lower-cased names) the topics."""

    FLYING = 0
    SUCCESS = 1
    COLLISION = 2
    DISCONNECTION = 3
    STUCK = 4


OUTCOME_NAMES = tuple(o.name.lower() for o in Outcome)
"""Outcome strings on /world/outcomes, indexed by code."""
