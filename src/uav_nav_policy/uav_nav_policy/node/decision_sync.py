"""When a UAV decides (pure): the stamp a decision is pending for, what it still waits for, and
the last answer, so a policy node only relays messages and timers to it.

Each new own odometry stamp starts a pending decision that waits for the peers that could be in
sensing range and the SINR stream (``waiting_for``, from the FleetView). It is ready once all of
them have reported for that stamp, or when the node's deadline fires; a repeated stamp (the
lockstep simulator re-sending) is answered with the same command again.
"""

from __future__ import annotations

from enum import Enum
from typing import Callable, Hashable

STAMP_EPS = 1e-9


class OwnStamp(Enum):
    """What a new own odometry stamp means for the decisions."""

    NEW = "new"                  # a decision starts for it
    CLOCK_BACK = "clock back"    # far older than the last answer: the clock restarted (a new run)
    REPEAT = "repeat"            # the stamp just answered: send the same command again
    STALE = "stale"              # older than the last answer, or not newer than the pending one


class Next(Enum):
    """What the pending decision needs now."""

    NOTHING = "nothing"          # no decision pending
    GOAL = "goal"                # no goal known yet: hold on
    WAIT = "wait"                # data still missing: the deadline runs
    DECIDE = "decide"            # everything is in


class DecisionSync:
    """The pending decision and the last answer of one UAV.

    ``waiting_for(stamp)`` names what a decision for ``stamp`` waits for (peer indices and
    ``"sinr"``); ``arm()`` starts the node's deadline timer if it is not running and
    ``disarm()`` stops it: called as a decision starts waiting and as none is pending any more.
    """

    def __init__(self, waiting_for: Callable[[float], set], arm: Callable[[], None],
                 disarm: Callable[[], None]):
        self.waiting_for, self.arm, self.disarm = waiting_for, arm, disarm
        self.pending: float | None = None        # own stamp a decision is being prepared for
        self.pending_wall = 0.0                  # when the pending stamp's own odometry arrived
        self.waiting: set[Hashable] = set()      # what the pending decision still waits for
        self.last: tuple[float, bytes] | None = None  # last answer (stamp, serialized command)

    def classify(self, stamp_s: float, now_s: float, max_age_s: float) -> OwnStamp:
        """What an own odometry stamp means, given the node clock ``now_s``."""
        if self.last is not None:
            last_t = self.last[0]
            if stamp_s < last_t - STAMP_EPS:
                return OwnStamp.CLOCK_BACK if now_s < last_t - max_age_s else OwnStamp.STALE
            if stamp_s <= last_t + STAMP_EPS:
                return OwnStamp.REPEAT
        if self.pending is not None and stamp_s <= self.pending + STAMP_EPS:
            return OwnStamp.STALE
        return OwnStamp.NEW

    def begin(self, stamp_s: float, wall_s: float) -> None:
        """A decision for ``stamp_s`` starts (its own odometry arrived at ``wall_s``)."""
        self.pending, self.pending_wall = stamp_s, wall_s
        self.waiting = self.waiting_for(stamp_s)

    def heard(self, source: Hashable, stamp_s: float) -> bool:
        """``source`` reported for ``stamp_s``; whether that may complete the pending decision."""
        if self.pending is None or source not in self.waiting or stamp_s < self.pending - STAMP_EPS:
            return False
        self.waiting.discard(source)
        return True

    def refresh(self) -> bool:
        """The fleet changed (UAVs departed): stop waiting for what no longer counts; whether a
        decision is pending."""
        if self.pending is None:
            return False
        self.waiting &= self.waiting_for(self.pending)
        return True

    def missing(self) -> set:
        """What the pending decision still lacks and still counts (asked at its deadline)."""
        return set() if self.pending is None else self.waiting_for(self.pending) & self.waiting

    def next(self, has_goal: bool) -> Next:
        """What the pending decision needs; arms the deadline while it waits."""
        if self.pending is None:
            return Next.NOTHING
        if not has_goal:
            return Next.GOAL
        if self.waiting:
            self.arm()
            return Next.WAIT
        return Next.DECIDE

    def take(self) -> tuple[float, float]:
        """The pending decision taken to be decided now: (its stamp, when its odometry came)."""
        stamp_s = self.pending
        if stamp_s is None:
            raise RuntimeError("no decision is pending")
        self.drop()
        return stamp_s, self.pending_wall

    def answered(self, stamp_s: float, command: bytes) -> None:
        """The command sent for ``stamp_s`` (sent again if the stamp repeats)."""
        self.last = (stamp_s, command)

    def owes(self, stamp_s: float) -> bool:
        """Whether ``stamp_s`` has not been answered yet."""
        return self.last is None or self.last[0] < stamp_s - STAMP_EPS

    def drop(self) -> None:
        """No decision is pending any more (taken, the own UAV finished, its odometry lost)."""
        self.pending, self.waiting = None, set()
        self.disarm()

    def reset(self) -> None:
        """A new mission or a restarted clock: nothing pending, nothing answered."""
        self.drop()
        self.last = None
