"""Agent-centric parameterisation of the joint state (Section V-A).

The agent sits at the origin with the x axis pointing at its destination, so the features do not
change when the whole world is rotated or translated. Layout of one value-network input row:

- own state (4): d_g, v_max, r, phi~ (own heading in the goal frame; layout version 4). The turn
  limit binds, so the heading matters to the value. The paper's own velocity v~_x, v~_y is left
  out: every flight starts at rest, so with it the state after the stop action looks like a
  start state, whose value is high, and the learned value made hovering the best action
  (measured: validation stuck rate 0.01 -> 0.18 within 5 episodes; docs/results_notes.md);
- J_n neighbours (8 each, nearest first): p~_x, p~_y, H_V, v~_x, v~_y, r_j, d_j, present.
  Empty slots are padded with a virtual agent at rest ``PAD_DISTANCE_FACTOR`` x sensing range
  behind the agent, radius 0, and ``present`` = 0 (the paper's seven features plus this mask bit);
- K_n GBSs (3 each, nearest first): d_B (3-D distance), phi_B (bearing in the goal frame),
  theta_B (elevation of the UAV seen from the GBS, radians). Omitted for ``cadrl``.

The SINR-prediction input is [d_B, phi_B, theta_B] x K_n with the bearings measured from the
nearest GBS's bearing instead of the goal direction: SINR does not depend on the destination.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from uav_msgs_py.geometry import wrap_angle, wrap_difference
from uav_msgs_py.observation import row_offsets

FEATURE_LAYOUT_VERSION = 4
OWN_FEATURES = 4
D_GOAL, MAX_SPEED, RADIUS = 0, 1, 2
"""Column of d_g, v_max and r in a value-network row (the straight-line value reads them)."""
NEIGHBOUR_FEATURES = 8
GBS_FEATURES = 3
PAD_DISTANCE_FACTOR = 2.0
OWN_COLUMNS = ("d_goal", "max_speed", "radius", "heading_in_goal_frame")
NEIGHBOUR_COLUMNS = ("p_x", "p_y", "altitude", "v_x", "v_y", "radius", "distance", "present")
GBS_COLUMNS = ("distance_3d", "bearing", "elevation")
"""Names of the columns above (value rows in the goal frame; SINR rows relative to the nearest
GBS's bearing), as ``FeatureLayout.value_columns`` and ``sinr_columns`` spell them out."""


@dataclass(frozen=True)
class FeatureLayout:
    """Sizes that fix the network input; saved with every model and checked on load."""

    neighbours: int
    gbs: int
    include_gbs: bool
    altitude_m: float
    gbs_height_m: float
    sensing_range_m: float
    version: int = FEATURE_LAYOUT_VERSION

    @property
    def value_size(self) -> int:
        return (OWN_FEATURES + NEIGHBOUR_FEATURES * self.neighbours
                + (GBS_FEATURES * self.gbs if self.include_gbs else 0))

    @property
    def sinr_size(self) -> int:
        return GBS_FEATURES * self.gbs

    def value_columns(self) -> list[str]:
        """What each column of a value-network row holds, in order."""
        return ([f"own.{c}" for c in OWN_COLUMNS]
                + [f"neighbour{k}.{c}" for k in range(self.neighbours) for c in NEIGHBOUR_COLUMNS]
                + (self.sinr_columns() if self.include_gbs else []))

    def sinr_columns(self) -> list[str]:
        """What each column of a SINR-network row holds, in order (nearest GBS first)."""
        return [f"gbs{k}.{c}" for k in range(self.gbs) for c in GBS_COLUMNS]

    def as_dict(self) -> dict:
        return asdict(self)


def _rotate(x: np.ndarray, y: np.ndarray, cos: np.ndarray,
            sin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The x and y components, in a frame rotated by the angle (cos, sin), of world vectors given
    as their components (two arrays in and out: stacking them would only cost copies)."""
    return cos * x + sin * y, -sin * x + cos * y


def gbs_block(position: np.ndarray, gbs_xy: np.ndarray, reference: np.ndarray | None,
              layout: FeatureLayout, dtype: type = np.float64) -> np.ndarray:
    """[d_B, phi_B, theta_B] of the K_n GBSs (..., K, 2) nearest ``position`` (..., 2), nearest first.

    Bearings are relative to ``reference`` (..., ) radians, or to the nearest GBS's bearing when
    None. The squared distances and the bearings are sorted first and the features computed from
    them in that order: two gathers instead of one of three interleaved features. Distances are
    square roots of squared sums (np.hypot, a libm call an element, took 40 % of the block; the
    two differ by at most an ulp of float64, which the networks' float32 inputs round away). The
    features are computed in float64 and stored as ``dtype``, each written into place.
    """
    dx = gbs_xy[..., 0] - position[..., None, 0]
    dy = gbs_xy[..., 1] - position[..., None, 1]
    squared = dx * dx
    squared += dy * dy
    count = squared.shape[-1]
    order = squared.argsort(axis=-1, kind="stable")
    flat = order + row_offsets(order.shape[:-1], count)
    squared = squared.take(flat)
    bearing = np.arctan2(dy, dx).take(flat)
    if reference is None:
        reference = bearing[..., 0]
    dh = layout.altitude_m - layout.gbs_height_m
    out = np.empty(squared.shape + (GBS_FEATURES,), dtype=dtype)
    horizontal = np.sqrt(squared)
    squared += dh ** 2
    np.sqrt(squared, out=out[..., 0])
    bearing -= reference[..., None]
    out[..., 1] = wrap_difference(bearing)
    np.arctan2(dh, horizontal, out=out[..., 2])
    return out.reshape(*squared.shape[:-1], GBS_FEATURES * count)


def sinr_features(position: np.ndarray, gbs_xy: np.ndarray, layout: FeatureLayout,
                  dtype: type = np.float64) -> np.ndarray:
    """SINR-network input at positions (..., 2) given the observed GBSs (..., K, 2), as ``dtype``
    (float32: what the network reads, without a float64 copy to convert)."""
    return gbs_block(position, gbs_xy, None, layout, dtype)


def present_slots(mask: np.ndarray) -> int:
    """One past the last neighbour slot (the last axis of ``mask``) that holds a neighbour in any
    row: the slots after it are empty everywhere, so their features are the padding alone."""
    present = np.flatnonzero(mask.reshape(-1, mask.shape[-1]).any(axis=0))
    return int(present[-1]) + 1 if present.size else 0


def value_features(position: np.ndarray, heading: np.ndarray,
                   goal: np.ndarray, radius: np.ndarray, max_speed: np.ndarray,
                   nb_position: np.ndarray, nb_velocity: np.ndarray, nb_radius: np.ndarray,
                   nb_mask: np.ndarray, gbs_xy: np.ndarray, layout: FeatureLayout,
                   dtype: type = np.float64) -> np.ndarray:
    """Value-network input rows (..., F) for agents with leading shape (...), computed in float64
    and stored as ``dtype`` (float32: what the network reads, without a float64 copy).

    ``heading`` (...) is the agent's own (after the candidate action).
    Neighbour arrays carry a slot axis (..., J_n[, 2]); GBS positions (..., K_n, 2). Every
    argument broadcasts against the agents' leading shape (a candidate axis, for instance), which
    the neighbours' positions may extend (the lookahead's situations): the features of the agent
    alone are then computed once for all of them. Slots empty in every row (``present_slots``)
    are written as padding without computing them.
    """
    to_goal = goal - position
    d_goal = np.hypot(to_goal[..., 0], to_goal[..., 1])
    goal_angle = np.arctan2(to_goal[..., 1], to_goal[..., 0])
    cos, sin = np.cos(goal_angle), np.sin(goal_angle)
    c, s = cos[..., None], sin[..., None]
    mask = nb_mask.astype(bool)
    live = present_slots(mask)
    seen = mask[..., :live]
    rel_x, rel_y = _rotate(nb_position[..., :live, 0] - position[..., None, 0],
                           nb_position[..., :live, 1] - position[..., None, 1], c, s)
    nb_vx, nb_vy = _rotate(nb_velocity[..., :live, 0], nb_velocity[..., :live, 1], c, s)
    lead = rel_x.shape[:-1]  # the agents' and their neighbours' leading shapes, broadcast
    out = np.empty(lead + (layout.value_size,), dtype=dtype)
    out[..., 0] = d_goal
    out[..., 1] = max_speed
    out[..., 2] = radius
    out[..., 3] = wrap_angle(heading - goal_angle)
    pad = PAD_DISTANCE_FACTOR * layout.sensing_range_m
    end = OWN_FEATURES + NEIGHBOUR_FEATURES * layout.neighbours
    # the neighbour columns of out (a view: splitting its last axis never copies)
    nb = out[..., OWN_FEATURES:end].reshape(lead + (layout.neighbours, NEIGHBOUR_FEATURES))
    nb[..., live:, :] = (-pad, 0.0, layout.altitude_m, 0.0, 0.0, 0.0, pad, 0.0)  # empty slots
    present = nb[..., :live, :]
    present[..., 0] = np.where(seen, rel_x, -pad)
    present[..., 1] = np.where(seen, rel_y, 0.0)
    present[..., 2] = layout.altitude_m
    present[..., 3] = np.where(seen, nb_vx, 0.0)
    present[..., 4] = np.where(seen, nb_vy, 0.0)
    present[..., 5] = np.where(seen, nb_radius[..., :live], 0.0)
    present[..., 6] = np.where(seen, np.hypot(rel_x, rel_y), pad)
    present[..., 7] = seen
    if layout.include_gbs:
        out[..., end:] = gbs_block(position, gbs_xy, goal_angle, layout, dtype)
    return out
