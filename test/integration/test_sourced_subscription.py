"""The command gate's subscription under rclpy's EventsExecutor: a callback that raises is logged
with its traceback and the node goes on (the executor itself would end the process with SIGSEGV,
ros2/rclpy#1641: a loop flight's simulator died that way)."""

from __future__ import annotations

import subprocess
import sys

import pytest

SCRIPT = """
import rclpy
from rclpy.experimental import EventsExecutor
from geometry_msgs.msg import TwistStamped
from uav_msgs_py import qos
from uav_msgs_py.sourced_subscription import SourcedSubscription

rclpy.init()
node = rclpy.create_node("raiser")
calls = []
def boom(data, gid):
    calls.append(gid)
    raise RuntimeError("boom")
SourcedSubscription(node, TwistStamped, "/gate_test/cmd_vel", qos.COMMAND, boom)
pub = node.create_publisher(TwistStamped, "/gate_test/cmd_vel", qos.COMMAND)
executor = EventsExecutor()
executor.add_node(node)
for _ in range(40):
    pub.publish(TwistStamped())
    executor.spin_once(timeout_sec=0.05)
print(f"alive after {len(calls)} failed callbacks", flush=True)
"""


def test_a_raising_callback_is_logged_and_the_node_goes_on():
    pytest.importorskip("rclpy")
    from ros_support import Domain

    domain = Domain()
    try:
        proc = subprocess.run([sys.executable, "-c", SCRIPT], env=domain.env, capture_output=True,
                              text=True, timeout=120)
    finally:
        domain.close()
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "alive after" in proc.stdout and "alive after 0 " not in proc.stdout, proc.stdout
    assert "a message's callback failed" in proc.stderr and "RuntimeError: boom" in proc.stderr
