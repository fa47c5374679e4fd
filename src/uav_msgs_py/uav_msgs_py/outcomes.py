"""The one outcome vocabulary: a UAV is flying, or the terminal event that ended its flight; and
one row of the fleet's outcome table. Code works with ``Outcome`` members; the lower-case names
(``Outcome.label``) appear only where text leaves or enters: topics, records, reports."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class Outcome(IntEnum):
    """Codes used by the world, the trainer, the metrics and ``uav_interfaces/UavOutcome``."""

    FLYING = 0
    SUCCESS = 1
    COLLISION = 2
    DISCONNECTION = 3
    STUCK = 4

    @property
    def label(self) -> str:
        """The outcome's name as text carries it (``"success"``)."""
        return self.name.lower()

    @classmethod
    def from_label(cls, text: str) -> "Outcome":
        """The outcome a label names; ValueError for any other text."""
        try:
            return cls[text.upper()]
        except KeyError:
            raise ValueError(f"unknown outcome {text!r}; one of {', '.join(OUTCOME_NAMES)}") from None


OUTCOME_NAMES = tuple(o.label for o in Outcome)
"""Every outcome's label, indexed by code."""


@dataclass(frozen=True)
class OutcomeRow:
    """One UAV's line of the outcome table (``/world/outcomes``)."""

    uav: int
    outcome: Outcome
    end_time_s: float
    straight_time_s: float
