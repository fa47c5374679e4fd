"""What one UAV's policy node knows of the world, built from topics only (pure: no rclpy).

``FleetView`` is the core of ``policy_node``: it holds the UAV's own latest state, the latest
odometry of every peer it has found, its goal, the GBSs and its SINR, decides when a decision
for an own-odometry stamp is ready (the peers that may be in range and the SINR stream have
reported for that stamp, or a deadline passed) and builds the ``Observation`` of shape (1, 1)
that the policy runs on: the J_n nearest peers and obstacles within sensing range, nearest first,
with neighbour ids ``i`` for UAV ``uav<i>`` and ``OBSTACLE_ID_BASE + m`` for obstacles, built by
the same ``build_observation`` as the batched world's.

A peer whose latest odometry is older than ``neighbour_timeout_s`` (relative to the own stamp),
more than a step newer, or that ``/world/outcomes`` reports as finished is not observed. Peer
positions are extrapolated with their observed velocity to the own stamp (a no-op when the stamps
agree, as in the sim).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uav_msgs_py.odometry import OdomState
from uav_msgs_py.observation import Observation, build_observation, stack_rows
from uav_msgs_py.scenario import Scenario

REACH_SLACK_M = 1.0
"""Extra margin when deciding whether a peer not yet heard from for a stamp could be in range."""


class FleetView:
    """The world as UAV ``own_id`` sees it through topics."""

    def __init__(self, own_id: int, scenario: Scenario, sensing_range_m: float,
                 neighbour_timeout_s: float = 0.25, peer_timeout_s: float = 1.0,
                 sinr_timeout_s: float = 1.0):
        self.own_id = own_id
        self.scenario = scenario
        self.sensing_range_m = sensing_range_m
        self.neighbour_timeout_s = neighbour_timeout_s
        self.peer_timeout_s = peer_timeout_s
        self.sinr_timeout_s = sinr_timeout_s
        self.dt = scenario.timing.step_s
        self.radius = scenario.uav.radius_m
        self.max_speed = scenario.uav.max_speed_mps
        self.own: OdomState | None = None
        self.goal: np.ndarray | None = None
        self.gbs_xy: np.ndarray = scenario.active_gbs_xy
        self.gbs_from_topic = False
        self.peers: dict[int, OdomState] = {}
        self.known: set[int] = set()       # peers whose odometry we subscribe to
        self.departed: set[int] = set()    # peers /world/outcomes reports as finished
        self.silent: set[int] = set()      # peers that missed a deadline; not waited for until heard
        self.sinr: tuple[float, float] | None = None  # (stamp, dB)
        self.sinr_expected = False         # a SINR publisher exists for this UAV
        self.sinr_silent = False

    # --- inputs ------------------------------------------------------------------------------
    def set_own(self, state: OdomState) -> None:
        self.own = state

    def set_peer(self, index: int, state: OdomState) -> None:
        if index == self.own_id:
            return
        old = self.peers.get(index)
        if old is None or state.stamp_s >= old.stamp_s:
            self.peers[index] = state
        self.known.add(index)
        self.silent.discard(index)

    def add_known(self, index: int) -> None:
        if index != self.own_id:
            self.known.add(index)

    def set_departed(self, indices) -> None:
        self.departed = {int(i) for i in indices if i != self.own_id}

    def set_sinr(self, stamp_s: float, sinr_db: float) -> None:
        if self.sinr is None or stamp_s >= self.sinr[0]:
            self.sinr = (stamp_s, sinr_db)
        self.sinr_silent = False

    def reset(self) -> None:
        """Forget time-dependent state (a restarted clock); keep goal, GBSs and the peer list."""
        self.own, self.sinr = None, None
        self.peers.clear()
        self.silent.clear()
        self.sinr_silent = False

    # --- synchronisation ---------------------------------------------------------------------
    def waiting_for(self, stamp_s: float) -> set[int | str]:
        """Peers (ids) and ``'sinr'`` whose data for ``stamp_s`` may still come and could matter.

        A peer is waited for if it was never heard from, or if its latest odometry is older than
        the stamp but recent (within ``peer_timeout_s``) and it could have come within sensing
        range by now (its edge distance minus v_max times its age). Departed and silent peers
        are not waited for.
        """
        waiting: set[int | str] = set()
        behind: list[tuple[int, OdomState]] = []  # heard from, older than the stamp, recent
        for j in self.known - self.departed - self.silent:
            peer = self.peers.get(j)
            if peer is None:
                waiting.add(j)
            elif 1e-9 < stamp_s - peer.stamp_s <= self.peer_timeout_s:
                behind.append((j, peer))
        if behind:  # the reach test for all of them at once
            age = stamp_s - np.array([p.stamp_s for _, p in behind])
            gap = np.array([p.position for _, p in behind]) - self.own.position
            edge = np.hypot(gap[:, 0], gap[:, 1]) - self.radius
            near = edge - self.max_speed * age <= self.sensing_range_m + REACH_SLACK_M
            waiting.update(j for (j, _), close in zip(behind, near) if close)
        if self.sinr_expected and not self.sinr_silent and (self.sinr is None
                                                             or self.sinr[0] < stamp_s - 1e-9):
            waiting.add("sinr")
        return waiting

    def give_up(self, waiting: set[int | str]) -> None:
        """A deadline passed: stop waiting for these until they report again."""
        for item in waiting:
            if item == "sinr":
                self.sinr_silent = True
            else:
                self.silent.add(int(item))

    # --- observation -------------------------------------------------------------------------
    def sinr_for(self, stamp_s: float) -> float:
        """Own SINR (dB) measured within ``sinr_timeout_s`` of the stamp, else NaN."""
        if self.sinr is None or abs(stamp_s - self.sinr[0]) > self.sinr_timeout_s:
            return math.nan
        return self.sinr[1]

    def observed_peers(self, stamp_s: float) -> list[tuple[int, OdomState]]:
        """Peers, not departed, by id, with odometry at most ``neighbour_timeout_s`` older than
        the stamp or up to one step newer (a peer's next step can arrive before the own decision;
        it is extrapolated back, and dropping it would hide the peer for that step)."""
        lead = max(self.dt, self.neighbour_timeout_s) + 1e-9
        return [(j, p) for j, p in sorted(self.peers.items())
                if j not in self.departed and -lead <= stamp_s - p.stamp_s <= self.neighbour_timeout_s]

    def snapshot(self) -> "ViewSnapshot":
        """What the observation at the own state's stamp is built from, frozen now (later
        messages do not change it); needs ``own`` and ``goal``."""
        own = self.own
        t = own.stamp_s
        peers = self.observed_peers(t)
        age = t - np.array([p.stamp_s for _, p in peers])
        vel = np.array([p.velocity for _, p in peers]).reshape(-1, 2)
        xy = np.array([p.position for _, p in peers]).reshape(-1, 2) + vel * age[:, None]
        return ViewSnapshot(own, self.goal.copy(), np.array([j for j, _ in peers], dtype=np.int64),
                            xy, vel, self.sinr_for(t), self.gbs_xy)

    def observation(self) -> Observation:
        """The (1, 1) observation at the own state's stamp; needs ``own`` and ``goal``."""
        return observe_together(self.scenario, self.sensing_range_m, [self.snapshot()])


@dataclass(frozen=True)
class ViewSnapshot:
    """One UAV's frozen inputs to its observation: own state, goal, the observed peers (ids,
    positions extrapolated to the own stamp, velocities), SINR and GBSs."""

    own: OdomState
    goal: np.ndarray
    peer_id: np.ndarray   # (P,)
    peer_xy: np.ndarray   # (P, 2)
    peer_vel: np.ndarray  # (P, 2)
    sinr_db: float
    gbs_xy: np.ndarray


def observe_together(scenario: Scenario, sensing_range_m: float,
                     snapshots: list[ViewSnapshot]) -> Observation:
    """The (R, 1) observations of R UAVs' snapshots of one stamp in one ``build_observation``
    call: row r is bit for bit what snapshot r alone gives (peers padded and masked; a container
    builds its hosted UAVs' observations at once this way)."""
    first = snapshots[0]
    if not all(s.gbs_xy is first.gbs_xy or np.array_equal(s.gbs_xy, first.gbs_xy) for s in snapshots):
        return stack_rows([observe_together(scenario, sensing_range_m, [s]) for s in snapshots])
    uav = scenario.uav
    rows = len(snapshots)
    width = max(len(s.peer_id) for s in snapshots)
    xy, vel = np.zeros((rows, 1, width, 2)), np.zeros((rows, 1, width, 2))
    ids = np.full((rows, 1, width), -1, dtype=np.int64)
    valid = np.zeros((rows, 1, width), dtype=bool)
    for r, s in enumerate(snapshots):
        n = len(s.peer_id)
        xy[r, 0, :n], vel[r, 0, :n], ids[r, 0, :n], valid[r, 0, :n] = s.peer_xy, s.peer_vel, s.peer_id, True
    radius, speed = uav.radius_m, uav.max_speed_mps
    t = first.own.stamp_s
    ones = np.ones((rows, 1))
    return build_observation(
        int(round(t / scenario.timing.step_s)), t,
        np.array([s.own.position for s in snapshots])[:, None],
        np.array([s.own.velocity for s in snapshots])[:, None],
        np.array([[s.own.yaw] for s in snapshots]), np.array([s.goal for s in snapshots])[:, None],
        ones * radius, ones * speed, np.ones((rows, 1), dtype=bool), xy, vel,
        np.full(ids.shape, radius), ids, valid, scenario.obstacles, first.gbs_xy,
        uav.observed_neighbours, sensing_range_m, scenario.radio.observed_gbs,
        np.array([[s.sinr_db] for s in snapshots]))


def made_up_snapshot(own_id: int, scenario: Scenario, sensing_range_m: float) -> ViewSnapshot:
    """A made-up situation to warm a policy up on: this UAV in a corner of the area, its goal in
    the opposite one, two peers close by (their filter tracks run too)."""
    area = scenario.area
    view = FleetView(own_id, scenario, sensing_range_m)
    view.goal = np.array([area.x_max, area.y_max])
    start = np.array([area.x_min, area.y_min])
    view.set_own(OdomState(0.0, start, np.zeros(2), 0.0))
    for j, offset in ((own_id + 1, (5.0, 0.0)), (own_id + 2, (0.0, 8.0))):
        view.set_peer(j, OdomState(0.0, start + offset, np.zeros(2), 0.0))
    return view.snapshot()
