#!/usr/bin/env python3
"""CPU a node spends per odometry message it publishes and receives, by how it reads them.

    .venv/bin/python scripts/bench_messages.py [--messages 3000]

One process, one publisher and one subscriber of ``/bench/odom`` over Fast DDS (this
project's QoS, an EventsExecutor), the simulator's odometry message. Three ways to receive it:
``object`` (rclpy builds the Odometry message: what a plain subscription does), ``raw`` (the
serialized bytes only, as a raw subscription hands them over) and ``raw + read`` (those bytes
read by ``incoming.odometry_to_state`` through ``uav_msgs_py.cdr``, what the nodes do). Prints
the process CPU per message (publish and receive together) for each, and the cost of building
the message against serialising its fields directly (``outgoing.to_msg`` vs ``outgoing.to_bytes``
of the same ``outgoing.odometry`` fields).
"""

from __future__ import annotations

import argparse
import time
import timeit

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from uav_msgs_py import incoming, outgoing, qos

ARGS = ("uav3", 12.5, np.array([100.0, 200.0]), 100.0, 0.3, np.array([3.0, 1.0]), 0.2)


def cpu_per_message(mode: str, count: int) -> float:
    """Process CPU seconds per message published and received, subscription read as ``mode``."""
    node = Node(f"bench_messages_{mode.replace(' ', '_').replace('+', 'and')}")
    publisher = node.create_publisher(Odometry, "/bench/odom", qos.SENSOR_PUB)
    got = [0]

    def on_message(msg) -> None:
        if mode == "raw + read":
            incoming.odometry_to_state(msg, "uav3")
        got[0] += 1

    node.create_subscription(Odometry, "/bench/odom", on_message, qos.SENSOR_SUB, raw=mode != "object")
    executor = EventsExecutor()
    executor.add_node(node)
    fields = outgoing.odometry(*ARGS)
    message = outgoing.to_msg(fields) if mode == "object" else outgoing.to_bytes(fields)
    deadline = time.monotonic() + 2.0  # let the two endpoints match
    while time.monotonic() < deadline and publisher.get_subscription_count() < 1:
        executor.spin_once(timeout_sec=0.05)
    started = time.process_time()
    for k in range(count):
        publisher.publish(message)
        while got[0] < k - 2:  # keep at most a few in flight (the history depth is 10)
            executor.spin_once(timeout_sec=0.01)
    while got[0] < count - 10:
        executor.spin_once(timeout_sec=0.05)
    spent = (time.process_time() - started) / count
    executor.shutdown()
    node.destroy_node()
    return spent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--messages", type=int, default=3000)
    args = parser.parse_args()
    rclpy.init()
    for mode in ("object", "raw", "raw + read"):
        print(f"publish + receive, {mode:<10}: {cpu_per_message(mode, args.messages) * 1e6:6.1f} µs CPU a message")
    rclpy.shutdown()
    for name, write in (("to_msg", outgoing.to_msg), ("to_bytes", outgoing.to_bytes)):
        per = timeit.timeit(lambda: write(outgoing.odometry(*ARGS)), number=20000) / 20000
        print(f"odometry fields, {name:<8}: {per * 1e6:5.1f} µs a message")


if __name__ == "__main__":
    main()
