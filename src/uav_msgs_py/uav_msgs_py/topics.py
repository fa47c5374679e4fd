"""Topic names and UAV namespaces of the ROS contract (pure: no rclpy). See docs/interfaces.md.

UAV ``i`` lives in namespace ``uav<i>`` (``uav0``, ``uav1``, ...); its per-UAV topics are
``/uav<i>/odom``, ``/uav<i>/cmd_vel``, ``/uav<i>/goal`` and ``/uav<i>/sinr``. World-wide topics
are absolute. The integer ``i`` is also the UAV's neighbour id in a policy's observation.
"""

from __future__ import annotations

import re

NS_PREFIX = "uav"

# Per-UAV topics, relative to the UAV namespace.
ODOM = "odom"
CMD_VEL = "cmd_vel"
GOAL = "goal"
SINR = "sinr"
ODOM_ORIGIN = "odom_origin"  # latched: where <ns>/odom's origin is in map (odometry in <ns>/odom)

POLICY_NODE = "policy_node"
"""The node name of every UAV's policy: the one publisher of its ``cmd_vel`` the plan names."""

# World-wide topics.
CLOCK = "/clock"
GBS = "/gbs"
GBS_MARKERS = "/gbs/markers"
COVERAGE = "/coverage"
OUTCOMES = "/world/outcomes"
DIAGNOSTICS = "/diagnostics"  # the standard aggregator input: one navigation status per UAV, 1 Hz

_NS_RE = re.compile(r"^/?uav(0|[1-9][0-9]*)/?$")
_TOPIC_RE = re.compile(r"^/uav(0|[1-9][0-9]*)/([A-Za-z_][A-Za-z0-9_/]*)$")


def uav_ns(index: int) -> str:
    """Namespace of UAV ``index`` without a leading slash: ``uav_ns(3) == 'uav3'``."""
    index = int(index)
    if index < 0:
        raise ValueError(f"UAV index must be >= 0, got {index}")
    return f"{NS_PREFIX}{index}"


def uav_topic(index: int, name: str) -> str:
    """Absolute topic of UAV ``index``: ``uav_topic(3, ODOM) == '/uav3/odom'``."""
    return f"/{uav_ns(index)}/{name}"


def parse_uav_ns(namespace: str) -> int | None:
    """UAV index of a namespace (``'uav3'``, ``'/uav3'``); None if it is not a UAV namespace."""
    m = _NS_RE.match(namespace or "")
    return int(m.group(1)) if m else None


def parse_uav_topic(topic: str, name: str | None = None) -> int | None:
    """UAV index of an absolute per-UAV topic (``'/uav3/odom'`` -> 3), optionally of one ``name``.

    Returns None for topics outside the ``/uav<i>/`` namespaces or with another name.
    """
    m = _TOPIC_RE.match(topic or "")
    if not m or (name is not None and m.group(2) != name):
        return None
    return int(m.group(1))


def uav_topics_in(topic_names: list[str], name: str) -> dict[int, str]:
    """The UAV topics called ``name`` among ``topic_names``, keyed by UAV index (sorted)."""
    found = {}
    for topic in topic_names:
        index = parse_uav_topic(topic, name)
        if index is not None:
            found[index] = topic
    return dict(sorted(found.items()))
