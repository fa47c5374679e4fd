"""``ros2 run uav_nav_policy policy_node --ros-args -r __ns:=/uav<i>``: one UAV's decentralised policy.

A thin adapter over the pure ``PolicyCore`` (policy_core: what the UAV knows, when it decides,
what it commands): the node validates each message, hands it over, and is the core's port to
ROS (clock, publisher, deadline timer, log). Its parameters are declared in ``policy_params``.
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

import sys

from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from uav_interfaces.msg import FleetOutcomes, SinrMeasurement
from uav_msgs_py import frames, incoming, outgoing, qos, topics
from uav_msgs_py.node_main import clock_now_s, process_age_s, run_nodes
from uav_msgs_py.odometry import OdomState
from uav_msgs_py.origins import OdomOrigins
from uav_msgs_py.validation import BadMessage, Throttle, check_stamp
from uav_nav_policy.node.decider import Decider
from uav_nav_policy.node.decision_inputs import Refused, warm_up
from uav_nav_policy.node.health_reports import HealthReports
from uav_nav_policy.node.peer_discovery import PeerDiscovery
from uav_nav_policy.node.policy_core import Batcher, PolicyCore
from uav_nav_policy.node.policy_params import PolicyParams, declare_policy_params


class PolicyNode(Node):
    def __init__(self, namespace: str | None = None, input_hub=None, batcher: Batcher | None = None,
                 **kwargs):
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
        log = self.get_logger()
        self.throttle = Throttle(log.warning)
        p = declare_policy_params(self)
        self.params = p
        decider = Decider(p.variant, p.model or None, p.scenario, p.fallback,
                          report=log.error if p.fallback else (lambda _text: None),
                          fleet_size=p.fleet_size, inference=p.inference, trainable=p.online_learning)
        if decider.error is not None and not p.fallback:
            raise SystemExit(f"policy_node: parameter {'model' if p.model else 'variant'}: {decider.error}")
        if "torch" in sys.modules:
            sys.modules["torch"].set_num_threads(p.torch_threads)
        self.learner = self._make_learner(decider, p) if p.online_learning else None
        self.core = PolicyCore(own, p, decider, self, batcher, self.learner, process_age_s)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.deadline = self.create_timer(p.sync_timeout, self.core.on_deadline, clock=wall, autostart=False)

        self.sinr_topic = topics.uav_topic(own, topics.SINR)
        self.cmd_pub = self.create_publisher(TwistStamped, topics.uav_topic(own, topics.CMD_VEL),
                                             qos.COMMAND)
        self.create_subscription(PoseStamped, topics.uav_topic(own, topics.GOAL), self.on_goal,
                                 qos.LATCHED)
        self.create_subscription(SinrMeasurement, self.sinr_topic, self.on_sinr, qos.SENSOR_SUB, raw=True)
        self.create_subscription(PoseArray, topics.GBS, self.on_gbs, qos.LATCHED)
        core = self.core
        self.health_reports = HealthReports(self, self.ns, core.health, p.diagnostics_period, lambda: (
            self.now_s(), core.own_outcome, core.decider.variant, core.sinr_fallback.active))
        self.origins = OdomOrigins(self, self.throttle) if input_hub is None else input_hub.origins
        if input_hub is None:
            self.create_subscription(FleetOutcomes, topics.OUTCOMES, self.on_outcomes, qos.LATCHED)
            self.peers = PeerDiscovery(self, own, p.scans, self.on_peer_odom, self.found_peer)
            self.origins.watch(own)
            self.create_subscription(Odometry, topics.uav_topic(own, topics.ODOM), self.on_own_odom,
                                     qos.SENSOR_SUB, raw=True)
            self.create_timer(p.scans.period_s, self.discover, clock=wall)
            self.discover()
            self.health_reports.start()  # a container staggers its hosted nodes' reports instead
        else:
            input_hub.register(self)
        self.create_timer(p.odom_timeout / 4, core.check_odometry, clock=wall)
        if self.learner is not None:
            self.create_timer(10.0, lambda: self.get_logger().info(self.learner.status()), clock=wall)
        # Last, once every subscription exists: DDS matches them and queues the latched goal,
        # the clock and the odometry while the warm-up runs (a restarted node's first route
        # imports scipy), so the first decision can follow as soon as the executor spins.
        warm_up([core], log.warning)
        core.first_input("node built")
        log.info(f"{self.ns}: variant {decider.variant}"
                 + (f" (requested {p.variant})" if decider.variant != p.variant else "")
                 + f", scenario {p.scenario.name}, sensing range {p.sensing_range_m:g} m, "
                 f"inference {p.inference}"
                 + (", online SINR learning" if self.learner is not None else ""))

    # --- the core's port to ROS ----------------------------------------------------------------
    def now_s(self) -> float:
        return clock_now_s(self)

    def send(self, stamp_s: float, velocity) -> bytes:
        """Send a command (serialized here: a third of the cost of building the message)."""
        msg = outgoing.to_bytes(outgoing.command(stamp_s, velocity, frames.MAP_FRAME))
        self.cmd_pub.publish(msg)
        return msg

    def resend(self, command: bytes) -> None:
        self.cmd_pub.publish(command)

    def arm_deadline(self) -> None:
        if self.deadline.is_canceled():
            self.deadline.reset()

    def disarm_deadline(self) -> None:
        self.deadline.cancel()

    def info(self, text: str) -> None:
        self.get_logger().info(text)

    def warning(self, text: str) -> None:
        self.get_logger().warning(text)

    def error(self, text: str) -> None:
        self.get_logger().error(text)

    def report(self, key: str, text: str) -> None:
        self.throttle.report(key, text)

    # --- validation --------------------------------------------------------------------------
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

    # --- discovery ---------------------------------------------------------------------------
    def discover(self) -> None:
        """Scan for peers' odometry when due (not when a hub feeds us); whether the SINR has a
        publisher is checked on every tick."""
        self.refresh_sinr_source()
        self.peers.scan()

    def found_peer(self, j: int) -> None:
        self.origins.watch(j)
        self.core.view.add_known(j)

    def refresh_sinr_source(self) -> None:
        self.core.view.sinr_expected = self.params.wait_for_sinr and self.count_publishers(self.sinr_topic) > 0

    # --- callbacks ---------------------------------------------------------------------------
    def on_own_odom(self, msg: bytes) -> None:
        if not self.core.start_up.commanded and self.now_s() > 0.0:  # for the first command's log line
            self.core.first_input("clock")
        self.core.on_own_state(self.state_of(msg, self.ns, f"{self.ns}/odom"))

    def on_peer_odom(self, j: int, ns: str, msg: bytes) -> None:
        state = self.state_of(msg, ns, f"{ns}/odom")
        if isinstance(state, OdomState):
            self.core.on_peer_state(j, state)

    def on_goal(self, msg: PoseStamped) -> None:
        try:
            goal = incoming.goal_from_msg(msg)
        except BadMessage as exc:
            self.throttle.report("goal", f"{self.ns}/goal: ignored: {exc}")
            return
        self.core.on_goal(goal)

    def on_sinr(self, msg: bytes) -> None:
        try:
            reading = incoming.sinr_from_msg(msg)
            check_stamp(reading.stamp_s, self.now_s(), self.params.max_future, self.params.max_age, "sinr")
        except BadMessage as exc:
            self.throttle.report("sinr", f"{self.sinr_topic}: ignored: {exc}")
            return
        self.core.on_sinr(reading)

    def on_gbs(self, msg: PoseArray) -> None:
        observed = self.params.scenario.radio.observed_gbs
        try:
            xy = incoming.gbs_from_msg(msg)
            if len(xy) < observed:
                raise BadMessage(f"{len(xy)} GBSs, the policy observes {observed}")
        except BadMessage as exc:
            self.throttle.report("gbs", f"{topics.GBS}: ignored: {exc}")
            return
        self.core.on_gbs(xy)

    def on_outcomes(self, msg: FleetOutcomes) -> None:
        table = read_outcomes(msg, self.throttle)
        if table is not None:
            self.core.on_outcome_table(*table)

    # --- online learning ---------------------------------------------------------------------
    def _make_learner(self, decider: Decider, p: PolicyParams):
        from uav_nav_policy.node.online_sinr import OnlineSinrLearner

        learner = OnlineSinrLearner.for_policy(decider.policy, p.scenario, report=self.get_logger().warning)
        if learner is None:
            self.get_logger().error(f"online_sinr_learning: variant {decider.variant} has no "
                                    "SINR network to learn; ignored")
        return learner

    def destroy_node(self):
        if self.learner is not None:
            self.get_logger().info(self.learner.status())
            self.learner.close()
        return super().destroy_node()


def read_outcomes(msg: FleetOutcomes, throttle: Throttle) -> tuple[float, dict] | None:
    """The stamp and rows of a ``/world/outcomes`` table; None (reported) if it is refused."""
    try:
        return incoming.outcome_table(msg)
    except BadMessage as exc:
        throttle.report("outcomes", f"{topics.OUTCOMES}: ignored: {exc}")
        return None


def main(argv: list[str] | None = None) -> int:
    return run_nodes(lambda: [PolicyNode()], argv)


if __name__ == "__main__":
    sys.exit(main())
