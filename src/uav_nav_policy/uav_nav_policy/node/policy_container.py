"""``ros2 run uav_nav_policy policy_container --ros-args -p uavs:="[0, 1, 2]" ...``: several policy nodes.

Hosts one ``PolicyNode`` per listed UAV in one process, as a ROS component container does: each
is its own node (``/uav<i>/policy_node``) with its own namespace, parameters, publishers,
subscriptions (goal, SINR, GBSs) and decision state. What they share is the process (one import
of numpy / torch / rclpy, one executor) and, like intra-process communication in a component
container, the fleet-wide inputs (``InputHub``): the container holds one subscription per
``/uav<j>/odom`` topic and hands every validated message to each hosted node (as its own state
or as a peer's), so N hosted nodes cost N odometry callbacks per step instead of N², and one
``/world/outcomes`` subscription whose table is parsed once for all of them.

Decisions are batched too (``DecisionBatch``): a hosted node ready to decide a stamp freezes its
observation and waits until every other hosted node that is still flying is ready for that stamp
(or has answered it), or at most ``batch_window`` wall seconds, and then they all decide in one
batched policy call (``batch_decider``); each UAV keeps its own filter and decides on its own
observation only, with the commands it would get alone. A node's next own odometry, or a restart,
runs a batch it is in at once. The container warms the batched call up once at start-up, and
spreads its nodes' once-a-period ``/diagnostics`` reports over the period.

Parameters given with ``-p`` or ``--params-file`` apply to every hosted node (a params file may
also target one node by its full name, ``/uav3/policy_node``). The container's own parameters:
``uavs`` (the UAV indices to host), ``discovery_period`` and ``batch_window``.
"""

from __future__ import annotations

import sys

from uav_interfaces.msg import FleetOutcomes
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from uav_msgs_py import params, qos, topics
from uav_msgs_py.node_main import (ScanBackoff, declare_executor, declare_scan_backoff, run_nodes,
                                   uav_odometry_topics)
from uav_msgs_py.observation import Observation
from uav_msgs_py.origins import OdomOrigins
from uav_msgs_py.validation import Throttle
from uav_msgs_py.odometry import OdomState
from uav_nav_policy.node.batch_decider import decide_together
from uav_nav_policy.node.decision_inputs import Ready, observe_rows, warm_up
from uav_nav_policy.node.policy_core import PolicyCore
from uav_nav_policy.node.policy_node import PolicyNode, read_outcomes


def _uav_list(value) -> str | None:
    ids = list(value)
    if not ids or not all(isinstance(i, int) and not isinstance(i, bool) and i >= 0 for i in ids):
        return "must be a non-empty list of UAV indices >= 0"
    return None if len(set(ids)) == len(ids) else "lists a UAV twice"


class InputHub:
    """One subscription per UAV odometry topic, and one to the outcomes table, in the process,
    fanned out to the hosted nodes."""

    def __init__(self, host: Node, scans: ScanBackoff):
        self.host = host
        self.scans = scans
        self.nodes: dict[int, PolicyNode] = {}
        self.subs: dict[int, object] = {}
        self.throttle = Throttle(host.get_logger().warning)
        host.throttle = self.throttle  # run_nodes logs each node's refusal counts at exit
        self.origins = OdomOrigins(host, self.throttle)
        host.create_timer(scans.period_s, self.discover, clock=Clock(clock_type=ClockType.STEADY_TIME))
        host.create_subscription(FleetOutcomes, topics.OUTCOMES, self.on_outcomes, qos.LATCHED)

    def register(self, node: PolicyNode) -> None:
        self.nodes[node.core.own_id] = node

    def discover(self) -> None:
        """Subscribe to every UAV odometry topic in the graph when a scan is due, and to every
        hosted UAV's own even before it appears."""
        for node in self.nodes.values():
            node.refresh_sinr_source()
        if not self.scans.due():
            return
        wanted = uav_odometry_topics(self.host)
        for i in self.nodes:
            wanted.setdefault(i, topics.uav_topic(i, topics.ODOM))
        found = {j: topic for j, topic in wanted.items() if j not in self.subs}
        for j, topic in found.items():
            self.subs[j] = self.host.create_subscription(
                Odometry, topic, lambda msg, j=j: self.on_odom(j, msg), qos.SENSOR_SUB, raw=True)
            self.origins.watch(j)
            for node in self.nodes.values():
                node.core.view.add_known(j)
        self.scans.scanned(len(found), len(self.subs) - len(self.nodes))  # peers: not the hosted

    def on_outcomes(self, msg: FleetOutcomes) -> None:
        """Parse the table once; every hosted node applies it (each keeps its own newest stamp)."""
        table = read_outcomes(msg, self.throttle)
        if table is None:
            return
        for node in self.nodes.values():
            node.core.on_outcome_table(*table)

    def on_odom(self, j: int, msg: bytes) -> None:
        """Validate once (with UAV j's node if hosted here, else any), hand to every node."""
        ns = topics.uav_ns(j)
        checker = self.nodes.get(j) or next(iter(self.nodes.values()))
        state = checker.state_of(msg, ns, f"{ns}/odom")
        for i, node in self.nodes.items():
            if i == j:
                node.core.on_own_state(state)
            elif isinstance(state, OdomState):
                node.core.on_peer_state(j, state)


class DecisionBatch:
    """The hosted nodes' ready decisions (their cores'), run together once nobody else hosted owes
    the stamp."""

    def __init__(self, host: Node, window: float):
        self.cores: list[PolicyCore] = []
        self.entries: dict[int, tuple[PolicyCore, Ready]] = {}
        self.timer = host.create_timer(window, self.flush, clock=Clock(clock_type=ClockType.STEADY_TIME),
                                       autostart=False)

    def register(self, core: PolicyCore) -> None:
        self.cores.append(core)

    def add(self, core: PolicyCore, ready: Ready) -> None:
        """Hold a core's ready decision; run the batch if no other hosted core owes its stamp."""
        self.entries[core.own_id] = (core, ready)
        if self.timer.is_canceled():
            self.timer.reset()
        if not any(c.owes(ready.stamp_s) for c in self.cores if c.own_id not in self.entries):
            self.flush()

    def release(self, core: PolicyCore) -> None:
        """Run the batch now if it holds this core's decision."""
        if core.own_id in self.entries:
            self.flush()

    def flush(self) -> None:
        """Build the held decisions' observations together (one call per observation setting)
        and decide them in one batched call."""
        self.timer.cancel()
        entries, self.entries = list(self.entries.values()), {}
        if not entries:
            return
        groups: dict[tuple, list[int]] = {}
        for i, (core, _) in enumerate(entries):
            groups.setdefault(core.observation_key(), []).append(i)
        observations: list[Observation | None] = [None] * len(entries)
        for members in groups.values():
            for i, obs in zip(members, observe_rows([entries[i] for i in members])):
                observations[i] = obs
        kept = [(entry, obs) for entry, obs in zip(entries, observations) if obs is not None]
        commands = decide_together([core.decider for (core, _), _ in kept], [obs for _, obs in kept])
        for ((core, ready), _), command in zip(kept, commands):
            core.answer(ready, command)


def main(argv: list[str] | None = None) -> int:
    def build() -> list[Node]:
        host = Node("policy_container")
        ids = params.declare(host, "uavs", [0], "UAV indices to host (one policy node each)", _uav_list,
                             fatal=True)
        scans = declare_scan_backoff(host, 0.5, "UAVs")
        window = params.declare(host, "batch_window", 0.01, "wall s a ready decision waits for the "
                                "other hosted nodes' to run batched with them", params.positive)
        declare_executor(host)
        hub = InputHub(host, scans)
        batch = DecisionBatch(host, window)
        nodes: list[Node] = [host] + [PolicyNode(namespace=f"/uav{i}", input_hub=hub, batcher=batch)
                                      for i in ids]
        hosted = nodes[1:]
        for k, node in enumerate(hosted):
            batch.register(node.core)
            node.health_reports.start(node.health_reports.period_s * (k + 1) / len(ids))
        warm_up([node.core for node in hosted], host.get_logger().warning)
        hub.discover()
        host.get_logger().info(f"hosting {len(ids)} policy nodes: {', '.join(f'uav{i}' for i in ids)}")
        return nodes

    return run_nodes(build, argv)


if __name__ == "__main__":
    sys.exit(main())
