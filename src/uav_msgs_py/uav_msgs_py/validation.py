"""Input checks and throttled reporting shared by the nodes (pure: no rclpy).

Every node treats a message it cannot trust the same way: it is dropped, the reason is logged
at most once per ``period_s`` per kind of problem (with a count of what was suppressed), and the
UAV it concerns is held safe. ``BadMessage`` carries the reason.
"""

from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np


class BadMessage(ValueError):
    """A message that must be ignored; ``str(exc)`` says why (one line, for the log)."""


def require_finite(what: str, *values) -> None:
    """Raise BadMessage if any value (scalars or arrays) is NaN or infinite."""
    for v in values:
        if not np.all(np.isfinite(np.asarray(v, dtype=float))):
            raise BadMessage(f"{what}: non-finite value {v!r}")


MAX_COORDINATE_M = 1e6
"""Positions (m, map) farther than this from the origin are refused: 1,000 km is no flight here,
and a huge finite value is as untrustworthy as an infinite one."""
MAX_SPEED_MPS = 1e3
"""Velocities (m/s) beyond this are refused."""
MAX_SINR_DB = 1e3
"""SINR readings beyond +-1,000 dB are refused."""


def require_bounded(what: str, limit: float, *values: float) -> None:
    """Raise BadMessage unless every scalar is finite and within +-``limit``."""
    if not all(abs(v) <= limit for v in values):  # NaN compares false: refused too
        raise BadMessage(f"{what}: value out of range (|v| <= {limit:g}) or not finite in {values!r}")


MAX_FUTURE_S = 1.0
"""Default of every node's ``max_future``: stamps further ahead of its clock are refused."""
MAX_AGE_S = 2.0
"""Default of every node's ``max_age``: stamps longer ago than this (its clock) are refused."""


def check_stamp(stamp_s: float, now_s: float, max_future_s: float, max_age_s: float,
                what: str = "stamp") -> None:
    """Raise BadMessage for a negative stamp, or one more than ``max_future_s`` ahead of, or
    ``max_age_s`` behind, now.

    ``now_s`` is the receiving node's clock (sim time when ``use_sim_time`` is set).
    """
    if not math.isfinite(stamp_s):
        raise BadMessage(f"{what}: non-finite stamp")
    if stamp_s < 0:  # ROS time starts at 0; sim steps are round(stamp / dt) >= 0
        raise BadMessage(f"{what}: negative stamp {stamp_s:.3f} s")
    if stamp_s > now_s + max_future_s:
        raise BadMessage(f"{what}: stamp {stamp_s:.3f} s is {stamp_s - now_s:.3f} s in the future")
    if stamp_s < now_s - max_age_s:
        raise BadMessage(f"{what}: stamp {stamp_s:.3f} s is {now_s - stamp_s:.3f} s old")


class Throttle:
    """Report each kind of problem at most once per ``period_s`` (monotonic wall time).

    ``report(key, text)`` calls ``sink(text)`` for the first occurrence of ``key`` and then once
    per period, appending how many were suppressed in between. Returns whether it reported.
    """

    def __init__(self, sink: Callable[[str], None], period_s: float = 5.0,
                 clock: Callable[[], float] = time.monotonic):
        self.sink, self.period_s, self.clock = sink, period_s, clock
        self._last: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}
        self.counts: dict[str, int] = {}

    def report(self, key: str, text: str) -> bool:
        self.counts[key] = self.counts.get(key, 0) + 1
        now = self.clock()
        last = self._last.get(key)
        if last is not None and now - last < self.period_s:
            self._suppressed[key] = self._suppressed.get(key, 0) + 1
            return False
        hidden = self._suppressed.pop(key, 0)
        self._last[key] = now
        self.sink(text + (f" ({hidden} more suppressed)" if hidden else ""))
        return True

    def summary(self) -> str:
        """Every key's count of reports, logged or suppressed (``key n, key n``, sorted by key)."""
        return ", ".join(f"{key} {n}" for key, n in sorted(self.counts.items()))
