"""Planar geometry shared by the world and the policies: angles, continuous-time disc contact and
the vehicles' velocity response.

Collision is checked continuously: two discs moving at constant velocity over one step touch if
their centre distance, minimised over the whole step (not only at its ends), reaches r_i + r_j.
A vehicle with a velocity time constant moves along a curve in a step; contacts take its chord
(the step's mean velocity), which is within v·τ·(1 - e^{-Δt/τ}) / 2 of the curve.
"""

from __future__ import annotations

import numpy as np


TWO_PI = 2.0 * np.pi


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Wrap radians into [-pi, pi)."""
    shifted = np.asarray(angle) + np.pi
    if shifted.dtype == np.float64 and shifted.size and -TWO_PI <= shifted.min() and shifted.max() < 2 * TWO_PI:
        return _wrap_one_turn(shifted) - np.pi
    return shifted % TWO_PI - np.pi


def _wrap_one_turn(shifted: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``shifted % TWO_PI`` for float64 values in [-2 pi, 4 pi) (a difference of two wrapped
    angles, plus pi), ten times cheaper: floor(x / 2 pi) is then exactly -1, 0 or 1 and x minus
    that many turns is the value the remainder rounds to (exact, or the one rounding of x + 2 pi).
    Written into ``out`` where given (``shifted`` itself, for instance)."""
    turns = np.floor(shifted / TWO_PI)
    turns *= TWO_PI
    return np.subtract(shifted, turns, out=out)


def wrap_difference(difference: np.ndarray) -> np.ndarray:
    """``wrap_angle`` of a float64 difference of two wrapped angles (in [-2 pi, 2 pi]), overwriting
    it: the same values without the range check and the temporaries."""
    difference += np.pi
    _wrap_one_turn(difference, out=difference)
    difference -= np.pi
    return difference


def planar_dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Element-wise dot product of planar vectors (..., 2): the products in one pass, then one sum,
    which numpy runs over whole arrays (a two-term einsum loops over each vector; same values)."""
    product = a * b
    return product[..., 0] + product[..., 1]


def min_distance_in_step(rel_pos: np.ndarray, rel_vel: np.ndarray, duration: float) -> np.ndarray:
    """Minimum of |rel_pos + rel_vel * tau| over tau in [0, duration], element-wise over (..., 2)."""
    vv = planar_dot(rel_vel, rel_vel)
    pv = planar_dot(rel_pos, rel_vel)
    with np.errstate(divide="ignore", invalid="ignore"):  # what clip computes, without its wrapper
        tau = np.where(vv > 1e-12, np.minimum(np.maximum(-pv / vv, 0.0), duration), 0.0)
    closest = rel_pos + rel_vel * tau[..., None]
    return np.sqrt(planar_dot(closest, closest))


def first_contact_time(rel_pos: np.ndarray, rel_vel: np.ndarray, contact: np.ndarray,
                       duration: float) -> np.ndarray:
    """First tau in [0, duration] with |rel_pos + rel_vel tau| <= contact; +inf if none.

    Already-overlapping pairs return 0. Solves the quadratic |p + v tau|^2 = R^2 for its
    smaller root.
    """
    contact = np.asarray(contact, dtype=float)
    pp = planar_dot(rel_pos, rel_pos)
    pv = planar_dot(rel_pos, rel_vel)
    vv = planar_dot(rel_vel, rel_vel)
    c = pp - contact ** 2
    disc = pv ** 2 - vv * c
    with np.errstate(divide="ignore", invalid="ignore"):
        root = (-pv - np.sqrt(np.maximum(disc, 0.0))) / vv
    hit = (disc >= 0.0) & (vv > 1e-12) & (root >= 0.0) & (root <= duration)
    tau = np.where(hit, root, np.inf)
    return np.where(c <= 0.0, 0.0, tau)


def velocity_response(velocity: np.ndarray, setpoint: np.ndarray, tau_s: float,
                      duration: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and final velocity (..., 2) over ``duration`` s (a number, or an array of shape
    (..., 1)) of a first-order velocity loop with time constant ``tau_s`` that starts at
    ``velocity`` and is commanded to ``setpoint``; tau_s = 0 is the ideal vehicle (both are the
    set-point)."""
    if tau_s <= 0.0:
        return setpoint, setpoint
    duration = np.asarray(duration, dtype=float)
    decay = np.exp(-duration / tau_s)
    carried = velocity - setpoint
    return setpoint + carried * (tau_s * (1.0 - decay) / duration), setpoint + carried * decay


def headings(velocity: np.ndarray) -> np.ndarray:
    """Heading (rad, ENU: 0 along +x, counter-clockwise) of each velocity (..., 2)."""
    return np.arctan2(velocity[..., 1], velocity[..., 0])
