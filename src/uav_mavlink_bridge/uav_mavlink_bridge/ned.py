"""NED/FRD (MAVLink, PX4, ArduPilot) <-> ENU/FLU (REP-103) conversions, pure math (no rclpy).

Autopilots use a local NED world frame (x north, y east, z down) and an FRD body frame (x forward,
y right, z down); ROS uses ENU (x east, y north, z up) and FLU (x forward, y left, z up). A world
vector swaps x and y and negates z; a body vector negates y and z; a heading measured clockwise
from north (NED yaw) becomes one measured counter-clockwise from east: psi_enu = pi/2 - psi_ned.
"""

from __future__ import annotations

import math

Vector = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]  # (x, y, z, w), the ROS order


def ned_to_enu(n: float, e: float, d: float) -> Vector:
    """A world position or velocity from NED to ENU: (n, e, d) -> (e, n, -d)."""
    return (float(e), float(n), -float(d))


def enu_to_ned(x: float, y: float, z: float) -> Vector:
    """A world position or velocity from ENU to NED: (x, y, z) -> (y, x, -z)."""
    return (float(y), float(x), -float(z))


def frd_to_flu(x: float, y: float, z: float) -> Vector:
    """A body vector (velocity, angular rate) from FRD to FLU: (x, y, z) -> (x, -y, -z)."""
    return (float(x), -float(y), -float(z))


flu_to_frd = frd_to_flu  # the same involution


def wrap_angle(a: float) -> float:
    """``a`` wrapped into (-pi, pi]."""
    w = math.remainder(float(a), 2.0 * math.pi)
    return math.pi if w == -math.pi else w


def yaw_ned_to_enu(yaw_ned: float) -> float:
    """Heading from NED (clockwise from north) to ENU (counter-clockwise from east): pi/2 - yaw."""
    return wrap_angle(0.5 * math.pi - yaw_ned)


yaw_enu_to_ned = yaw_ned_to_enu  # the same involution


def _matrix_from_euler(roll: float, pitch: float, yaw: float) -> list[list[float]]:
    """Z-Y-X (yaw, pitch, roll) rotation matrix, body to world."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


def _quaternion_from_matrix(m: list[list[float]]) -> Quaternion:
    """(x, y, z, w) of a rotation matrix (Shepperd's method), w >= 0."""
    trace = m[0][0] + m[1][1] + m[2][2]
    if trace > 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        w, x, y, z = 0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s
    elif m[0][0] > m[1][1] and m[0][0] > m[2][2]:
        s = 2.0 * math.sqrt(1.0 + m[0][0] - m[1][1] - m[2][2])
        w, x, y, z = (m[2][1] - m[1][2]) / s, 0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s
    elif m[1][1] > m[2][2]:
        s = 2.0 * math.sqrt(1.0 + m[1][1] - m[0][0] - m[2][2])
        w, x, y, z = (m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m[2][2] - m[0][0] - m[1][1])
        w, x, y, z = (m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    return (x, y, z, w)


def _matrix_from_quaternion(q: Quaternion) -> list[list[float]]:
    x, y, z, w = q
    n = x * x + y * y + z * z + w * w
    if not n > 1e-12:
        raise ValueError("zero quaternion")
    s = 2.0 / n
    return [[1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
            [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
            [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)]]


# R_enu_flu = T @ R_ned_frd @ B: T maps NED to ENU coordinates, B maps FLU to FRD (both proper).
_T = ((0.0, 1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0))
_B = (1.0, -1.0, -1.0)  # diagonal


def _ned_frd_to_enu_flu_matrix(r: list[list[float]]) -> list[list[float]]:
    tr = [[sum(_T[i][k] * r[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return [[tr[i][j] * _B[j] for j in range(3)] for i in range(3)]


def attitude_to_enu_quaternion(roll: float, pitch: float, yaw: float) -> Quaternion:
    """ENU/FLU orientation (x, y, z, w) of a MAVLink ATTITUDE (roll, pitch, yaw in NED/FRD, rad).

    The same attitude in ROS Euler angles is (roll, -pitch, pi/2 - yaw).
    """
    return _quaternion_from_matrix(_ned_frd_to_enu_flu_matrix(_matrix_from_euler(roll, pitch, yaw)))


def ned_quaternion_to_enu(w: float, x: float, y: float, z: float) -> Quaternion:
    """ENU/FLU orientation (x, y, z, w) of an FRD->NED quaternion given (w, x, y, z) as PX4 does."""
    return _quaternion_from_matrix(_ned_frd_to_enu_flu_matrix(_matrix_from_quaternion((x, y, z, w))))


def rotate_world_to_body(q: Quaternion, v: Vector) -> Vector:
    """World vector ``v`` expressed in the body frame of orientation ``q`` (x, y, z, w): R^T v."""
    m = _matrix_from_quaternion(q)
    return tuple(sum(m[k][i] * v[k] for k in range(3)) for i in range(3))  # type: ignore[return-value]


def rotate_body_to_world(q: Quaternion, v: Vector) -> Vector:
    """Body vector ``v`` expressed in the world frame, for orientation ``q`` (x, y, z, w): R v."""
    m = _matrix_from_quaternion(q)
    return tuple(sum(m[i][k] * v[k] for k in range(3)) for i in range(3))  # type: ignore[return-value]
