"""One simulated flight driven by commands from outside: the core of ``sim_world_node`` (no rclpy).

The session wraps ``BatchedWorld`` with one episode (B = 1) of J UAVs and keeps, per UAV, the
latest velocity command it received with its stamp. A step uses each flying UAV's latest command
if it is no older than ``cmd_timeout_s`` on the sim clock (and not from the future), otherwise the
UAV holds (zero velocity). ``has_command_for_now`` tells the lockstep driver when every flying UAV
has answered the current step. ``record()`` is the run record that ``uav-launch`` reports from
and the demo plots (see ``run_record``).
"""

from __future__ import annotations

import numpy as np

from uav_msgs_py.scenario import Scenario
from uav_sim_world.cases import Case
from uav_sim_world.world import BatchedWorld, Outcome, StepReport

STAMP_TOLERANCE_S = 1e-6


class SimSession:
    """A single episode stepped with externally supplied world-frame velocity commands."""

    def __init__(self, scenario: Scenario, case: Case, cmd_timeout_s: float = 0.5,
                 disconnection_ends_flight: bool = True):
        self.scenario = scenario
        self.case = case
        self.cmd_timeout_s = cmd_timeout_s
        self.world = BatchedWorld(scenario, [case], record=True,
                                  disconnection_ends_flight=disconnection_ends_flight)
        self.agents = case.agents
        self.cmd = np.zeros((self.agents, 2))
        self.cmd_stamp = np.full(self.agents, -np.inf)
        self.yaw_rate = np.zeros(self.agents)
        self.held = np.zeros(self.agents, dtype=np.int64)      # steps flown on a hold (no fresh command)
        self.commanded = np.zeros(self.agents, dtype=np.int64)  # steps flown on a fresh command

    # --- state -------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return self.world.time_s

    @property
    def step_index(self) -> int:
        return self.world.step_index

    @property
    def done(self) -> bool:
        return self.world.done

    def active(self) -> list[int]:
        return [int(j) for j in np.flatnonzero(self.world.active[0])]

    def position(self, j: int) -> np.ndarray:
        return self.world.position[0, j]

    def velocity(self, j: int) -> np.ndarray:
        return self.world.velocity[0, j]

    def heading(self, j: int) -> float:
        return float(self.world.heading[0, j])

    def outcome(self, j: int) -> Outcome:
        return Outcome(int(self.world.outcome[0, j]))

    # --- commands ----------------------------------------------------------------------------
    def submit(self, j: int, stamp_s: float, velocity: np.ndarray) -> str | None:
        """Store UAV j's command; returns why it was refused (None if kept).

        Refused: from the future (stamp after the sim clock), or older than the one held.
        """
        if stamp_s > self.time_s + STAMP_TOLERANCE_S:
            return f"stamp {stamp_s:.3f} s is ahead of the sim clock {self.time_s:.3f} s"
        if stamp_s < self.cmd_stamp[j]:
            return f"stamp {stamp_s:.3f} s is older than the command held ({self.cmd_stamp[j]:.3f} s)"
        self.cmd[j] = velocity
        self.cmd_stamp[j] = stamp_s
        return None

    def has_command_for_now(self, j: int) -> bool:
        return self.cmd_stamp[j] >= self.time_s - STAMP_TOLERANCE_S

    def missing(self) -> list[int]:
        """Flying UAVs without a command stamped at the current step."""
        return [j for j in self.active() if not self.has_command_for_now(j)]

    def fresh(self) -> np.ndarray:
        """(J,) whether each UAV's latest command is within ``cmd_timeout_s`` of the sim clock."""
        return self.time_s - self.cmd_stamp <= self.cmd_timeout_s + STAMP_TOLERANCE_S

    # --- stepping ----------------------------------------------------------------------------
    def step(self) -> StepReport:
        """Advance one Δt with the fresh commands (holds elsewhere)."""
        active = self.world.active[0].copy()
        fresh = self.fresh()
        command = np.where(fresh[:, None], self.cmd, 0.0)
        self.held += active & ~fresh
        self.commanded += active & fresh
        before = self.world.heading[0].copy()
        report = self.world.step(command[None])
        turned = (self.world.heading[0] - before + np.pi) % (2 * np.pi) - np.pi
        self.yaw_rate = np.where(self.world.active[0], turned / self.world.dt, 0.0)
        return report

    def record(self) -> dict:
        """Everything a run report, a plot or a parity check needs (JSON-serialisable)."""
        return flight_record(self.scenario, self.case, self.world, self.held, self.commanded)


def flight_record(scenario: Scenario, case: Case, world: BatchedWorld, held: np.ndarray,
                  commanded: np.ndarray) -> dict:
    """The run record of a one-episode world (the simulator's and the referee's alike)."""
    w = world
    return {
        "scenario": scenario.name,
        "scenario_source": scenario.source,
        "seed": int(case.seed),
        "case": case.kind,
        "uavs": case.agents,
        "step_s": w.dt,
        "steps": w.step_index,
        "starts": case.starts.tolist(),
        "goals": case.goals.tolist(),
        "positions": np.stack(w.trajectory)[:, 0].tolist(),
        "outcomes": [Outcome(int(o)).label for o in w.outcome[0]],
        "end_time_s": w.end_time[0].tolist(),
        "straight_time_s": w.straight_time[0].tolist(),
        "min_separation_m": w.min_separation[0].tolist(),
        "disconnected_checks": w.disconnected_checks[0].tolist(),
        "held_steps": np.asarray(held).tolist(),
        "commanded_steps": np.asarray(commanded).tolist(),
    }
