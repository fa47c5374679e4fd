"""Each UAV's ``cmd_vel`` as the simulator, the referee and a MAVLink bridge take it: only from
the node the launch plan names (ROS-dependent; the decision is ``command_gate``'s).

Parameter ``cmd_vel_commander`` (default ``policy_node``) names that node, relative to each
UAV's namespace or absolute; ``""`` follows any publisher, as before this gate existed.
"""

from __future__ import annotations

from typing import Callable

from geometry_msgs.msg import TwistStamped
from rclpy.node import Node

from uav_msgs_py import params, qos, topics
from uav_msgs_py.command_gate import CONFLICT_MARK, CommandGate, resolve_commander
from uav_msgs_py.sourced_subscription import SourcedSubscription, publisher_names
from uav_msgs_py.validation import Throttle


def declare_commander(node: Node) -> str:
    """The ``cmd_vel_commander`` parameter."""
    return params.declare(node, "cmd_vel_commander", topics.POLICY_NODE,
                          "node whose cmd_vel a UAV follows, relative to the UAV's namespace or "
                          "absolute; '' follows any publisher (other publishers are refused, "
                          "counted and logged)")


class CommandInput:
    """One UAV's ``cmd_vel`` subscription: the commander's messages, serialized, to ``callback``."""

    def __init__(self, node: Node, topic: str, namespace: str, commander: str,
                 callback: Callable[[bytes], None], throttle: Throttle, key: str):
        """``key``: the throttle key the node reports this topic's bad input under (refusals
        go under ``<key>-refused``)."""
        self.callback, self.throttle, self.logger = callback, throttle, node.get_logger()
        self.key = key
        self.sub = SourcedSubscription(node, TwistStamped, topic, qos.COMMAND, self.on_message)
        self.topic = self.sub.topic
        self.commander = resolve_commander(commander, namespace) if commander else ""
        self.gate: CommandGate[bytes] = CommandGate(
            self.commander, lambda: publisher_names(node, self.topic),
            on_refused=self.on_refused, on_conflict=self.on_conflict)

    def on_message(self, data: bytes, gid: bytes) -> None:
        passed = self.gate.admit(gid, data)
        if passed is not None:
            self.callback(passed)

    def poll(self) -> None:
        """Deliver or refuse what waits for the graph to name its publisher (call on a timer)."""
        for data in self.gate.retry():
            self.callback(data)

    def commander_present(self) -> bool:
        return self.gate.present()

    def on_refused(self, name: str) -> None:
        self.throttle.report(f"{self.key}-refused",
                             f"{self.topic}: refused a command from {name}: this UAV follows "
                             f"{self.commander} only (parameter cmd_vel_commander)")

    def on_conflict(self, text: str) -> None:
        self.logger.error(f"{CONFLICT_MARK} {self.topic}: {text}")
