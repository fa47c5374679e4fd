"""Outcomes of a flight the simulator does not fly (autopilots), judged by the world's rules (no rclpy).

``Referee`` keeps each UAV's odometry and measured SINR as it arrives and, once every flying UAV
has reported past the next step instant t_k = start + k Δt (or the report is ``late_s`` overdue),
hands the positions at t_k (interpolated between odometry samples, extrapolated with the last
velocity past the newest) and the SINR measured last before t_k to ``BatchedWorld.track``: the
same arrival, collision, connectivity-check and stuck rules as a simulated flight, on observed
motion instead of commanded.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from uav_msgs_py.scenario import Scenario
from uav_sim_world.cases import Case
from uav_sim_world.sim_session import flight_record
from uav_sim_world.world import BatchedWorld, StepReport

SAMPLES_KEPT = 64
"""Odometry samples kept per UAV (at one per step, 32 s)."""


class Track:
    """One UAV's odometry samples (stamp, position, velocity), read back at any instant."""

    def __init__(self):
        self.samples: deque[tuple[float, np.ndarray, np.ndarray]] = deque(maxlen=SAMPLES_KEPT)

    def add(self, stamp_s: float, position: np.ndarray, velocity: np.ndarray) -> None:
        """A sample; older than the newest (reordered, re-sent) ones are dropped."""
        if self.samples and stamp_s <= self.samples[-1][0]:
            return
        self.samples.append((stamp_s, np.array(position, float), np.array(velocity, float)))

    @property
    def newest_s(self) -> float:
        return self.samples[-1][0] if self.samples else -math.inf

    def at(self, t_s: float) -> np.ndarray:
        """Position at ``t_s``: linear between the samples around it, else from the nearest one
        moved with its velocity."""
        newer = [s for s in self.samples if s[0] >= t_s]
        older = [s for s in self.samples if s[0] <= t_s]
        if newer and older:
            (t0, p0, _), (t1, p1, _) = older[-1], newer[0]
            return p0 if t1 == t0 else p0 + (p1 - p0) * (t_s - t0) / (t1 - t0)
        t, p, v = older[-1] if older else newer[0]
        return p + v * (t_s - t)


class Referee:
    """Judges one flight of ``case`` from observed odometry and SINR (B = 1 episode)."""

    def __init__(self, scenario: Scenario, case: Case, disconnection_ends_flight: bool = True,
                 late_s: float = 1.0):
        self.scenario = scenario
        self.case = case
        self.world = BatchedWorld(scenario, [case], record=True,
                                  disconnection_ends_flight=disconnection_ends_flight)
        self.dt = self.world.dt
        self.late_s = late_s
        self.tracks = [Track() for _ in range(case.agents)]
        self.sinr = [deque(maxlen=SAMPLES_KEPT) for _ in range(case.agents)]  # (stamp, dB)
        self.start_s: float | None = None
        self.extrapolated = np.zeros(case.agents, dtype=np.int64)  # steps judged on a late report

    def add_odometry(self, j: int, stamp_s: float, position, velocity) -> None:
        self.tracks[j].add(stamp_s, position, velocity)

    def add_sinr(self, j: int, stamp_s: float, sinr_db: float) -> None:
        if not self.sinr[j] or stamp_s > self.sinr[j][-1][0]:
            self.sinr[j].append((stamp_s, sinr_db))

    def sinr_at(self, j: int, t_s: float) -> float:
        """The SINR measured last at or before ``t_s`` (NaN: none, which no check counts as lost)."""
        return next((db for stamp, db in reversed(self.sinr[j]) if stamp <= t_s + 1e-9), math.nan)

    def begin(self, start_s: float) -> None:
        """Step 0 is now: the world's starts become the UAVs' positions at ``start_s``."""
        self.start_s = start_s
        self.world.position[0] = [track.at(start_s) for track in self.tracks]
        self.world.start = self.world.position.copy()
        if self.world.trajectory is not None:
            self.world.trajectory = [self.world.position.copy()]

    @property
    def next_s(self) -> float:
        return self.start_s + (self.world.step_index + 1) * self.dt

    def due(self, now_s: float) -> bool:
        """Whether the next step can be judged: every flying UAV reported past it, or it is late."""
        if self.start_s is None or self.world.done:
            return False
        t = self.next_s
        flying = np.flatnonzero(self.world.active[0])
        return all(self.tracks[j].newest_s >= t for j in flying) or now_s >= t + self.late_s

    def judge(self) -> StepReport:
        """One step of observed motion through the world's rules."""
        t = self.next_s
        self.extrapolated += self.world.active[0] & np.array([tr.newest_s < t for tr in self.tracks])
        position = np.array([track.at(t) for track in self.tracks])
        sinr = np.array([self.sinr_at(j, t) for j in range(self.case.agents)])
        return self.world.track(position[None], sinr[None])

    def record(self) -> dict:
        """The run record (the simulator's format, so uav-launch's table reads it alike)."""
        zeros = np.zeros(self.case.agents, dtype=np.int64)
        return {**flight_record(self.scenario, self.case, self.world, held=zeros, commanded=zeros),
                "extrapolated_steps": self.extrapolated.tolist()}
