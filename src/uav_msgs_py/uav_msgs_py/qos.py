"""QoS profiles of the contract, shared by every node (ROS-dependent). See docs/interfaces.md.

Compatibility rules this follows (DDS request-vs-offered): a best-effort subscriber matches both
reliable and best-effort publishers; a transient-local subscriber needs a transient-local
publisher, a volatile one matches both.

- ``SENSOR_SUB``: odometry and SINR subscribers. Best effort, volatile, keep last 10, so they also
  receive from best-effort sources (PX4's uXRCE-DDS bridge and MAVROS publish best effort).
- ``SENSOR_PUB``: odometry and SINR publishers. Reliable (matches reliable and best-effort
  subscribers alike: RViz, Foxglove, rosbag, the nodes here), volatile, keep last 10.
- ``COMMAND``: ``cmd_vel`` publishers and subscribers. Reliable, volatile, keep last 10.
- ``LATCHED``: static or slowly changing data (goals, GBSs, markers, coverage map, outcomes).
  Reliable, transient local, keep last 1: a late subscriber gets the latest message.
- ``CLOCK_PUB``: ``/clock``. Reliable, volatile, keep last 10 (rclpy's time source subscribes
  best effort, depth 1).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SENSOR_SUB = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)
SENSOR_PUB = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
CLOCK_PUB = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)

PROFILES = {"sensor_sub": SENSOR_SUB, "sensor_pub": SENSOR_PUB, "command": COMMAND,
            "latched": LATCHED, "clock_pub": CLOCK_PUB}
