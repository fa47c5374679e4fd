"""When the simulator node steps, and how fast the fleet answers (pure; wall times passed in).

``Stepper``: before the flight, the wait for the fleet (every UAV's commander and the odometry's
subscribers present, then ``startup_settle_s`` more so latched goals arrive, or the start-up
timeout); in lockstep, a step once every flying UAV has answered, or when the step is overdue,
with the odometry re-sent while it waits. ``CommandLatency``: per UAV, the wall time from a step's
odometry to the first command answering it, and how many came back within one step period (the
run record's ``latency_s``, ``on_time_cycles`` and ``cycles``, which ``bench_ros.py`` reports).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np


class Startup(Enum):
    WAIT = "wait"
    READY = "ready"              # the fleet is ready and has settled: start
    TIMED_OUT = "timed out"      # not every UAV has a policy: start anyway


class Lockstep(Enum):
    WAIT = "wait"
    STEP = "step"                # every flying UAV answered
    OVERDUE = "overdue"          # the step waited ``lockstep_timeout_s``: step anyway
    RESEND = "resend"            # re-send the step's odometry (best effort may have dropped it)


@dataclass
class Stepper:
    """The simulator node's start-up wait and lockstep timing."""

    startup_settle_s: float
    startup_timeout_s: float
    lockstep_timeout_s: float
    resend_period_s: float
    waiting_since: float
    ready_since: float | None = None
    started: float | None = None
    step_sent: float = 0.0       # when the current step's odometry went out
    last_send: float = 0.0       # when odometry last went out (a step or a re-send)

    def before_start(self, now: float, fleet_ready: bool) -> Startup:
        """Whether the flight may start at ``now``."""
        if fleet_ready:
            self.ready_since = now if self.ready_since is None else self.ready_since
            return Startup.READY if now - self.ready_since >= self.startup_settle_s else Startup.WAIT
        self.ready_since = None
        return Startup.TIMED_OUT if now - self.waiting_since > self.startup_timeout_s else Startup.WAIT

    def lockstep(self, now: float, missing: bool) -> Lockstep:
        """What a lockstep tick does, with flying UAVs still ``missing`` an answer or not."""
        if not missing:
            return Lockstep.STEP
        if now - self.step_sent > self.lockstep_timeout_s:
            return Lockstep.OVERDUE
        if now - self.last_send >= self.resend_period_s:
            return Lockstep.RESEND
        return Lockstep.WAIT


class CommandLatency:
    """How long each UAV's command for a step takes to come back after the step's odometry."""

    KEPT_STEPS = 4
    """Answers to steps older than this many are too late to count."""

    def __init__(self, uavs: int, period_s: float):
        self.period_s = period_s
        self.sent_wall: dict[int, float] = {}
        self.latency_s: list[list[float]] = [[] for _ in range(uavs)]
        self.on_time = np.zeros(uavs, dtype=np.int64)
        self.cycles = np.zeros(uavs, dtype=np.int64)
        self.answered_step = np.full(uavs, -1, dtype=np.int64)  # last step each UAV answered
        self.awaiting: set[int] = set()  # flying UAVs yet to answer the step sent last

    def sent(self, step: int, wall_s: float, active: list[int]) -> None:
        """Step ``step``'s odometry went out at ``wall_s`` to the ``active`` UAVs."""
        self.cycles[active] += 1  # a control cycle per odometry sent (answered or not when the run ends)
        self.awaiting = set(active)
        self.sent_wall[step] = wall_s
        self.sent_wall.pop(step - self.KEPT_STEPS, None)

    def answered(self, j: int, step: int, wall_s: float, current_step: int) -> bool:
        """UAV j's command for ``step`` came at ``wall_s``; whether it was the last the current
        step waited for (the fleet is idle until the next step)."""
        if step not in self.sent_wall or self.answered_step[j] >= step:
            return False
        self.answered_step[j] = step
        delay = wall_s - self.sent_wall[step]
        self.latency_s[j].append(delay)
        self.on_time[j] += delay <= self.period_s
        if step != current_step or j not in self.awaiting:
            return False
        self.awaiting.discard(j)
        return not self.awaiting

    def new_case(self) -> None:
        """Loop mode: the next case's steps count from 0 again (the statistics go on)."""
        self.sent_wall.clear()
        self.answered_step[:] = -1

    def as_record(self) -> dict:
        return {"latency_s": self.latency_s, "on_time_cycles": self.on_time.tolist(),
                "cycles": self.cycles.tolist()}
