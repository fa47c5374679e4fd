"""One UAV's decision loop (pure: no rclpy): what the policy node's callbacks hand it, validated,
decides when and what the UAV is commanded; the node relays messages, timers and log lines.

The core holds what the UAV knows (``FleetView``), when it decides (``DecisionSync``), whether
its odometry is alive (``OdometryWatchdog``), its own outcome, and the policy (``Decider``). It
reaches ROS only through a ``NodePort`` (the clock, the command publisher, the deadline timer and
the log), so a unit test drives it with plain calls and a container batches it with its peers.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Callable, Protocol

import numpy as np

from uav_msgs_py.incoming import SinrReading
from uav_msgs_py.observation import Observation
from uav_msgs_py.odometry import OdomState
from uav_msgs_py import topics
from uav_msgs_py.outcomes import Outcome, OutcomeRow
from uav_nav_policy.node.batch_decider import decide_together
from uav_nav_policy.node.decider import Decider
from uav_nav_policy.node.decision_inputs import Ready, Refused, observe_rows
from uav_nav_policy.node.decision_sync import STAMP_EPS, DecisionSync, Next, OwnStamp
from uav_nav_policy.node.fleet_view import FleetView, ViewSnapshot, made_up_snapshot, observe_together
from uav_nav_policy.node.health import NavigationHealth
from uav_nav_policy.node.sinr_fallback import SinrFallback
from uav_nav_policy.node.start_up import StartUpLog
from uav_nav_policy.node.watchdog import OdometryWatchdog

if TYPE_CHECKING:  # a ROS adapter's dataclass, named here only as a type
    from uav_nav_policy.node.policy_params import PolicyParams


class NodePort(Protocol):
    """What a core needs from its node. Each log method logs at one severity only (rclpy's rule:
    one call site, one severity); ``report`` is a throttled warning keyed by ``key``."""

    def now_s(self) -> float: ...

    def send(self, stamp_s: float, velocity) -> bytes: ...

    def resend(self, command: bytes) -> None: ...

    def arm_deadline(self) -> None: ...

    def disarm_deadline(self) -> None: ...

    def info(self, text: str) -> None: ...

    def warning(self, text: str) -> None: ...

    def error(self, text: str) -> None: ...

    def report(self, key: str, text: str) -> None: ...


class Batcher(Protocol):
    """A container's batch of its hosted cores' ready decisions (``DecisionBatch``)."""

    def add(self, core: "PolicyCore", ready: Ready) -> None: ...

    def release(self, core: "PolicyCore") -> None: ...


class PolicyCore:
    """The decision loop of UAV ``own_id`` (namespace ``ns``)."""

    def __init__(self, own_id: int, params: PolicyParams, decider: Decider, port: NodePort,
                 batcher: Batcher | None = None, learner=None,
                 process_age: Callable[[], float] = lambda: math.nan,
                 wall: Callable[[], float] = time.monotonic):
        """``learner``: an ``OnlineSinrLearner`` offered every own state and SINR reading;
        ``process_age()``: seconds since the process started (for the first command's line);
        ``wall()``: the monotonic clock decision latencies and odometry silences are timed on."""
        self.own_id, self.ns = own_id, topics.uav_ns(own_id)
        self.params, self.scenario = params, params.scenario
        self.decider, self.port, self.batcher, self.learner = decider, port, batcher, learner
        self.process_age, self.wall = process_age, wall
        self.view = FleetView(own_id, params.scenario, params.sensing_range_m, params.neighbour_timeout,
                              params.peer_timeout, params.sinr_timeout)
        self.sync = DecisionSync(self.view.waiting_for, port.arm_deadline, port.disarm_deadline)
        self.watchdog = OdometryWatchdog(params.odom_timeout)
        self.health = NavigationHealth(self.view)
        self.start_up = StartUpLog()
        self.sinr_fallback = SinrFallback(topics.uav_topic(own_id, topics.SINR), params.sinr_timeout)
        self.own_outcome = Outcome.FLYING
        self.outcomes_stamp = -math.inf        # stamp of the outcome table held

    # --- inputs ------------------------------------------------------------------------------
    def first_input(self, what: str) -> None:
        """Note when ``what`` first arrived, for the first command's log line."""
        if self.start_up.wants(what):
            self.start_up.note(what, self.process_age())

    def on_own_state(self, state: OdomState | Refused) -> None:
        """A validated own odometry starts a decision; a bad one (already reported) commands a
        hold; one whose frame's origin is still on its way is only skipped (nothing is wrong)."""
        if self.batcher is not None:
            self.batcher.release(self)  # a batched decision never outlives the next own odometry
        if state is Refused.NO_ORIGIN:
            return
        if state is Refused.BAD:
            self.hold()
            return
        silence = self.watchdog.arrived(self.wall())
        if silence is not None:
            self.port.warning(f"odometry on /{self.ns}/odom is back after {silence:.1f} s: commanding again")
        self.first_input("own odometry")
        t = state.stamp_s
        verdict = self.sync.classify(t, self.port.now_s(), self.params.max_age)
        if verdict is OwnStamp.REPEAT:
            self.port.resend(self.sync.last[1])  # the simulator re-sent this step
            return
        if verdict is OwnStamp.STALE:
            return  # an old or reordered message, or the pending stamp again
        if verdict is OwnStamp.CLOCK_BACK:
            self.port.warning(f"clock went back from {self.sync.last[0]:.2f} s: restarting")
            self.restart()
        self.view.set_own(state)
        if self.learner is not None:
            self.learner.offer(self.view.own, self.view.gbs_xy)
        self.sync.begin(t, self.wall())
        self.try_decide()

    def on_peer_state(self, j: int, state: OdomState) -> None:
        self.first_input("peer odometry")
        self.view.set_peer(j, state)
        if self.sync.heard(j, state.stamp_s):
            self.try_decide()

    def on_goal(self, goal: np.ndarray) -> None:
        """A goal; a different one from the held goal is a new mission."""
        if self.view.goal is not None and not np.allclose(goal, self.view.goal):
            self.port.info(f"new goal ({goal[0]:.1f}, {goal[1]:.1f}): a new mission, "
                           "forgetting the last one's peers and filters")
            self.restart()
        self.view.goal = goal
        self.first_input("goal")
        try:
            self.decider.prepare(goal)
        except Exception as exc:  # noqa: BLE001 - the first decision computes it then
            self.port.report("prepare", f"could not prepare the route to the goal ({exc!r})")
        self.try_decide()

    def on_sinr(self, reading: SinrReading) -> None:
        self.view.set_sinr(reading.stamp_s, reading.sinr_db)
        self.first_input("sinr")
        if self.learner is not None:
            self.learner.offer(self.view.own, self.view.gbs_xy, reading)
        if self.sync.heard("sinr", reading.stamp_s):
            self.try_decide()

    def on_gbs(self, xy: np.ndarray) -> None:
        self.view.gbs_xy = xy
        self.view.gbs_from_topic = True

    def on_outcome_table(self, stamp: float, rows: dict[int, OutcomeRow]) -> None:
        """A parsed ``/world/outcomes`` table: departed peers, the own outcome, a pending decision."""
        if stamp < self.outcomes_stamp <= self.port.now_s() + STAMP_EPS:
            # an older table re-sent or reordered (after a clock restart, a new run's is kept)
            self.port.report("outcomes", f"{topics.OUTCOMES}: ignored: outcomes: table of "
                             f"{stamp:.3f} s is older than the one held ({self.outcomes_stamp:.3f} s)")
            return
        self.outcomes_stamp = stamp
        self.view.set_departed(j for j, row in rows.items() if row.outcome is not Outcome.FLYING)
        mine = rows.get(self.own_id)
        self.own_outcome = mine.outcome if mine is not None else self.own_outcome
        if mine is not None and mine.outcome is not Outcome.FLYING:
            self.sync.drop()
        if self.sync.refresh():
            self.try_decide()

    def on_deadline(self) -> None:
        """The sync timeout ran out: decide without what is still missing (reported)."""
        self.port.disarm_deadline()
        if self.sync.pending is None or self.view.goal is None:
            return
        missing = self.sync.missing()
        if missing:
            self.view.give_up(missing)
            names = ", ".join(str(w) if w == "sinr" else topics.uav_ns(int(w))
                              for w in sorted(missing, key=str))
            self.port.report("sync", f"decided at t = {self.sync.pending:.2f} s without data from {names}")
        self.decide()

    def check_odometry(self) -> None:
        """Own odometry silent for ``odom_timeout`` while flying: reported once, the pending
        decision dropped, no command until it returns."""
        silent = self.watchdog.check(self.wall(), self.own_outcome is Outcome.FLYING)
        if silent is not None:
            self.sync.drop()
            self.port.error(f"no odometry on /{self.ns}/odom for {silent:.1f} s: the simulator or "
                            "flight controller is gone; not commanding until it returns")

    # --- decisions ---------------------------------------------------------------------------
    def try_decide(self) -> None:
        """Decide for the pending stamp once nothing it waits for is missing (and a goal is known).

        What a stamp waits for is computed once (FleetView.waiting_for) and shrinks as the data
        arrives (DecisionSync), so a message costs O(1) here, not a scan of the fleet.
        """
        step = self.sync.next(has_goal=self.view.goal is not None)
        if step is Next.GOAL:
            self.port.report("no-goal", f"no goal on {self.ns}/goal yet: holding")
        elif step is Next.DECIDE:
            self.decide()

    def decide(self) -> None:
        """Decide the pending stamp now, or hand it to the container's batch (``batcher``)."""
        ready = self.take_pending()
        if ready is None:
            return
        if self.batcher is not None:
            self.batcher.add(self, ready)
            return
        obs = observe_rows([(self, ready)])[0]
        if obs is not None:
            self.answer(ready, decide_together([self.decider], [obs])[0])

    def take_pending(self) -> Ready | None:
        """The pending stamp's observation inputs, frozen now; None (a hold sent) if they cannot
        be taken."""
        t, since = self.sync.take()
        try:
            snapshot = self.view.snapshot()
        except Exception as exc:  # noqa: BLE001 - nothing the node was told may kill it
            self.cannot_observe(t, exc)
            return None
        said = self.sinr_fallback.decided(t, not math.isnan(snapshot.sinr_db), self.view.sinr is not None)
        if said is not None and said[0] == "warning":
            self.port.warning(said[1])
        elif said is not None:
            self.port.info(said[1])
        return Ready(t, snapshot, since)

    def observe(self, snapshots: list[ViewSnapshot]) -> Observation:
        """The (R, 1) observations of these snapshots (this UAV's scenario and sensing range)."""
        return observe_together(self.scenario, self.view.sensing_range_m, snapshots)

    def observation_key(self) -> tuple:
        """Cores with equal keys build observations alike (``observe`` of one serves them all)."""
        sc = self.scenario
        return sc.name, sc.uav, sc.timing, sc.radio.observed_gbs, self.view.sensing_range_m

    def warm_up_snapshot(self) -> ViewSnapshot:
        return made_up_snapshot(self.own_id, self.scenario, self.view.sensing_range_m)

    def cannot_observe(self, stamp_s: float, exc: Exception) -> None:
        """The observation for ``stamp_s`` cannot be built: reported, and the UAV holds."""
        self.port.report("observation", f"cannot build the observation ({exc!r}): holding")
        self.sync.answered(stamp_s, self.port.send(stamp_s, (0.0, 0.0)))

    def owes(self, stamp_s: float) -> bool:
        """Whether this UAV may still become ready to decide ``stamp_s``: flying, commanding, with
        a goal, and not yet answered that stamp."""
        return (self.own_outcome is Outcome.FLYING and self.watchdog.live
                and self.view.goal is not None and self.sync.owes(stamp_s))

    def answer(self, ready: Ready, command: np.ndarray | Exception) -> None:
        """Send the command for a taken stamp; a policy that failed (``command`` its exception)
        makes it a hold."""
        if isinstance(command, Exception):
            self.port.report("policy", f"policy {self.decider.variant} failed ({command}): holding")
            command = np.zeros(2)
        self.sync.answered(ready.stamp_s, self.port.send(ready.stamp_s, command))
        self.health.decided(self.wall() - ready.since)
        if not self.start_up.commanded:  # how long a (re)started node takes to command its UAV
            self.port.info(self.start_up.first_command(self.ns, self.process_age()))

    def hold(self) -> None:
        """Zero velocity now: the safe command when the own state cannot be trusted."""
        self.port.send(max(self.port.now_s(), 0.0), (0.0, 0.0))

    def restart(self) -> None:
        """A new mission or a restarted clock: forget peers, filters and answers."""
        if self.batcher is not None:
            self.batcher.release(self)
        self.view.reset()
        self.decider.reset()
        self.sync.reset()
        self.sinr_fallback.reset()
