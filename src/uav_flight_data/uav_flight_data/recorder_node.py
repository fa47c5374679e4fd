"""``flight_recorder``: record the stack's topics into a rosbag2 bag (MCAP) (ROS adapter).

    ros2 run uav_flight_data flight_recorder --ros-args -p output:=runs/bag -p topics:='^/uav'
    flight_recorder --output runs/bag [--topics REGEX] [--ros-args ...]
    flight_recorder --reindex runs/bag          # rebuild a bag left by a killed recorder

Every ``discovery_period`` it scans the graph and subscribes (raw: the CDR bytes go straight into
the bag) to each selected topic that has publishers, with a QoS that matches them: reliable and
transient local where every publisher offers it, so latched topics published before it started
are recorded too. ``/tf`` and ``/tf_static`` are built from the odometry (and published live where
``tf2_msgs`` imports). SIGINT and SIGTERM close the bag with its metadata.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from uav_flight_data.qos_map import bag_qos, subscription_qos
from uav_flight_data.recorder import TF_QOS, Recorder, RecorderError, known_type
from uav_flight_data.reindex import RecoveryError, recover
from uav_flight_data.transforms import TF_STATIC
from uav_msgs_py import params, topics
from uav_msgs_py.node_main import declare_executor, run_nodes


def message_class(msgtype: str):
    """The Python class of ``pkg/msg/Name`` (None when its package does not import here)."""
    package, _, name = msgtype.split("/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError):
        return None


def _rclpy_qos(depth: int, reliable: bool, latched: bool) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class FlightRecorder(Node):
    """The ROS side of ``Recorder``: graph discovery, raw subscriptions, flushing, clean close."""

    def __init__(self, overrides: list[Parameter] | None = None):
        super().__init__("flight_recorder", parameter_overrides=overrides or [])
        declare_executor(self)
        pattern = params.declare(self, "topics", "", "regex (re.search) of the topics to record; '' = all")
        output = params.declare(self, "output", "", "bag directory to create ('' = rosbag2_<date-time>)")
        period = params.declare(self, "discovery_period", 0.1, "wall s between ROS graph scans",
                                params.positive)
        flush = params.declare(self, "flush_period", 1.0, "wall s between chunk flushes (a crash "
                               "loses at most this much)", params.positive)
        tags = params.declare(self, "custom_data", [""], "KEY=VALUE strings for the bag's custom_data")
        self.commands_first = params.declare(
            self, "odometry_after_commands", False, "subscribe to /uav<i>/odom only once /uav<i>/cmd_vel "
            "is recorded: a simulator waiting for this odometry subscription then waits for that too")
        self.first_topics = [t for t in params.declare(
            self, "odometry_after_topics", [""], "subscribe to any /uav<i>/odom only once these topics "
            "are recorded (the launcher: the cellular node's): the simulator's wait then covers them")
            if t]
        hold = params.declare(self, "odometry_hold_s", 60.0, "wall s odometry_after_commands and "
                              "odometry_after_topics wait at most", params.positive)
        self.hold_until = time.monotonic() + hold
        custom = dict(tag.split("=", 1) for tag in tags if "=" in tag)
        output = output or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
        try:
            self.recorder = Recorder(output, pattern, custom_data=custom)
        except RecorderError as exc:
            raise SystemExit(f"flight_recorder: error: {exc}") from None
        self.subs: dict[str, object] = {}
        self.refused: set[str] = set()
        tf_class = message_class("tf2_msgs/msg/TFMessage")
        self.live = {} if tf_class is None else {
            topic: self.create_publisher(tf_class, topic, _rclpy_qos(q.depth, True, topic == TF_STATIC))
            for topic, q in TF_QOS.items()}
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(period, self.discover, clock=wall)
        self.create_timer(flush, self.recorder.flush, clock=wall)
        self.get_logger().info(f"recording {'every topic' if not pattern else repr(pattern)} into "
                               f"{self.recorder.path} (rosbag2 v9, MCAP)"
                               + ("; /tf published live" if self.live else ""))
        self.discover()

    def discover(self) -> None:
        """Subscribe to every selected topic with publishers that is not recorded yet."""
        try:
            self._scan()
        except Exception:  # noqa: BLE001 - a signal shut the context down mid-scan: stopping anyway
            if self.context.ok():
                raise

    def _scan(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subs or topic in self.refused or not self.recorder.selected(topic) \
                    or self._holding(topic):
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            msgtype = known_type(types)
            cls = message_class(msgtype) if msgtype else None
            if cls is None:
                self.refused.add(topic)
                why = "does not import" if msgtype else "not in the typestore"
                self.get_logger().warning(f"{topic}: not recorded: type {', '.join(types)} {why}")
                continue
            offered = [bag_qos(i.qos_profile) for i in infos if i.topic_type == msgtype]
            want = subscription_qos(offered)
            self.recorder.add_topic(topic, msgtype, offered)
            self.subs[topic] = self.create_subscription(
                cls, topic, lambda data, topic=topic: self.on_message(topic, data),
                _rclpy_qos(want.depth, want.reliable, want.transient_local), raw=True)
            self.get_logger().info(f"recording {topic} ({msgtype}, "
                                   f"{'reliable' if want.reliable else 'best effort'}"
                                   f"{', transient local' if want.transient_local else ''})")

    def _holding(self, topic: str) -> bool:
        """Whether ``topic`` is a UAV's odometry held back until its commands and the
        ``odometry_after_topics`` are recorded (DDS may discover a publisher seconds late, a
        participant of a process started under load more; the simulator's wait then covers it)."""
        uav = topics.parse_uav_topic(topic, topics.ODOM)
        if uav is None or time.monotonic() > self.hold_until:
            return False
        first = list(self.first_topics)
        if self.commands_first:
            first.append(topics.uav_topic(uav, topics.CMD_VEL))
        return any(self.recorder.selected(t) and t not in self.subs for t in first)

    def on_message(self, topic: str, data: bytes) -> None:
        for tf_topic, raw in self.recorder.write(topic, data, self.get_clock().now().nanoseconds):
            if tf_topic in self.live:
                self.live[tf_topic].publish(raw)

    def destroy_node(self) -> None:
        """Close the bag first (summary, metadata.yaml): tearing rclpy down may stall."""
        if not self.recorder.closed:
            self.recorder.close()
            counts = self.recorder.counts()
            print(f"flight_recorder: {sum(counts.values())} messages on {len(counts)} topics "
                  f"written to {self.recorder.path}", file=sys.stderr, flush=True)
        super().destroy_node()


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="flight_recorder",
                                description="Record the ROS graph's topics into a rosbag2 bag (MCAP).",
                                epilog="Arguments after --ros-args go to ROS (parameters topics, output, "
                                       "discovery_period, flush_period, custom_data, "
                                       "odometry_after_commands, odometry_after_topics, odometry_hold_s). See docs/recording.md.")
    p.add_argument("--topics", metavar="REGEX",
                   help="regex (re.search) of the topics to record (default: all)")
    p.add_argument("--output", "-o", metavar="DIR",
                   help="bag directory to create (default: rosbag2_<date-time>)")
    p.add_argument("--reindex", metavar="BAG", help="rebuild the summary and metadata.yaml of a bag "
                                                     "whose recorder was killed, then exit")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    own = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    args = build_parser().parse_args(own)
    if args.reindex:
        try:
            done = recover(args.reindex)
        except (RecoveryError, OSError) as exc:
            print(f"flight_recorder: error: {exc}", file=sys.stderr)
            return 2
        print(f"flight_recorder: {args.reindex}: {done.messages} messages on {done.topics} topics "
              f"recovered ({done.dropped_bytes} bytes of incomplete tail dropped"
              + (f"; not rewritten: {', '.join(done.skipped_topics)}" if done.skipped_topics else "") + ")")
        return 0
    overrides = [Parameter(name, value=value) for name, value in
                 (("topics", args.topics), ("output", args.output)) if value is not None]
    return run_nodes(lambda: [FlightRecorder(overrides)])


if __name__ == "__main__":
    sys.exit(main())
