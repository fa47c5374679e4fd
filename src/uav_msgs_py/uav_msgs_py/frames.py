"""Coordinate frames of the contract (REP-103 / REP-105), pure math only (no rclpy).

- ``map``: the world frame, ENU (x east, y north, z up), metres; positions, goals, GBSs.
- ``uav<i>/odom``: UAV ``i``'s local frame, ENU axes, origin wherever its odometry source starts
  (an autopilot's local frame starts where the vehicle boots); the origin in ``map`` is announced
  on the latched ``/uav<i>/odom_origin`` (the static ``map`` -> ``uav<i>/odom`` transform).
- ``uav<i>/base_link``: UAV ``i``'s body frame, FLU (x forward along the heading, y left, z up).
  Odometry readers also accept a bare ``base_link`` child frame (MAVROS's default).

A UAV's heading (yaw) is the angle of its body x axis from the map x axis, counter-clockwise.
Velocities in the body frame are the world velocity rotated by minus the yaw.
"""

from __future__ import annotations

import math

from uav_msgs_py.topics import parse_uav_ns, uav_ns

MAP_FRAME = "map"
BASE_LINK = "base_link"
ODOM = "odom"

WORLD = "world"
BODY = "body"


def base_link(namespace_or_index: str | int) -> str:
    """Body frame id of a UAV: ``base_link(3) == base_link('uav3') == 'uav3/base_link'``."""
    ns = uav_ns(namespace_or_index) if isinstance(namespace_or_index, int) else namespace_or_index
    return f"{ns.strip('/')}/{BASE_LINK}"


def odom_frame(namespace_or_index: str | int) -> str:
    """Local odometry frame id of a UAV: ``odom_frame(3) == odom_frame('uav3') == 'uav3/odom'``."""
    ns = uav_ns(namespace_or_index) if isinstance(namespace_or_index, int) else namespace_or_index
    return f"{ns.strip('/')}/{ODOM}"


def normalise(frame_id: str) -> str:
    """Frame ids compare without a leading slash (tf2 style: ``'/map'`` is ``'map'``)."""
    return (frame_id or "").lstrip("/")


def classify(frame_id: str, namespace: str) -> str | None:
    """``WORLD`` for ``map``, ``BODY`` for this UAV's ``<ns>/base_link``, None for anything else."""
    frame = normalise(frame_id)
    if frame == MAP_FRAME:
        return WORLD
    if frame == base_link(namespace):
        return BODY
    return None


def frame_uav_index(frame_id: str, leaf: str = BASE_LINK) -> int | None:
    """UAV index of a ``uav<i>/<leaf>`` frame id (``leaf`` ``base_link`` or ``odom``), else None."""
    head, sep, tail = normalise(frame_id).partition("/")
    return parse_uav_ns(head) if sep and tail == leaf else None


def rotate(x: float, y: float, yaw: float) -> tuple[float, float]:
    """One planar vector rotated by ``yaw``: body to world (``-yaw``: world to body). Scalars only."""
    c, s = math.cos(yaw), math.sin(yaw)
    return c * x - s * y, s * x + c * y


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` about z."""
    half = 0.5 * float(yaw)
    return (0.0, 0.0, math.sin(half), math.cos(half))


def quaternion_to_yaw(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rad, in (-pi, pi]) of a quaternion; roll and pitch are ignored (planar flight).

    The formula is scale invariant, so the quaternion need not be normalised.
    """
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)
