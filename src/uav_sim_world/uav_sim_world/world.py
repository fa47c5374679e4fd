"""The batched world: B episodes x J UAVs advanced together with numpy.

This is the engine of evaluation and training, and the ROS simulator node wraps the same
``step``. Each step: clip commands to the kinematic limits, detect collisions and arrivals
continuously inside the step, move, measure every UAV's SINR (N_m faded draws), check
connectivity at the check instants (t divisible by n_t) and the stuck limit. A UAV leaves the
world at its first terminal event: it is no longer moved, observed or measured.

A scenario with a velocity time constant τ (``uav.velocity_time_constant_s``) flies vehicles
whose velocity follows the clipped command as a first-order loop: a step moves a UAV by its mean
velocity (contacts along that chord) and leaves it at the loop's final velocity, which its
odometry reports. τ = 0 is the paper's kinematics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_msgs_py.geometry import first_contact_time, min_distance_in_step, velocity_response
from uav_msgs_py.outcomes import Outcome, OutcomeRow
from uav_msgs_py.observation import Observation, build_observation
from uav_msgs_py.scenario import Scenario
from uav_cellular_model.radio import RadioModel, to_db
from uav_sim_world.cases import Case
from uav_sim_world.kinematics import apply_limits

__all__ = ["BatchedWorld", "Outcome", "StepReport"]


@dataclass
class StepReport:
    """What happened in one step: executed velocities and each UAV's new terminal events."""

    velocity: np.ndarray   # (B, J, 2) executed (after limits; the step's mean under a lag); zero when not flying
    events: np.ndarray     # (B, J) Outcome reached in this step, FLYING if none
    min_gap: np.ndarray    # (B, J) smallest distance minus r_i + r_j to any UAV or obstacle in the step


class BatchedWorld:
    """B episodes sharing one scenario, each with its own case; J UAVs per episode."""

    def __init__(self, scenario: Scenario, cases: list[Case], record: bool = False,
                 disconnection_ends_flight: bool = True):
        if not cases:
            raise ValueError("need at least one case")
        agents = {c.agents for c in cases}
        if len(agents) != 1:
            raise ValueError(f"all cases of a batch need the same number of UAVs, got {sorted(agents)}")
        self.scenario = scenario
        self.cases = cases
        self.disconnection_ends_flight = disconnection_ends_flight
        self.disconnected_checks = np.zeros((len(cases), cases[0].agents), dtype=np.int64)
        self.radio = RadioModel(scenario)
        uav, timing = scenario.uav, scenario.timing
        self.dt = timing.step_s
        self.tau = uav.velocity_time_constant_s
        self.max_turn = np.radians(uav.max_turn_rate_dps) * self.dt
        self.check_every = timing.check_every
        b, j = len(cases), agents.pop()
        self.shape = (b, j)
        self.fading = self.radio.fading([c.seed for c in cases], j)
        self.position = np.stack([c.starts for c in cases]).astype(float)
        self.goal = np.stack([c.goals for c in cases]).astype(float)
        self.start = self.position.copy()
        self.velocity = np.zeros((b, j, 2))
        to_goal = self.goal - self.position
        self.heading = np.arctan2(to_goal[..., 1], to_goal[..., 0])
        self.radius = np.full((b, j), uav.radius_m)
        self.max_speed = np.full((b, j), uav.max_speed_mps)
        distance = np.hypot(to_goal[..., 0], to_goal[..., 1])
        self.straight_time = np.maximum(distance - self.radius, 0.0) / self.max_speed
        self.time_limit = timing.stuck_factor * distance / self.max_speed
        self.outcome = np.full((b, j), Outcome.FLYING, dtype=np.int8)
        self.end_time = np.full((b, j), np.nan)
        self.min_separation = np.full((b, j), np.inf)  # smallest centre distance to another UAV
        self.step_index = 0
        everyone = np.ones((b, j), dtype=bool)
        self.sinr_db = to_db(self.radio.measure_episodes(self.position, self.fading, 0, everyone)[0]
                             ).reshape(b, j)
        self.serving = np.zeros((b, j), dtype=np.int64)
        self.trajectory = [self.position.copy()] if record else None
        self._ids = np.broadcast_to(np.arange(j), (b, j))
        self._pair = np.triu_indices(j, 1)           # each unordered pair of UAVs once
        pair_index = np.zeros((j, j), dtype=np.int64)
        pair_index[self._pair] = pair_index.T[self._pair] = np.arange(len(self._pair[0]))
        self._pairs_of = pair_index[~np.eye(j, dtype=bool)].reshape(j, j - 1)  # UAV i's pairs
        obst = scenario.obstacles
        self._obst_xy = obst[:, :2]
        self._obst_r = obst[:, 2]

    @property
    def active(self) -> np.ndarray:
        return self.outcome == Outcome.FLYING

    def outcome_rows(self, episode: int = 0) -> list[OutcomeRow]:
        """Episode ``episode``'s outcome table (``/world/outcomes``), one row per UAV."""
        return [OutcomeRow(j, Outcome(int(self.outcome[episode, j])), float(self.end_time[episode, j]),
                           float(self.straight_time[episode, j])) for j in range(self.outcome.shape[1])]

    @property
    def done(self) -> bool:
        return not self.active.any()

    @property
    def time_s(self) -> float:
        return self.step_index * self.dt

    def observe(self) -> Observation:
        """Each UAV's own observation: itself, J_n nearest observable neighbours, K_n nearest GBSs."""
        b, j = self.shape
        uav, radio = self.scenario.uav, self.scenario.radio
        return build_observation(
            self.step_index, self.time_s, self.position.copy(), self.velocity.copy(),
            self.heading.copy(), self.goal, self.radius, self.max_speed, self.active,
            self.position[:, None], self.velocity[:, None], self.radius[:, None], self._ids[:, None],
            self.active[:, None, :] & ~np.eye(j, dtype=bool)[None], self.scenario.obstacles,
            self.scenario.active_gbs_xy, uav.observed_neighbours, uav.sensing_range_m,
            radio.observed_gbs, self.sinr_db.copy())

    def step(self, command: np.ndarray) -> StepReport:
        """Advance every episode by one Δt under world-frame velocity commands (B, J, 2)."""
        active = self.active
        velocity, heading = apply_limits(np.asarray(command, dtype=float), self.heading,
                                         self.max_speed, self.max_turn)
        setpoint = np.where(active[..., None], velocity, 0.0)
        self.heading = np.where(active, heading, self.heading)
        mean, final = velocity_response(self.velocity, setpoint, self.tau, self.dt)
        return self._advance(mean, measured_sinr_db=None, final_velocity=final)

    def track(self, position: np.ndarray, sinr_db: np.ndarray) -> StepReport:
        """Judge one Δt of motion observed from outside (B, J, 2 positions at the step's end, and
        the SINR measured there; NaN: none) by the rules of ``step``: no limits applied, the
        displacement is the velocity, the measurement replaces the world's own draw."""
        active = self.active
        velocity = np.where(active[..., None], (np.asarray(position, float) - self.position) / self.dt, 0.0)
        moving = active & (np.hypot(velocity[..., 0], velocity[..., 1]) > 1e-9)
        self.heading = np.where(moving, np.arctan2(velocity[..., 1], velocity[..., 0]), self.heading)
        return self._advance(velocity, measured_sinr_db=np.asarray(sinr_db, dtype=float))

    def _advance(self, velocity: np.ndarray, measured_sinr_db: np.ndarray | None,
                 final_velocity: np.ndarray | None = None) -> StepReport:
        """The step's rules on executed (mean) velocities: arrivals and contacts inside the step,
        the move, the SINR (drawn, or ``measured_sinr_db``), connectivity checks, the stuck limit;
        ``final_velocity`` is each UAV's velocity at the step's end (default: ``velocity``)."""
        active = self.active
        t0 = self.time_s
        arrival = first_contact_time(self.position - self.goal, velocity, self.radius, self.dt)
        arrival = np.where(active, arrival, np.inf)
        hit_time, gap = self._contacts(velocity, active, arrival)
        events = np.full(self.shape, Outcome.FLYING, dtype=np.int8)
        succeeded = active & (arrival <= hit_time) & np.isfinite(arrival)
        collided = active & ~succeeded & np.isfinite(hit_time)
        events[succeeded] = Outcome.SUCCESS
        events[collided] = Outcome.COLLISION
        event_time = np.where(succeeded, arrival, np.where(collided, hit_time, self.dt))
        self.position = self.position + velocity * event_time[..., None]
        self.velocity = velocity if final_velocity is None else final_velocity
        self.end_time = np.where(succeeded | collided, t0 + event_time, self.end_time)
        self.step_index += 1
        still = active & (events == Outcome.FLYING)
        self.sinr_db, self.serving = self.sinr_db.copy(), self.serving.copy()
        if measured_sinr_db is None:
            sinr, serving = self.radio.measure_episodes(self.position, self.fading, self.step_index, still)
            self.sinr_db[still] = to_db(sinr)
            self.serving[still] = serving
        else:
            self.sinr_db[still] = measured_sinr_db[still]
        if self.step_index % self.check_every == 0:
            lost = still & (self.sinr_db < self.scenario.radio.sinr_threshold_db)
            self.disconnected_checks += lost
            if self.disconnection_ends_flight:
                events[lost] = Outcome.DISCONNECTION
                still &= ~lost
        stuck = still & (self.time_s >= self.time_limit - 1e-9)
        events[stuck] = Outcome.STUCK
        timed = (events == Outcome.DISCONNECTION) | (events == Outcome.STUCK)
        self.end_time = np.where(timed, self.time_s, self.end_time)
        self.outcome = np.where(events != Outcome.FLYING, events, self.outcome).astype(np.int8)
        self.velocity = np.where(self.active[..., None], self.velocity, 0.0)
        if self.trajectory is not None:
            self.trajectory.append(self.position.copy())
        return StepReport(velocity, events, gap)

    def _contacts(self, velocity: np.ndarray, active: np.ndarray,
                  arrival: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Earliest contact time of each UAV with another UAV or an obstacle inside the step.

        A contact counts only if it happens before either UAV of the pair arrives. Also returns
        each UAV's smallest gap (centre distance minus the sum of radii) over the step, and
        updates the smallest centre distance to another UAV seen so far.
        """
        one, two = self._pair
        rel_p = self.position[:, one] - self.position[:, two]
        rel_v = velocity[:, one] - velocity[:, two]
        reach = self.radius[:, one] + self.radius[:, two]
        pair = active[:, one] & active[:, two]
        touch = first_contact_time(rel_p, rel_v, reach, self.dt)
        touch = np.where(pair & (touch < np.minimum(arrival[:, one], arrival[:, two])), touch, np.inf)
        closest = np.where(pair, min_distance_in_step(rel_p, rel_v, self.dt), np.inf)
        hit = touch[:, self._pairs_of].min(axis=2, initial=np.inf)
        self.min_separation = np.minimum(self.min_separation,
                                         closest[:, self._pairs_of].min(axis=2, initial=np.inf))
        gap = (closest - reach)[:, self._pairs_of].min(axis=2, initial=np.inf)
        if len(self._obst_r):
            rel_o = self.position[:, :, None] - self._obst_xy
            vel_o = np.broadcast_to(velocity[:, :, None], rel_o.shape)
            reach_o = self.radius[:, :, None] + self._obst_r
            touch_o = first_contact_time(rel_o, vel_o, reach_o, self.dt)
            touch_o = np.where(active[..., None] & (touch_o < arrival[..., None]), touch_o, np.inf)
            hit = np.minimum(hit, touch_o.min(axis=2))
            gap_o = np.where(active[..., None], min_distance_in_step(rel_o, vel_o, self.dt) - reach_o,
                             np.inf)
            gap = np.minimum(gap, gap_o.min(axis=2))
        return hit, gap
