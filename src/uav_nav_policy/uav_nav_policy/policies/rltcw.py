"""RLTCW decision (Algorithm 2): one-step lookahead over the action set with the value network.

For every candidate velocity the UAV propagates itself, propagates each observed neighbour with
its *filtered* velocity for Δt (eq. Eq:filter_v; never a neighbour's true next state), scores the
step with R = R_c + R_s + R_t and adds γ^Δt V(ŝ'). All candidates of all UAVs of all episodes go
through the value network in one batched forward pass. Variants:

- ``rltcw-sp``: R_s from the SINR-prediction network (the paper's method), as its expectation
  over the network's predicted level probabilities (the paper takes the most likely level; the
  expectation makes a candidate near a coverage edge, where the network is unsure, pay for it);
- ``rltcw-aw``: R_s from the true antenna model without fading ("antenna pattern aware");
- ``rltcw``: no R_s in the lookahead; the value network alone must encode connectivity;
- ``cadrl``: connectivity ignored: no R_s and no GBS features.

With ``project_to_check`` the connectivity term is also scored between check instants, at the
position the candidate velocity would reach by the next check (see docs/results_notes.md: with
n_t = 8 the paper's one-step R_s is blind seven steps in eight).

V is the straight-line value plus the network's non-positive correction (``value.py``);
``learned_value=False`` drops the network and keeps the straight-line value alone, the
``slv-*`` baselines that show what learning adds. R_c holds each candidate for
``collision_horizon_s`` (CADRL holds it 1 s): at closing speeds of 20 m/s a single 0.5 s step
misses contacts that become unavoidable a step later.

The stop action is scored by what waiting enables, one step deeper: R_stop + γ^Δt times the best
moving candidate from the same place a step later (neighbours advanced by their filtered
velocities, the check phase advanced). Scored with V(s) instead, stop would lead to the very
state it leaves, so any local maximum of V became a place to hover for ever; waiting is worth
something only because the world moves on (a neighbour passes, a check goes by).

ORCA shield (``shield``; on in every policy the registry builds, off in training's rollouts):
the chosen velocity becomes the preferred velocity of ORCA (RVO2) over every neighbour the UAV
observes, which may be more than the J_n the networks read (``nearest_neighbours``). Each UAV
still decides alone from its own observation; every UAV doing the same makes the avoidance
reciprocal, which the lookahead's one-step R_c against filtered neighbours is not. On validation
cases it took 8 UAVs' CR from 1.7 % to 0, 16 UAVs' from 6.7 % to 0.8 %, and shortened the
missions (docs/results.md, dense fleets).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from uav_msgs_py.geometry import first_contact_time, min_distance_in_step, velocity_response
from uav_msgs_py.observation import OBSTACLE_ID_BASE, Observation, nearest_gbs, nearest_neighbours
from uav_msgs_py.scenario import Scenario
from uav_cellular_model.levels import DISCONNECTED, SinrLevels
from uav_cellular_model.radio import received_power, serving_sinr
from uav_nav_policy.policies.actions import ActionSpace
from uav_nav_policy.policies.orca_local import PerUavOrcaPolicy
from uav_nav_policy.networks.features import FeatureLayout, present_slots, sinr_features, value_features
from uav_nav_policy.networks.inference import INFERENCE, FrozenModel, forward, softmax
from uav_nav_policy.policies.reward import RewardConfig, collision_reward, sinr_reward
from uav_nav_policy.policies.route_follow import RouteFollower
from uav_nav_policy.policies.routing import (FOLLOWER_CELLS, FOLLOWER_MIN_RESOLUTION_M, GAP_PROBABILITY,
                                             PREDICTED_GAP_COST, RouteFields, predicted_routes,
                                             raster_resolution)
from uav_nav_policy.policies.value import state_value, straight_line_return
from uav_nav_policy.policies.velocity_filter import BatchedVelocityFilter, FilterConfig, NeighbourTracker

if TYPE_CHECKING:
    from uav_nav_policy.networks.nets import RltcwModel

VARIANTS = ("rltcw-sp", "rltcw-aw", "rltcw", "cadrl")
PLANNERS = ("lookahead", "routes")
"""How a UAV decides: Algorithm 2's scored actions, or ORCA along its predicted routes."""
COLLISION_HORIZON_S = 1.0
STALL_WINDOWS = 1.5
"""Connectivity windows without progress after which a UAV commits to its route (see ``Progress``)."""
PROGRESS_M = 1.0
"""Route cost a UAV must shed to count as making progress."""
APPROACH_WINDOWS = 2
"""Connectivity windows a stalled UAV may spend approaching its crossing without progress before
it commits from where it is (see ``Progress``)."""
APPROACH_OFF_PROBABILITY = 0.3
"""An approaching UAV reads its predicted coverage as covered or not: off where P(disconnected)
reaches this (its routes' gaps start at 0.5, ``routing.predicted_routes``), so it flies up to
the edge it launches from, a margin inside it, instead of stopping where the expected R_s of an
uncertain edge starts to bite (about 16 m short on island-coverage radios)."""
READY_SLACK_STEPS = 1
"""A crossing may start where the route's gap ends within one window's flight from the UAV,
with this many steps' flight to spare."""
SHARED_ROUTES: dict[tuple, tuple] = {}
"""Route fields of frozen models by what they are computed from, each with the model it is of
(kept alive, so an id is never reused for another): the hosted UAVs of a container load one
shipped model and compute each destination's field once between them."""
SHARED_ROUTES_MAX = 8


def layout_for(scenario: Scenario, variant: str) -> FeatureLayout:
    """The feature layout a variant uses in a scenario."""
    return FeatureLayout(neighbours=scenario.uav.observed_neighbours, gbs=scenario.radio.observed_gbs,
                         include_gbs=variant != "cadrl", altitude_m=scenario.uav.altitude_m,
                         gbs_height_m=scenario.radio.gbs_height_m,
                         sensing_range_m=scenario.uav.sensing_range_m)


@dataclass
class Lookahead:
    """Everything the lookahead computed for each candidate (B, J, A)."""

    velocity: np.ndarray   # (B, J, A, 2)
    reward: np.ndarray     # (B, J, A)
    terminal: np.ndarray   # (B, J, A)
    next_value: np.ndarray  # (B, J, A): V(ŝ'); for the stop action, the best score a step later
    score: np.ndarray      # (B, J, A): R + γ^Δt V(ŝ') (V dropped at terminal candidates)


class TrackerFilter:
    """Per-neighbour Kalman tracks (filterpy's equations), one tracker per (episode, UAV): the
    node's filter, same interface as the batched one."""

    def __init__(self, batch: int, agents: int, cfg: FilterConfig):
        self.trackers = [[NeighbourTracker(cfg) for _ in range(agents)] for _ in range(batch)]

    def update(self, ids, mask, position, velocity, stamp_s):
        out = np.zeros(mask.shape + (2,))
        for b, row in enumerate(self.trackers):
            for j, tracker in enumerate(row):
                for s in np.flatnonzero(mask[b, j]):
                    out[b, j, s] = tracker.update(int(ids[b, j, s]), position[b, j, s],
                                                  velocity[b, j, s], stamp_s)
                tracker.prune(stamp_s)
        return out


class Progress:
    """Per-UAV progress along its route, and the timed crossing that keeps it from hovering for ever.

    A UAV whose remaining route cost has not dropped ``PROGRESS_M`` below its last mark for
    ``STALL_WINDOWS`` connectivity windows commits, at a check instant, to one window of flight
    in which the lookahead drops its connectivity terms and, where some move is free of
    collisions, the stop action: it then flies its route (and avoids collisions) across the gap
    it predicted it could not cross, whatever its value network has learned of hovering. Where
    the prediction was pessimistic it arrives; where it was right the flight ends as a
    disconnection instead of a stuck UAV.

    The window is timed as the oracle times its crossings: a stalled UAV whose route leaves its
    predicted coverage first *approaches* (the value is asked about the route's last covered
    point before the gap, and R_s reads the predicted coverage as covered or not,
    ``APPROACH_OFF_PROBABILITY``) and commits only at a check instant from where a window's
    flight clears the gap (``ready``), so the whole window is spent on the gap; one
    that gets no closer for ``APPROACH_WINDOWS`` more windows commits from where it is, so a UAV
    still hovers at most patience + approach + one window. On validation cases of an
    island-coverage radio member (seed 1,000,603, adapted) blind windows begun wherever the UAV
    stalled held 52 of its 54 disconnections.

    A step is counted once per UAV however often it decides in it (a node may decide again when
    a late message arrives).
    """

    FIELDS = ("mark", "stalled", "committed_until", "seen", "approach")

    def __init__(self, batch: int, agents: int, check_every: int):
        self.mark = np.full((batch, agents), np.inf)
        self.stalled = np.zeros((batch, agents), dtype=np.int64)
        self.committed_until = np.full((batch, agents), -1, dtype=np.int64)
        self.seen = np.full((batch, agents), -1, dtype=np.int64)
        self.approach = np.zeros((batch, agents), dtype=bool)
        self.check_every = check_every
        self.patience = int(np.ceil(STALL_WINDOWS * check_every))

    @classmethod
    def stacked(cls, parts: list["Progress"]) -> "Progress":
        """One Progress whose rows are those of ``parts`` in order (a policy container's call);
        a lone part is its own rows, not a copy (a node's call)."""
        if len(parts) == 1:
            return parts[0]
        out = cls(0, 1, parts[0].check_every)
        for name in cls.FIELDS:
            setattr(out, name, np.concatenate([getattr(p, name) for p in parts]))
        return out

    def scatter(self, parts: list["Progress"]) -> None:
        """Write the rows back to the ``parts`` they were stacked from."""
        if len(parts) == 1 and parts[0] is self:
            return
        first = 0
        for part in parts:
            rows = slice(first, first + len(part.mark))
            for name in self.FIELDS:
                getattr(part, name)[...] = getattr(self, name)[rows]
            first = rows.stop

    def due(self) -> np.ndarray:
        """Which UAVs (B, J) may commit at their next decision (stalled, or approaching)."""
        return (self.stalled >= self.patience - 1) | self.approach

    def committed(self, step: int, remaining: np.ndarray, active: np.ndarray,
                  ready: np.ndarray | None = None) -> np.ndarray:
        """Which UAVs (B, J) fly this step blind to connectivity, given their remaining route
        cost (B, J) and whether each is where its crossing starts (``ready``; default: all; an
        approach ``APPROACH_WINDOWS`` windows past the patience without progress is ready
        wherever it is). Updates ``approach``: the UAVs due to commit that are not yet ready."""
        expired = self.approach & (self.stalled >= self.patience + APPROACH_WINDOWS * self.check_every)
        new = self.seen != step
        self.seen[new] = step
        better = new & (remaining < self.mark - PROGRESS_M)
        self.mark = np.where(better, remaining, self.mark)
        self.stalled = np.where(new, np.where(better | ~active, 0, self.stalled + 1), self.stalled)
        due = ((self.stalled >= self.patience) | self.approach) & active
        ready = np.ones_like(due) if ready is None else ready | expired
        start = new & due & ready & (step % self.check_every == 0)
        self.approach = np.where(new, due & ~start & (step >= self.committed_until), self.approach)
        self.committed_until = np.where(start, step + self.check_every, self.committed_until)
        self.stalled = np.where(start, 0, self.stalled)
        return step < self.committed_until


class RltcwPolicy:
    """The learned navigator; ``epsilon`` > 0 makes it ε-greedy (training)."""

    def __init__(self, model: RltcwModel | FrozenModel, variant: str = "rltcw-sp", reward: RewardConfig | None = None,
                 epsilon: float = 0.0, seed: int = 0, filter_backend: str = "batched",
                 filter_config: FilterConfig = FilterConfig(), speeds: int = 5, headings: int = 9,
                 project_to_check: bool | None = None, learned_value: bool = True,
                 collision_horizon_s: float | None = None, route_guidance: bool | None = None,
                 route_gap_cost: float | None = None, inference: str = "numpy", shield: bool = False,
                 planner: str | None = None, route_gap_probability: float | None = None):
        """Reward terms, γ, the R_s projection and R_c's horizon default to the model's training;
        ``route_guidance`` (default: on for the SINR-aware variants) steers the value toward the
        point a route over the UAV's own predicted coverage leads to, pricing a predicted gap at
        ``route_gap_cost`` a metre (default: the model's, which ``uav-adapt`` picks for its
        deployment, else ``routing.PREDICTED_GAP_COST``); ``inference`` picks the
        backend that runs the networks (``networks.INFERENCE``); ``shield`` passes the chosen
        velocity through ORCA over every neighbour the UAV observes (``ORCA shield`` above).
        ``planner`` (default: the model's, else ``lookahead``) is how a UAV decides: ``lookahead``
        scores the action set (Algorithm 2); ``routes`` flies ORCA along the routes with the
        oracle's timing rule (``route_follow``) over the coverage its SINR network predicts, with
        gaps from P(disconnected) ``route_gap_probability`` on (default: the model's, else
        ``routing.GAP_PROBABILITY``). ``uav-adapt`` picks both for its deployment."""
        if variant not in VARIANTS:
            raise ValueError(f"unknown variant {variant!r}; choose from {', '.join(VARIANTS)}")
        if model.layout.include_gbs != (variant != "cadrl"):
            raise ValueError(f"model built with GBS features {'on' if model.layout.include_gbs else 'off'}"
                             f" cannot run variant {variant}")
        if inference not in INFERENCE:
            raise ValueError(f"inference must be one of {', '.join(INFERENCE)}, got {inference!r}")
        self.inference = inference
        if filter_backend not in ("batched", "filterpy"):
            raise ValueError("filter_backend must be 'batched' or 'filterpy'")
        self.name = variant
        self.variant = variant
        self.model = model
        decision = model.decision
        self.reward = reward or RewardConfig(**decision.get("reward", {}))
        self.epsilon = epsilon
        self.rng = np.random.default_rng(seed)
        self.filter_backend = filter_backend
        self.filter_config = filter_config
        self.speeds, self.headings = speeds, headings
        self.project_to_check = (bool(decision.get("project_to_check", False))
                                 if project_to_check is None else project_to_check)
        self.learned_value = learned_value
        self.collision_horizon_s = float(decision.get("collision_horizon_s", COLLISION_HORIZON_S)
                                         if collision_horizon_s is None else collision_horizon_s)
        self.route_guidance = (variant in ("rltcw-sp", "rltcw-aw") if route_guidance is None
                               else route_guidance)
        self.route_gap_cost = float(decision.get("route_gap_cost", PREDICTED_GAP_COST)
                                    if route_gap_cost is None else route_gap_cost)
        if not self.route_gap_cost >= 1.0:
            raise ValueError(f"route_gap_cost must be >= 1 (a covered metre costs 1), got {self.route_gap_cost}")
        self.planner = str(decision.get("planner", "lookahead") if planner is None else planner)
        if self.planner not in PLANNERS:
            raise ValueError(f"planner must be one of {', '.join(PLANNERS)}, got {self.planner!r}")
        if self.planner == "routes" and not (self.route_guidance and variant in ("rltcw-sp", "rltcw-aw")):
            raise ValueError("planner 'routes' needs route guidance over predicted coverage (rltcw-sp, rltcw-aw)")
        self.route_gap_probability = float(decision.get("route_gap_probability", GAP_PROBABILITY)
                                           if route_gap_probability is None else route_gap_probability)
        if not 0.0 < self.route_gap_probability <= 1.0:
            raise ValueError(f"route_gap_probability must be in (0, 1], got {self.route_gap_probability}")
        self.shield = PerUavOrcaPolicy() if shield or self.planner == "routes" else None
        self._routes: RouteFields | None = None
        self._follower: RouteFollower | None = None
        self._routes_key: tuple | None = None

    def reset(self, scenario: Scenario, batch: int, agents: int) -> None:
        self.scenario = scenario
        self.dt = scenario.timing.step_s
        self.tau = scenario.uav.velocity_time_constant_s
        self.check_every = scenario.timing.check_every
        self.actions = ActionSpace.build(np.radians(scenario.uav.max_turn_rate_dps) * self.dt,
                                         self.speeds, self.headings)
        self.levels = SinrLevels(self.model.level_edges_linear)
        self.level_reward = sinr_reward(np.arange(self.levels.count), self.reward)
        self.discount = self.reward.gamma_per_s ** self.dt
        if self.filter_backend == "filterpy":
            self.filter = TrackerFilter(batch, agents, self.filter_config)
        else:
            self.filter = BatchedVelocityFilter(batch, agents, max(agents, 1), self.filter_config)
        self.progress = Progress(batch, agents, self.check_every)
        self.layout = self.model.layout
        """The features' layout, as trained. At another altitude too: measured on h100, the paper
        model fed its training altitude flies 0.650 SR, fed the flown one 0.375 (100 test cases)."""
        self._routes_key = None  # the SINR network may have learned since the last flights
        if self.shield is not None:
            self.shield.reset(scenario, batch, agents)

    def filtered_velocity(self, obs: Observation) -> np.ndarray:
        """Filtered velocities (B, J, S, 2) of the observed neighbours; obstacles are at rest."""
        uav = obs.neighbour_mask & (obs.neighbour_id < OBSTACLE_ID_BASE)
        if isinstance(self.filter, BatchedVelocityFilter):
            self._grow_filter(obs.neighbour_id[uav])
        v_hat = self.filter.update(obs.neighbour_id, uav, obs.neighbour_position,
                                   obs.neighbour_velocity, obs.time_s)
        return np.where(uav[..., None], v_hat, 0.0)

    def _grow_filter(self, ids: np.ndarray) -> None:
        need = int(ids.max()) + 1 if ids.size else 0
        f = self.filter
        if need > f.x.shape[2]:
            extra = need - f.x.shape[2]
            f.x = np.concatenate([f.x, np.zeros(f.x.shape[:2] + (extra, 4))], axis=2)
            f.p = np.concatenate([f.p, np.zeros(f.p.shape[:2] + (extra, 4, 4))], axis=2)
            f.last = np.concatenate([f.last, np.full(f.last.shape[:2] + (extra,), -np.inf)], axis=2)

    def level_probabilities(self, position: np.ndarray, gbs_xy: np.ndarray) -> np.ndarray:
        """P(SINR level) (..., L) at positions (..., 2) given the observed GBSs (..., K, 2), which
        broadcast against them: the network's softmax (sp), or one-hot on the antenna model's level
        without fading (aw)."""
        if self.variant == "rltcw-aw":
            power = received_power(position, gbs_xy, self.scenario.radio, self.scenario.uav.altitude_m)
            sinr, _ = serving_sinr(power, self.scenario.radio.noise_power_w)
            return np.eye(self.levels.count)[self.levels.quantise(sinr)]
        x = sinr_features(position, gbs_xy, self.layout, np.float32)
        probs = softmax(forward(self.model.sinr_net, x.reshape(-1, x.shape[-1]), self.inference))
        return probs.reshape(position.shape[:-1] + (probs.shape[-1],))

    def predict_levels(self, position: np.ndarray, gbs_xy: np.ndarray) -> np.ndarray:
        """The most likely SINR level at positions (..., 2)."""
        return self.level_probabilities(position, gbs_xy).argmax(axis=-1)

    def routes(self) -> RouteFields:
        """Route fields over the coverage this policy predicts from the scenario's GBS positions
        (``planner: routes`` on the finer raster its crossing timing needs, ``routing.FOLLOWER_CELLS``),
        rebuilt when the GBSs or the SINR network (an online update swaps it) change. A frozen
        (numpy-form) model's fields are shared by every policy of the process that flies it in an
        equal world (``SHARED_ROUTES``)."""
        sc, gbs = self.scenario, self.scenario.active_gbs_xy
        key = (self.variant, id(self.model.sinr_net), self.model.layout, sc.radio, sc.uav.altitude_m,
               sc.area, sc.uav.max_speed_mps, sc.timing.connectivity_window_s, gbs.tobytes(), self.route_gap_cost,
               self.route_gap_probability, self.planner)
        if key == self._routes_key:
            return self._routes
        frozen = isinstance(self.model, FrozenModel)
        held = SHARED_ROUTES.get(key) if frozen else None
        if held is not None and held[0] is self.model:
            self._routes = held[1]
        else:
            count = self.model.layout.gbs

            def disconnected(xy: np.ndarray) -> np.ndarray:
                return self.level_probabilities(xy, nearest_gbs(xy, gbs, count))[:, DISCONNECTED]

            resolution = (raster_resolution(sc.area, FOLLOWER_CELLS, FOLLOWER_MIN_RESOLUTION_M)
                          if self.planner == "routes" else None)
            self._routes = predicted_routes(sc.area, disconnected, float(sc.uav.max_speed_mps),
                                            sc.timing.connectivity_window_s, self.route_gap_cost,
                                            self.route_gap_probability, resolution)
            if frozen:
                while len(SHARED_ROUTES) >= SHARED_ROUTES_MAX:
                    SHARED_ROUTES.pop(next(iter(SHARED_ROUTES)))
                SHARED_ROUTES[key] = (self.model, self._routes)
        self._routes_key = key
        self._follower = None
        return self._routes

    def follower(self) -> RouteFollower:
        """The oracle's route-following rule over this policy's predicted routes (``planner: routes``)."""
        routes = self.routes()
        if self._follower is None:
            def route_length(xy: np.ndarray, goal: np.ndarray) -> np.ndarray:
                return routes.field(goal)[routes.raster.cell_of(xy)]

            def is_covered(xy: np.ndarray) -> np.ndarray:
                return routes.covered[routes.raster.cell_of(xy)]

            self._follower = RouteFollower(route_length, is_covered, self.check_every)
        return self._follower

    def prepare(self, goal: np.ndarray) -> None:
        """Compute the route field of a destination now, as the goal arrives, so that the first
        decision does not (a container's first batched decision ran one Dijkstra per hosted UAV)."""
        if self.route_guidance:
            self.routes().field(np.asarray(goal, dtype=float))

    def value_goal(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        """The destination (B, J, 2) the value network is asked about, and the remaining route
        cost (B, J): with route guidance the point each UAV's predicted-coverage route leads to
        (the goal itself where the straight line is the route) and that route's cost; without,
        the goal and the straight distance to it."""
        if not self.route_guidance:
            return obs.goal, np.hypot(*np.moveaxis(obs.goal - obs.position, -1, 0))
        out = obs.goal.copy()
        remaining = np.full(obs.active.shape, np.inf)
        flying = obs.active
        if flying.any():
            out[flying], remaining[flying] = self.routes().guide(obs.position[flying],
                                                                 obs.goal[flying])
        return out, remaining

    def crossing_start(self, obs: Observation, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where each UAV due to commit (``Progress.due``) would start its crossing (B, J, 2): the
        last point its route keeps in predicted coverage before a gap (else ``goal``), and whether
        it may start it from where it is (B, J): within one step's flight of that point, or close
        enough that the point and the gap after it fit in a window's flight with
        ``READY_SLACK_STEPS`` to spare, or with no gap on its route ahead."""
        launch, ready = goal.copy(), np.ones(obs.active.shape, dtype=bool)
        due = obs.active & self.progress.due()
        if self.route_guidance and due.any():
            edge, gap = self.routes().launch(obs.position[due], obs.goal[due])
            reach = obs.max_speed[due] * self.dt
            to_edge = np.hypot(*(edge - obs.position[due]).T)
            window = reach * self.check_every
            ready[due] = (gap == 0) | (to_edge <= reach) | (to_edge + gap <= window - READY_SLACK_STEPS * reach)
            launch[due] = np.where((gap > 0)[:, None], edge, goal[due])
        return launch, ready

    def values(self, features: np.ndarray, prior: np.ndarray | None = None) -> np.ndarray:
        """V for feature rows (..., F): V_sl (``prior`` where given) plus the network's correction,
        in one forward pass."""
        return state_value(features, self.model.value_net if self.learned_value else None, self.reward,
                           self.dt, self.inference, prior)

    def lookahead(self, obs: Observation, v_hat: np.ndarray) -> Lookahead:
        """Score every candidate action of every UAV (Algorithm 2, lines 5-10); stop one step deeper.

        The present and the waited-a-step situations are scored in one batched pass, as a leading
        axis of the fields that waiting changes: the others broadcast over it, so what depends on
        them alone (with τ = 0 the candidates' motion, the UAV's own and GBS features) is computed
        once."""
        _, hovering = velocity_response(obs.velocity, np.zeros_like(obs.velocity), self.tau, self.dt)
        both = replace(obs, velocity=np.array([obs.velocity, hovering]),
                       neighbour_position=np.array([obs.neighbour_position,
                                                    obs.neighbour_position + v_hat * self.dt]))
        to_check = self.check_every - np.array([[obs.step], [obs.step + 1]]) % self.check_every
        goal, remaining = self.value_goal(obs)
        launch, ready = self.crossing_start(obs, goal)
        blind = self.progress.committed(obs.step, remaining, obs.active, ready)
        goal = np.where(self.progress.approach[..., None], launch, goal)
        look = self.one_step(both, v_hat, to_check, goal, blind, self.progress.approach)
        now = Lookahead(look.velocity, look.reward[0], look.terminal[0], look.next_value[0],
                        look.score[0])
        after = look.score[1, ..., :-1].max(axis=-1)
        now.score[..., -1] = now.reward[..., -1] + np.where(now.terminal[..., -1], 0.0,
                                                            self.discount * after)
        now.next_value[..., -1] = after
        if blind.any():  # a committed UAV moves: stop is dropped where a move is collision-free
            free = now.reward[..., :-1] > self.reward.collision + self.reward.per_step
            now.score[..., -1] = np.where(blind & free.any(axis=-1), -np.inf, now.score[..., -1])
        return now

    def one_step(self, obs: Observation, v_hat: np.ndarray, to_check: np.ndarray,
                 value_goal: np.ndarray | None = None, blind: np.ndarray | None = None,
                 approach: np.ndarray | None = None) -> Lookahead:
        """R + γ^Δt V(ŝ') of every candidate, each held for one step. Fields of ``obs`` may carry
        leading axes (the lookahead's situations) over which the others broadcast; ``to_check``
        (..., B) is the number of steps to the next connectivity check of each episode row. A
        candidate moves the UAV by the scenario's velocity response from its present velocity
        (τ = 0: the candidate). V is asked about ``value_goal`` (default: the goal); arrival and
        its reward are always the goal's. UAVs ``blind`` (B, J) score no connectivity terms; UAVs
        ``approach``-ing their crossing (B, J) score R_s and the loss of the link on whether
        P(disconnected) reaches ``APPROACH_OFF_PROBABILITY``, not on the level expected."""
        cfg = self.reward
        vel, head = self.actions.candidates(obs.heading, obs.max_speed)
        pos = obs.position[..., None, :]
        own = obs.velocity[..., None, :]
        moved, _ = velocity_response(own, vel, self.tau, self.dt)
        nxt = pos + moved * self.dt
        radius = obs.radius[..., None]
        arrival = first_contact_time((obs.position - obs.goal)[..., None, :], moved, radius, self.dt)
        arrived = np.isfinite(arrival)
        horizon = max(self.dt, self.collision_horizon_s)
        held, _ = velocity_response(own, vel, self.tau, horizon)
        gap = self.clearance(obs, held, v_hat, horizon)
        reward = collision_reward(gap, cfg)
        reward = np.where(arrived & (gap > 0), cfg.arrival, reward)
        terminal = arrived | (gap <= 0)
        at_check_now = (to_check == 1)[..., None, None]
        scored = at_check_now | self.project_to_check
        if self.variant in ("rltcw-sp", "rltcw-aw") and scored.any():
            # At a check instant the predicted level is the paper's R_s; before one (optional) the
            # candidate is held until the check and R_s is scored where it would be then.
            until = self.dt * to_check[..., None, None, None]
            at_check = pos + velocity_response(own, vel, self.tau, until)[0] * until
            probs = self.level_probabilities(at_check, obs.gbs_position[..., None, :, :])
            expected = probs @ self.level_reward
            lost_level = probs.argmax(axis=-1) == DISCONNECTED
            if approach is not None and approach.any():
                off = probs[..., DISCONNECTED] >= APPROACH_OFF_PROBABILITY
                expected = np.where(approach[..., None], np.where(off, cfg.disconnected, 0.0), expected)
                lost_level = np.where(approach[..., None], off, lost_level)
            sighted = ~scored if blind is None else ~scored | blind[..., None]
            reward = reward + np.where(arrived | sighted, 0.0, expected)
            lost = at_check_now & lost_level
            terminal |= lost if blind is None else lost & ~blind[..., None]
        reward = reward + cfg.per_step
        nb_next = obs.neighbour_position + v_hat * self.dt
        target = obs.goal if value_goal is None else value_goal
        feats = value_features(
            nxt, head, target[..., None, :], radius, obs.max_speed[..., None],
            nb_next[..., None, :, :], v_hat[..., None, :, :], obs.neighbour_radius[..., None, :],
            obs.neighbour_mask[..., None, :], obs.gbs_position[..., None, :, :], self.layout, np.float32)
        to_target = target[..., None, :] - nxt
        prior = straight_line_return(np.hypot(to_target[..., 0], to_target[..., 1]), obs.max_speed[..., None],
                                     radius, cfg, self.dt)
        next_value = self.values(feats, prior)
        score = reward + np.where(terminal, 0.0, self.discount * next_value)
        return Lookahead(vel, reward, terminal, next_value, score)

    def clearance(self, obs: Observation, held: np.ndarray, v_hat: np.ndarray, horizon: float) -> np.ndarray:
        """The least gap (..., A) to any observed neighbour while each candidate velocity ``held``
        (..., A, 2) is flown for ``horizon`` s (inf with none); slots empty in every row
        (``present_slots``) only add inf to the minimum, so they are left out."""
        live = max(present_slots(obs.neighbour_mask), 1)
        rel_p = (obs.position[..., None, :] - obs.neighbour_position[..., :live, :])[..., None, :, :]
        rel_v = held[..., :, None, :] - v_hat[..., None, :live, :]
        reach = (obs.radius[..., None] + obs.neighbour_radius[..., :live])[..., None, :]
        gap = min_distance_in_step(rel_p, rel_v, horizon) - reach
        return np.where(obs.neighbour_mask[..., None, :live], gap, np.inf).min(axis=-1)

    def act(self, obs: Observation) -> np.ndarray:
        if self.planner == "routes":
            command = self.shield.avoid(obs, self.follower().preferred_velocity(obs, self.dt))
            return np.where(obs.active[..., None], command, 0.0)
        seen = nearest_neighbours(obs, self.layout.neighbours)
        v_hat = self.filtered_velocity(seen)
        look = self.lookahead(seen, v_hat)
        choice = look.score.argmax(axis=-1)
        if self.epsilon > 0:
            explore = self.rng.random(choice.shape) < self.epsilon
            choice = np.where(explore, self.rng.integers(look.score.shape[-1], size=choice.shape), choice)
        rows, uavs = np.arange(choice.shape[0])[:, None], np.arange(choice.shape[1])
        command = look.velocity[rows, uavs, choice]
        if self.shield is not None:
            command = self.shield.avoid(obs, command)
        return np.where(obs.active[..., None], command, 0.0)

    def state_features(self, obs: Observation) -> np.ndarray:
        """Value-network features (B, J, F) of the observed joint state s_t (training targets)."""
        obs = nearest_neighbours(obs, self.layout.neighbours)
        return value_features(obs.position, obs.heading, obs.goal, obs.radius,
                              obs.max_speed, obs.neighbour_position, obs.neighbour_velocity,
                              obs.neighbour_radius, obs.neighbour_mask, obs.gbs_position,
                              self.layout)
