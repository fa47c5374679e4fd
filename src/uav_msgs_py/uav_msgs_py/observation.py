"""What one UAV may know at a decision: its own state, nearby agents' observable states, GBSs, SINR.

This is the contract between a world (the batched simulator, or the ROS topics of a real fleet)
and a policy. Arrays carry leading batch dimensions (B, J): episode and UAV. Each UAV sees only
the observable state [p, v, r] of its J_n nearest neighbours within sensing range, never their
destinations or intents, and the positions of its K_n nearest active GBSs. Static obstacles are
observed as non-moving agents with ids from ``OBSTACLE_ID_BASE`` on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from functools import lru_cache
from typing import Sequence

import numpy as np

OBSTACLE_ID_BASE = 1_000_000
"""Neighbour ids at or above this mark static obstacles (non-moving agents)."""

PAD_ID = -1
"""Neighbour id of an empty (masked) slot."""


@dataclass
class Observation:
    """Batched per-UAV observation; shapes use B episodes, J UAVs, Jn neighbours, Kn GBSs."""

    step: int
    time_s: float
    position: np.ndarray           # (B, J, 2) own position, map frame
    velocity: np.ndarray           # (B, J, 2) own velocity
    heading: np.ndarray            # (B, J) own orientation phi (rad)
    goal: np.ndarray               # (B, J, 2) own destination (hidden from others)
    radius: np.ndarray             # (B, J)
    max_speed: np.ndarray          # (B, J)
    active: np.ndarray             # (B, J) bool: still flying
    neighbour_position: np.ndarray  # (B, J, Jn, 2)
    neighbour_velocity: np.ndarray  # (B, J, Jn, 2) as observed (not filtered)
    neighbour_radius: np.ndarray    # (B, J, Jn)
    neighbour_id: np.ndarray        # (B, J, Jn) int, PAD_ID where masked
    neighbour_mask: np.ndarray      # (B, J, Jn) bool
    gbs_position: np.ndarray        # (B, J, Kn, 2) nearest active GBSs, nearest first
    sinr_db: np.ndarray             # (B, J) last measured SINR (dB), NaN before the first

    @property
    def shape(self) -> tuple[int, int]:
        return self.position.shape[:2]


ROW_FIELDS = tuple(f.name for f in fields(Observation) if f.name not in ("step", "time_s"))
"""The fields with episode rows (axis 0); ``step`` and ``time_s`` are one scalar for all rows."""


def stack_rows(observations: Sequence[Observation]) -> Observation:
    """One observation with the episode rows of all of them, in order."""
    return replace(observations[0], **{name: np.concatenate([getattr(o, name) for o in observations])
                                       for name in ROW_FIELDS})


NEIGHBOUR_FIELDS = tuple(f.name for f in fields(Observation) if f.name.startswith("neighbour_"))


def nearest_neighbours(obs: Observation, count: int) -> Observation:
    """The observation with only its ``count`` nearest neighbour slots (slots are nearest first):
    what a network trained on J_n = ``count`` reads when the UAV observes more (views, not copies)."""
    if obs.neighbour_mask.shape[-1] <= count:
        return obs
    return replace(obs, **{name: getattr(obs, name)[:, :, :count] for name in NEIGHBOUR_FIELDS})


def split_rows(obs: Observation) -> list[Observation]:
    """The episode rows of an observation, each its own (1, J) observation (views, not copies)."""
    return [replace(obs, **{name: getattr(obs, name)[r:r + 1] for name in ROW_FIELDS})
            for r in range(obs.shape[0])]


@lru_cache(maxsize=32)
def row_offsets(rows: tuple[int, ...], count: int) -> np.ndarray:
    """``count`` x the flat index of every row of an array of shape ``rows + (count,)``, as
    ``rows + (1,)``: added to indices along the last axis (an argsort), it gives indices into the
    flattened array (read-only, cached: each caller asks for the same few shapes every step)."""
    offsets = np.arange(math.prod(rows)).reshape(rows + (1,)) * count
    offsets.setflags(write=False)
    return offsets


def select_neighbours(own_xy: np.ndarray, other_xy: np.ndarray, other_vel: np.ndarray,
                      other_radius: np.ndarray, other_id: np.ndarray, other_valid: np.ndarray,
                      count: int, sensing_range_m: float):
    """Pick, for each own agent, the ``count`` nearest valid others within range (edge distance).

    own_xy (..., 2); other_* (..., M, ...) aligned with own's leading dims; other_valid masks out
    the agent itself, departed agents and padding. Returns (pos, vel, radius, id, mask) with a
    slot axis of length ``count``, nearest first, masked slots zeroed.
    """
    dx = other_xy[..., 0] - own_xy[..., None, 0]
    dy = other_xy[..., 1] - own_xy[..., None, 1]
    edge = np.sqrt(dx * dx + dy * dy) - other_radius
    valid = other_valid & (edge <= sensing_range_m)
    key = np.where(valid, edge, np.inf)
    m = key.shape[-1]
    take = min(count, m)
    order = np.argsort(key, axis=-1, kind="stable")[..., :take]
    # one flat index into the (broadcast) fields for all of them
    flat = row_offsets(key.shape[:-1], m) + order

    def pick(field: np.ndarray, tail: tuple[int, ...] = ()) -> np.ndarray:
        full = key.shape + tail
        source = field if field.shape == full else np.broadcast_to(field, full)
        return np.take(source.reshape((-1,) + tail), flat, axis=0)

    mask, rad, ids = pick(valid), pick(other_radius), pick(other_id)
    pos, vel = pick(other_xy, (2,)), pick(other_vel, (2,))
    if take < count:
        pad = count - take
        pos = np.concatenate([pos, np.zeros(pos.shape[:-2] + (pad, 2))], axis=-2)
        vel = np.concatenate([vel, np.zeros(vel.shape[:-2] + (pad, 2))], axis=-2)
        rad = np.concatenate([rad, np.zeros(rad.shape[:-1] + (pad,))], axis=-1)
        ids = np.concatenate([ids, np.full(ids.shape[:-1] + (pad,), PAD_ID)], axis=-1)
        mask = np.concatenate([mask, np.zeros(mask.shape[:-1] + (pad,), dtype=bool)], axis=-1)
    pos = np.where(mask[..., None], pos, 0.0)
    vel = np.where(mask[..., None], vel, 0.0)
    rad = np.where(mask, rad, 0.0)
    ids = np.where(mask, ids, PAD_ID)
    return pos, vel, rad, ids, mask


def nearest_gbs(own_xy: np.ndarray, gbs_xy: np.ndarray, count: int) -> np.ndarray:
    """The ``count`` nearest GBS positions (..., count, 2) to each own position, nearest first."""
    dx = gbs_xy[:, 0] - own_xy[..., 0, None]
    dy = gbs_xy[:, 1] - own_xy[..., 1, None]
    order = np.argsort(dx * dx + dy * dy, axis=-1, kind="stable")[..., :count]
    return np.take(gbs_xy, order, axis=0)


def build_observation(step: int, time_s: float, position: np.ndarray, velocity: np.ndarray,
                      heading: np.ndarray, goal: np.ndarray, radius: np.ndarray, max_speed: np.ndarray,
                      active: np.ndarray, peer_xy: np.ndarray, peer_vel: np.ndarray,
                      peer_radius: np.ndarray, peer_id: np.ndarray, peer_valid: np.ndarray,
                      obstacles: np.ndarray, gbs_xy: np.ndarray, observed_neighbours: int,
                      sensing_range_m: float, observed_gbs: int, sinr_db: np.ndarray) -> Observation:
    """The one way an Observation is made, by the batched world and by a policy node alike.

    Own fields are (B, J, ...); the peers a UAV could observe are (B, J, P, ...) with
    ``peer_valid`` masking itself, departed UAVs and padding; ``obstacles`` (M, 3) rows x, y,
    radius join them as non-moving agents with ids ``OBSTACLE_ID_BASE + m``. The J_n nearest
    within sensing range (edge distance) and the K_n nearest GBSs are kept, nearest first.
    """
    lead = position.shape[:2]
    m = len(obstacles)
    if m:
        peer_xy = np.concatenate([np.broadcast_to(peer_xy, peer_valid.shape + (2,)),
                                  np.broadcast_to(obstacles[:, :2], lead + (m, 2))], axis=2)
        peer_vel = np.concatenate([np.broadcast_to(peer_vel, peer_valid.shape + (2,)),
                                   np.zeros(lead + (m, 2))], axis=2)
        peer_radius = np.concatenate([np.broadcast_to(peer_radius, peer_valid.shape),
                                      np.broadcast_to(obstacles[:, 2], lead + (m,))], axis=2)
        peer_id = np.concatenate([np.broadcast_to(peer_id, peer_valid.shape),
                                  np.broadcast_to(OBSTACLE_ID_BASE + np.arange(m), lead + (m,))], axis=2)
        peer_valid = np.concatenate([peer_valid, np.ones(lead + (m,), dtype=bool)], axis=2)
    pos, vel, rad, ids, mask = select_neighbours(position, peer_xy, peer_vel, peer_radius, peer_id,
                                                 peer_valid, observed_neighbours, sensing_range_m)
    return Observation(
        step=step, time_s=time_s, position=position, velocity=velocity, heading=heading, goal=goal,
        radius=radius, max_speed=max_speed, active=active, neighbour_position=pos,
        neighbour_velocity=vel, neighbour_radius=rad, neighbour_id=ids, neighbour_mask=mask,
        gbs_position=nearest_gbs(position, gbs_xy, observed_gbs), sinr_db=sinr_db)
