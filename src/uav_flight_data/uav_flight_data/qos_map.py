"""Publishers' offered QoS -> rosbag2 metadata, and the subscription QoS that matches them (no rclpy).

The recorder takes the QoS each publisher offers (``get_publishers_info_by_topic``) into the bag's
``offered_qos_profiles``, as ``ros2 bag record`` does, and subscribes the way rosbag2 adapts to
offers: reliable only when every publisher is reliable (a reliable request would not match a
best-effort publisher), transient local only when every publisher is (then latched messages
published before the recorder started are delivered to it).
"""

from __future__ import annotations

from dataclasses import dataclass

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

RECORD_DEPTH = 1000
"""Subscription history depth: room for bursts while the writer is busy, so none is dropped."""


def _time(duration) -> QosTime:
    """QosTime of an rclpy Duration (or anything with ``nanoseconds``)."""
    ns = int(duration.nanoseconds)
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def bag_qos(profile) -> Qos:
    """The rosbags ``Qos`` of an rclpy ``QoSProfile`` (read by attribute; rmw's enum values)."""
    return Qos(QosHistory(int(profile.history)), int(profile.depth),
               QosReliability(int(profile.reliability)), QosDurability(int(profile.durability)),
               _time(profile.deadline), _time(profile.lifespan), QosLiveliness(int(profile.liveliness)),
               _time(profile.liveliness_lease_duration), bool(profile.avoid_ros_namespace_conventions))


@dataclass(frozen=True)
class SubscriptionQos:
    """What the recorder asks for on one topic (keep last ``depth``)."""

    reliable: bool
    transient_local: bool
    depth: int


def subscription_qos(offered: list[Qos]) -> SubscriptionQos:
    """The request that matches every offer in ``offered`` and loses nothing they deliver."""
    reliable = bool(offered) and all(q.reliability == QosReliability.RELIABLE for q in offered)
    latched = bool(offered) and all(q.durability == QosDurability.TRANSIENT_LOCAL for q in offered)
    depth = max([RECORD_DEPTH] + [q.depth for q in offered])
    return SubscriptionQos(reliable, latched, depth)
