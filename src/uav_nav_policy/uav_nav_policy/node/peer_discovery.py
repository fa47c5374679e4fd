"""How a policy node finds the fleet (ROS adapter): every ``/uav<j>/odom`` in the ROS graph gets a
raw subscription, on scans that back off while nothing new appears; no list of peers is given."""

from __future__ import annotations

from typing import Callable

from nav_msgs.msg import Odometry
from rclpy.node import Node

from uav_msgs_py import qos, topics
from uav_msgs_py.node_main import ScanBackoff, uav_odometry_topics


class PeerDiscovery:
    """The peers' odometry subscriptions of one policy node."""

    def __init__(self, node: Node, own_id: int, scans: ScanBackoff,
                 on_peer: Callable[[int, str, bytes], None], found: Callable[[int], None]):
        self.node, self.own_id, self.scans = node, own_id, scans
        self.on_peer, self.found = on_peer, found
        self.subscriptions: dict[int, object] = {}

    def scan(self) -> None:
        """Subscribe to every UAV odometry topic in the graph not subscribed yet, when a scan is due."""
        if not self.scans.due():
            return
        new = {j: topic for j, topic in uav_odometry_topics(self.node).items()
               if j != self.own_id and j not in self.subscriptions}
        for j, topic in new.items():
            ns = topics.uav_ns(j)
            self.subscriptions[j] = self.node.create_subscription(
                Odometry, topic, lambda msg, j=j, ns=ns: self.on_peer(j, ns, msg), qos.SENSOR_SUB, raw=True)
            self.found(j)
        self.scans.scanned(len(new), len(self.subscriptions))
