"""``ros2 run uav_nav_policy policy_node --ros-args -r __ns:=/uav<i>``: one UAV's decentralised policy.

A thin adapter over pure cores: ``FleetView`` (what the UAV knows, from topics), ``DecisionSync``
(when to decide), ``OdometryWatchdog``, ``StartUpLog`` and ``Decider`` (the policy); its
parameters are declared in ``policy_params``.
Inputs: its own ``odom``, ``goal`` (latched) and ``sinr``; every other UAV's ``/uav<j>/odom``, found
in the ROS graph (no list of peers is given); ``/gbs`` (latched; the scenario's active GBSs until
it arrives) and ``/world/outcomes`` (latched; finished UAVs are not waited for or observed).
Output: ``cmd_vel`` (TwistStamped in ``map``, stamped with the odometry stamp it answers) and, once
a second, the UAV's navigation status on ``/diagnostics`` (link level, outcome, peers tracked,
decision latency; ``health.py``). The node publishes nothing another policy reads and imports
nothing from the simulator.

Each own odometry message starts a decision. It runs once every peer that could be within
sensing range and the SINR stream (if a publisher exists) have reported for that stamp, or after
``sync_timeout`` wall seconds; peers silent at a deadline are not waited for again until they
report. A repeated stamp (the lockstep simulator re-sending) gets the same command again.

Bad input (NaN/inf, unknown frames, stamps more than ``max_future`` ahead of or ``max_age``
behind the node clock) is logged (throttled) and ignored; bad own odometry also sends a hold
(zero velocity). A missing SINR stream makes the policy run on its SINR prediction, as logged.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from uav_interfaces.msg import FleetOutcomes, SinrMeasurement
from uav_msgs_py import frames, incoming, outgoing, qos, topics
from uav_msgs_py.node_main import clock_now_s, process_age_s, run_nodes
from uav_msgs_py.observation import Observation
from uav_msgs_py.origins import OdomOrigins
from uav_msgs_py.outcomes import Outcome
from uav_msgs_py.validation import BadMessage, Throttle, check_stamp
from uav_msgs_py.odometry import OdomState
from uav_nav_policy.node.batch_decider import decide_together
from uav_nav_policy.node.decision_sync import STAMP_EPS, DecisionSync, Next, OwnStamp
from uav_nav_policy.node.decider import Decider
from uav_nav_policy.node.decision_inputs import Ready, Refused, observe_rows, read_outcomes, warm_up
from uav_nav_policy.node.fleet_view import FleetView, ViewSnapshot, made_up_snapshot, observe_together
from uav_nav_policy.node.health import NavigationHealth
from uav_nav_policy.node.health_reports import HealthReports
from uav_nav_policy.node.policy_params import declare_policy_params
from uav_nav_policy.node.peer_discovery import PeerDiscovery
from uav_nav_policy.node.sinr_fallback import SinrFallback
from uav_nav_policy.node.start_up import StartUpLog
from uav_nav_policy.node.watchdog import OdometryWatchdog


class PolicyNode(Node):
    def __init__(self, namespace: str | None = None, input_hub=None, batcher=None, **kwargs):
        """``input_hub`` (a policy_container's): feeds this node every UAV's validated
        odometry and the outcomes table from one shared subscription per topic instead of its own;
        ``batcher`` (a container's ``DecisionBatch``): runs its ready decisions batched with the
        other hosted nodes'."""
        super().__init__(topics.POLICY_NODE, namespace=namespace, **kwargs)
        self.ns = self.get_namespace().strip("/")
        own = topics.parse_uav_ns(self.ns)
        if own is None:
            raise SystemExit(f"policy_node: must run in a UAV namespace uav<i> "
                             f"(--ros-args -r __ns:=/uav0), not {self.get_namespace()!r}")
        self.own_id = own
        self.batcher = batcher
        log = self.get_logger()
        self.throttle = Throttle(log.warning)
        p = declare_policy_params(self)
        self.params, self.scenario = p, p.scenario
        self.view = FleetView(own, p.scenario, p.sensing_range_m, p.neighbour_timeout, p.peer_timeout,
                              p.sinr_timeout)
        self.start_up = StartUpLog()
        self.decider = Decider(p.variant, p.model or None, p.scenario, p.fallback,
                               report=log.error if p.fallback else (lambda _text: None),
                               fleet_size=p.fleet_size, inference=p.inference,
                               trainable=p.online_learning)
        if self.decider.error is not None and not p.fallback:
            raise SystemExit(f"policy_node: parameter {'model' if p.model else 'variant'}: "
                             f"{self.decider.error}")
        if "torch" in sys.modules:
            sys.modules["torch"].set_num_threads(p.torch_threads)
        self.health = NavigationHealth(self.view)
        self.own_outcome = Outcome.FLYING
        self.watchdog = OdometryWatchdog(p.odom_timeout)
        self.outcomes_stamp = -math.inf        # stamp of the outcome table held
        self.learner = self._make_learner() if p.online_learning else None

        self.sinr_topic = topics.uav_topic(own, topics.SINR)
        self.sinr_fallback = SinrFallback(self.sinr_topic, p.sinr_timeout)
        self.cmd_pub = self.create_publisher(TwistStamped, topics.uav_topic(own, topics.CMD_VEL),
                                             qos.COMMAND)
        self.create_subscription(PoseStamped, topics.uav_topic(own, topics.GOAL), self.on_goal,
                                 qos.LATCHED)
        self.create_subscription(SinrMeasurement, self.sinr_topic, self.on_sinr, qos.SENSOR_SUB, raw=True)
        self.create_subscription(PoseArray, topics.GBS, self.on_gbs, qos.LATCHED)
        if input_hub is None:
            self.create_subscription(FleetOutcomes, topics.OUTCOMES, self.on_outcomes, qos.LATCHED)
        self.health_reports = HealthReports(self, self.ns, self.health, p.diagnostics_period, lambda: (
            self.now_s(), self.own_outcome, self.decider.variant, self.sinr_fallback.active))
        self.peers = PeerDiscovery(self, own, p.scans, self.on_peer_odom, self.found_peer)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.deadline = self.create_timer(p.sync_timeout, self.on_deadline, clock=wall, autostart=False)
        self.sync = DecisionSync(self.view.waiting_for, self.arm_deadline, self.deadline.cancel)
        self.origins = OdomOrigins(self, self.throttle) if input_hub is None else input_hub.origins
        if input_hub is None:
            self.origins.watch(own)
            self.create_subscription(Odometry, topics.uav_topic(own, topics.ODOM), self.on_own_odom,
                                     qos.SENSOR_SUB, raw=True)
            self.create_timer(p.scans.period_s, self.discover, clock=wall)
            self.discover()
        else:
            input_hub.register(self)
        if input_hub is None:  # a container staggers its hosted nodes' reports instead
            self.health_reports.start()
        self.create_timer(p.odom_timeout / 4, self.check_odometry, clock=wall)
        if self.learner is not None:
            self.create_timer(10.0, lambda: self.get_logger().info(self.learner.status()), clock=wall)
        # Last, once every subscription exists: DDS matches them and queues the latched goal,
        # the clock and the odometry while the warm-up runs (a restarted node's first route
        # imports scipy), so the first decision can follow as soon as the executor spins.
        warm_up([self])
        self.first_input("node built")
        log.info(f"{self.ns}: variant {self.decider.variant}"
                 + (f" (requested {p.variant})" if self.decider.variant != p.variant else "")
                 + f", scenario {p.scenario.name}, sensing range {p.sensing_range_m:g} m, "
                 f"inference {p.inference}"
                 + (", online SINR learning" if self.learner is not None else ""))

    # --- helpers -----------------------------------------------------------------------------
    def warm_up_snapshot(self) -> ViewSnapshot:
        return made_up_snapshot(self.own_id, self.scenario, self.view.sensing_range_m)

    def now_s(self) -> float:
        return clock_now_s(self)

    def first_input(self, what: str) -> None:
        """Note when ``what`` first arrived, for the first command's log line."""
        self.start_up.note(what, process_age_s())

    def state_of(self, msg: Odometry | bytes, namespace: str, what: str) -> OdomState | Refused:
        """Validated state of an odometry message (serialized, from a raw subscription: rclpy's
        conversion to a message object is the largest cost of a message), or why (reported) it
        must be ignored."""
        try:
            odom = incoming.odometry_to_state(msg, namespace, self.origins.table)
            check_stamp(odom.stamp_s, self.now_s(), self.params.max_future, self.params.max_age, what)
        except BadMessage as exc:
            self.throttle.report(what, f"{what}: ignored: {exc}")
            return Refused.NO_ORIGIN if isinstance(exc, incoming.UnknownOrigin) else Refused.BAD
        return odom

    def publish(self, stamp_s: float, velocity) -> bytes:
        """Send a command (serialized here: a third of the cost of building the message)."""
        msg = outgoing.to_bytes(outgoing.command(stamp_s, velocity, frames.MAP_FRAME))
        self.cmd_pub.publish(msg)
        return msg

    def hold(self) -> None:
        """Zero velocity now: the safe command when the own state cannot be trusted."""
        self.publish(max(self.now_s(), 0.0), (0.0, 0.0))

    # --- discovery ---------------------------------------------------------------------------
    def discover(self) -> None:
        """Scan for peers' odometry when due (not when a hub feeds us); whether the SINR has a
        publisher is checked on every tick."""
        self.refresh_sinr_source()
        self.peers.scan()

    def found_peer(self, j: int) -> None:
        self.origins.watch(j)
        self.view.add_known(j)

    def refresh_sinr_source(self) -> None:
        self.view.sinr_expected = self.params.wait_for_sinr and self.count_publishers(self.sinr_topic) > 0

    # --- callbacks ---------------------------------------------------------------------------
    def on_own_odom(self, msg: bytes) -> None:
        if not self.start_up.commanded and self.now_s() > 0.0:  # for the first command's log line only
            self.first_input("clock")
        self.on_own_state(self.state_of(msg, self.ns, f"{self.ns}/odom"))

    def on_peer_odom(self, j: int, ns: str, msg: bytes) -> None:
        state = self.state_of(msg, ns, f"{ns}/odom")
        if isinstance(state, OdomState):
            self.on_peer_state(j, state)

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
        silence = self.watchdog.arrived(time.monotonic())
        if silence is not None:
            self.get_logger().warning(f"odometry on /{self.ns}/odom is back after {silence:.1f} s: "
                                      "commanding again")
        self.first_input("own odometry")
        t = state.stamp_s
        verdict = self.sync.classify(t, self.now_s(), self.params.max_age)
        if verdict is OwnStamp.REPEAT:
            self.cmd_pub.publish(self.sync.last[1])  # the simulator re-sent this step
            return
        if verdict is OwnStamp.STALE:
            return  # an old or reordered message, or the pending stamp again
        if verdict is OwnStamp.CLOCK_BACK:
            self.get_logger().warning(f"clock went back from {self.sync.last[0]:.2f} s: restarting")
            self.restart()
        self.view.set_own(state)
        if self.learner is not None:
            self.learner.offer(self.view.own, self.view.gbs_xy)
        self.sync.begin(t, time.monotonic())
        self.try_decide()

    def on_peer_state(self, j: int, state: OdomState) -> None:
        self.first_input("peer odometry")
        self.view.set_peer(j, state)
        if self.sync.heard(j, state.stamp_s):
            self.try_decide()

    def on_goal(self, msg: PoseStamped) -> None:
        try:
            goal = incoming.goal_from_msg(msg)
        except BadMessage as exc:
            self.throttle.report("goal", f"{self.ns}/goal: ignored: {exc}")
            return
        if self.view.goal is not None and not np.allclose(goal, self.view.goal):
            self.get_logger().info(f"new goal ({goal[0]:.1f}, {goal[1]:.1f}): a new mission, "
                                   "forgetting the last one's peers and filters")
            self.restart()
        self.view.goal = goal
        self.first_input("goal")
        self.try_decide()

    def on_sinr(self, msg: bytes) -> None:
        try:
            reading = incoming.sinr_from_msg(msg)
            check_stamp(reading.stamp_s, self.now_s(), self.params.max_future, self.params.max_age, "sinr")
        except BadMessage as exc:
            self.throttle.report("sinr", f"{self.sinr_topic}: ignored: {exc}")
            return
        self.view.set_sinr(reading.stamp_s, reading.sinr_db)
        self.first_input("sinr")
        if self.learner is not None:
            self.learner.offer(self.view.own, self.view.gbs_xy, reading)
        if self.sync.heard("sinr", reading.stamp_s):
            self.try_decide()

    def on_gbs(self, msg: PoseArray) -> None:
        try:
            xy = incoming.gbs_from_msg(msg)
            if len(xy) < self.scenario.radio.observed_gbs:
                raise BadMessage(f"{len(xy)} GBSs, the policy observes {self.scenario.radio.observed_gbs}")
        except BadMessage as exc:
            self.throttle.report("gbs", f"{topics.GBS}: ignored: {exc}")
            return
        self.view.gbs_xy = xy
        self.view.gbs_from_topic = True

    def on_outcomes(self, msg: FleetOutcomes) -> None:
        table = read_outcomes(msg, self.throttle)
        if table is not None:
            self.on_outcome_table(*table)

    def on_outcome_table(self, stamp: float, rows: dict) -> None:
        """A parsed ``/world/outcomes`` table: departed peers, the own outcome, a pending decision."""
        if stamp < self.outcomes_stamp <= self.now_s() + STAMP_EPS:
            # an older table re-sent or reordered (after a clock restart, a new run's is kept)
            self.throttle.report("outcomes", f"{topics.OUTCOMES}: ignored: outcomes: table of "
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

    def arm_deadline(self) -> None:
        if self.deadline.is_canceled():
            self.deadline.reset()

    def on_deadline(self) -> None:
        self.deadline.cancel()
        if self.sync.pending is None or self.view.goal is None:
            return
        missing = self.sync.missing()
        if missing:
            self.view.give_up(missing)
            names = ", ".join(str(w) if w == "sinr" else topics.uav_ns(int(w))
                              for w in sorted(missing, key=str))
            self.throttle.report("sync", f"decided at t = {self.sync.pending:.2f} s without data from {names}")
        self.decide()

    # --- decisions ---------------------------------------------------------------------------
    def try_decide(self) -> None:
        """Decide for the pending stamp once nothing it waits for is missing (and a goal is known).

        What a stamp waits for is computed once (FleetView.waiting_for) and shrinks as the data
        arrives (DecisionSync), so a message costs O(1) here, not a scan of the fleet.
        """
        step = self.sync.next(has_goal=self.view.goal is not None)
        if step is Next.GOAL:
            self.throttle.report("no-goal", f"no goal on {self.ns}/goal yet: holding")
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

    def observe(self, snapshots: list[ViewSnapshot]) -> Observation:
        """The (R, 1) observations of these snapshots (this node's scenario and sensing range)."""
        return observe_together(self.scenario, self.view.sensing_range_m, snapshots)

    def observation_key(self) -> tuple:
        """Nodes with equal keys build observations alike (``observe`` of one serves them all)."""
        sc = self.scenario
        return sc.name, sc.uav, sc.timing, sc.radio.observed_gbs, self.view.sensing_range_m

    def cannot_observe(self, stamp_s: float, exc: Exception) -> None:
        """The observation for ``stamp_s`` cannot be built: reported, and the UAV holds."""
        self.throttle.report("observation", f"cannot build the observation ({exc!r}): holding")
        self.sync.answered(stamp_s, self.publish(stamp_s, (0.0, 0.0)))

    def owes(self, stamp_s: float) -> bool:
        """Whether this node may still become ready to decide ``stamp_s``: flying, commanding, with a
        goal, and not yet answered that stamp."""
        return (self.own_outcome is Outcome.FLYING and self.watchdog.live
                and self.view.goal is not None and self.sync.owes(stamp_s))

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
        if said is not None and said[0] == "warning":  # one call site per severity (rclpy's rule)
            self.get_logger().warning(said[1])
        elif said is not None:
            self.get_logger().info(said[1])
        return Ready(t, snapshot, since)

    def answer(self, ready: Ready, command: np.ndarray | Exception) -> None:
        """Publish the command for a taken stamp; a policy that failed (``command`` its
        exception) makes it a hold."""
        if isinstance(command, Exception):
            self.throttle.report("policy", f"policy {self.decider.variant} failed ({command}): holding")
            command = np.zeros(2)
        self.sync.answered(ready.stamp_s, self.publish(ready.stamp_s, command))
        self.health.decided(time.monotonic() - ready.since)
        line = self.start_up.first_command(self.ns, process_age_s())
        if line is not None:  # how long a (re)started node takes to command its UAV
            self.get_logger().info(line)

    def check_odometry(self) -> None:
        """Own odometry silent for ``odom_timeout`` while flying: reported once, the pending
        decision dropped, no command until it returns."""
        silent = self.watchdog.check(time.monotonic(), self.own_outcome is Outcome.FLYING)
        if silent is not None:
            self.sync.drop()
            self.get_logger().error(f"no odometry on /{self.ns}/odom for {silent:.1f} s: the "
                                    "simulator or flight controller is gone; not commanding until "
                                    "it returns")

    def restart(self) -> None:
        if self.batcher is not None:
            self.batcher.release(self)
        self.view.reset()
        self.decider.reset()
        self.sync.reset()
        self.sinr_fallback.reset()

    def _make_learner(self):
        from uav_nav_policy.node.online_sinr import OnlineSinrLearner

        learner = OnlineSinrLearner.for_policy(self.decider.policy, self.scenario,
                                               report=self.get_logger().warning)
        if learner is None:
            self.get_logger().error(f"online_sinr_learning: variant {self.decider.variant} has no "
                                    "SINR network to learn; ignored")
        return learner

    def destroy_node(self):
        if self.learner is not None:
            self.get_logger().info(self.learner.status())
            self.learner.close()
        return super().destroy_node()


def main(argv: list[str] | None = None) -> int:
    return run_nodes(lambda: [PolicyNode()], argv)


if __name__ == "__main__":
    sys.exit(main())
