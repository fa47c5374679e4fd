"""Where each UAV's ``<ns>/odom`` frame starts in ``map``, as heard on ``/<ns>/odom_origin`` (ROS).

The latched origin topic stands in for ``/tf_static`` (tf2_msgs is not always installed): a node
reading odometry posed in ``<ns>/odom`` watches that UAV's origin and passes ``table`` to
``incoming.odometry_to_state``.
"""

from __future__ import annotations

from geometry_msgs.msg import TransformStamped
from rclpy.node import Node

from uav_msgs_py import frames, incoming, qos, topics
from uav_msgs_py.validation import BadMessage, Throttle


class OdomOrigins:
    """The odom-frame origins one node knows, keyed by frame id (``uav3/odom``)."""

    def __init__(self, node: Node, throttle: Throttle):
        self.node = node
        self.throttle = throttle
        self.table: dict[str, tuple[float, float, float]] = {}
        self._subs: dict[int, object] = {}

    def watch(self, index: int) -> None:
        """Subscribe (once) to UAV ``index``'s latched origin."""
        if index not in self._subs:
            self._subs[index] = self.node.create_subscription(
                TransformStamped, topics.uav_topic(index, topics.ODOM_ORIGIN),
                lambda msg, index=index: self.on_origin(index, msg), qos.LATCHED)

    def on_origin(self, index: int, msg: TransformStamped) -> None:
        topic = topics.uav_topic(index, topics.ODOM_ORIGIN)
        try:
            frame, origin = incoming.odom_origin_from_msg(msg)
            if frame != frames.odom_frame(index):
                raise BadMessage(f"child frame {frame!r} on {topic} (expected {frames.odom_frame(index)!r})")
        except BadMessage as exc:
            self.throttle.report(f"origin{index}", f"{topic}: ignored: {exc}")
            return
        if self.table.get(frame) != origin and any(origin):  # the identity is no news
            self.node.get_logger().info(f"{frame} starts at ({origin[0]:.2f}, {origin[1]:.2f}, "
                                        f"{origin[2]:.2f}) m in map")
        self.table[frame] = origin
