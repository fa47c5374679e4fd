"""Velocity filters for neighbours' intents (eq. Eq:filter_v): constant-velocity Kalman filters.

Two implementations of the same filter: ``NeighbourTracker`` keeps one Kalman track per
neighbour id (what a policy node runs) and ``BatchedVelocityFilter`` runs the identical
equations vectorised over episodes x UAVs x neighbour ids (what training runs). A track not
updated for ``timeout_s`` is dropped and restarted from the next observation.

A track (``KalmanTrack``) computes filterpy's ``KalmanFilter.predict`` and ``update`` (Joseph
form) operation for operation, so its numbers are filterpy's bit for bit
(``test_features.py`` checks it against filterpy), without importing filterpy: its
package pulls scipy, 1.5 s of a policy node's start.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass(frozen=True)
class FilterConfig:
    """Noise levels of the constant-velocity model; the state is [x, y, vx, vy]."""

    accel_std: float = 2.0       # m/s^2, white-noise acceleration
    position_std: float = 0.5    # m, observation noise
    velocity_std: float = 1.0    # m/s, observation noise
    initial_velocity_std: float = 3.0
    timeout_s: float = 2.0


def transition(dt: float) -> np.ndarray:
    f = np.eye(4)
    f[0, 2] = f[1, 3] = dt
    return f


def process_noise(dt: float, accel_std: float) -> np.ndarray:
    """Discrete white-noise-acceleration covariance for [x, y, vx, vy]."""
    q1 = np.array([[dt ** 4 / 4, dt ** 3 / 2], [dt ** 3 / 2, dt ** 2]]) * accel_std ** 2
    q = np.zeros((4, 4))
    q[np.ix_([0, 2], [0, 2])] = q1
    q[np.ix_([1, 3], [1, 3])] = q1
    return q


def initial_covariance(cfg: FilterConfig) -> np.ndarray:
    return np.diag([cfg.position_std ** 2] * 2 + [cfg.initial_velocity_std ** 2] * 2)


def measurement_noise(cfg: FilterConfig) -> np.ndarray:
    return np.diag([cfg.position_std ** 2] * 2 + [cfg.velocity_std ** 2] * 2)


@lru_cache(maxsize=64)
def motion_model(dt: float, accel_std: float) -> tuple[np.ndarray, np.ndarray]:
    """(F, Q) for one step of ``dt``, shared read-only by every track (steps repeat: Δt)."""
    f, q = transition(dt), process_noise(dt, accel_std)
    f.setflags(write=False)
    q.setflags(write=False)
    return f, q


class KalmanTrack:
    """A linear Kalman filter's state x (4,) and covariance P (4, 4) with filterpy's attribute
    names and equations: ``predict`` with F and Q, ``update`` of a full-state measurement (H, R)."""

    def __init__(self, x: np.ndarray, p: np.ndarray, h: np.ndarray, r: np.ndarray):
        self.x, self.P, self.H, self.R = x, p, h, r
        self.F, self.Q = np.eye(len(x)), np.eye(len(x))
        self._I = np.eye(len(x))

    def predict(self) -> None:
        self.x = np.dot(self.F, self.x)
        self.P = np.dot(np.dot(self.F, self.P), self.F.T) + self.Q

    def update(self, z: np.ndarray) -> None:
        h, r = self.H, self.R
        y = z - np.dot(h, self.x)
        pht = np.dot(self.P, h.T)
        s = np.dot(h, pht) + r
        gain = np.dot(pht, np.linalg.inv(s))
        self.x = self.x + np.dot(gain, y)
        i_kh = self._I - np.dot(gain, h)
        self.P = np.dot(np.dot(i_kh, self.P), i_kh.T) + np.dot(np.dot(gain, r), gain.T)


@lru_cache(maxsize=8)
def prototype_track(cfg: FilterConfig) -> KalmanTrack:
    """The filter every track of ``cfg`` starts as (H, R and the initial P; each track gets its
    own x and a copy of P)."""
    return KalmanTrack(np.zeros(4), initial_covariance(cfg), np.eye(4), measurement_noise(cfg))


class NeighbourTracker:
    """One Kalman track per neighbour id, for one UAV (used by the policy node)."""

    def __init__(self, cfg: FilterConfig = FilterConfig()):
        self.cfg = cfg
        self.tracks: dict[int | str, tuple[KalmanTrack, float]] = {}

    def start_track(self, position: np.ndarray, velocity: np.ndarray) -> KalmanTrack:
        """A track started at this observation: a shallow copy of the configuration's filter
        (its steps assign new arrays, never write into the shared ones) with its own state."""
        proto = prototype_track(self.cfg)
        kf = copy.copy(proto)
        kf.x = np.concatenate([position, velocity]).astype(float)
        kf.P = proto.P.copy()
        return kf

    def continued(self, key: int | str, stamp_s: float) -> tuple[KalmanTrack, float] | None:
        """The track of ``key`` an observation at ``stamp_s`` continues; None if the observation
        restarts it (no track yet, or one older than the timeout, or newer than the stamp)."""
        track = self.tracks.get(key)
        if track is None or stamp_s - track[1] > self.cfg.timeout_s or stamp_s < track[1]:
            return None
        return track

    def update(self, key: int | str, position: np.ndarray, velocity: np.ndarray, stamp_s: float) -> np.ndarray:
        """Fold in one observation of neighbour ``key``; return its filtered velocity."""
        track = self.continued(key, stamp_s)
        z = np.concatenate([position, velocity]).astype(float)
        if track is None:
            kf = self.start_track(position, velocity)
        else:
            kf, last = track
            dt = stamp_s - last
            if dt > 0:
                kf.F, kf.Q = motion_model(dt, self.cfg.accel_std)
                kf.predict()
            kf.update(z)
        self.tracks[key] = (kf, stamp_s)
        return kf.x[2:4].copy()

    def prune(self, now_s: float) -> None:
        """Drop tracks not refreshed within the timeout."""
        self.tracks = {k: t for k, t in self.tracks.items() if now_s - t[1] <= self.cfg.timeout_s}


class BatchedVelocityFilter:
    """The same filter for (B, J) UAVs each tracking up to ``ids`` neighbour ids."""

    def __init__(self, batch: int, agents: int, ids: int, cfg: FilterConfig = FilterConfig()):
        self.cfg = cfg
        self.x = np.zeros((batch, agents, ids, 4))
        self.p = np.zeros((batch, agents, ids, 4, 4))
        self.last = np.full((batch, agents, ids), -np.inf)
        self._r = measurement_noise(cfg)
        self._p0 = initial_covariance(cfg)

    def update(self, ids: np.ndarray, mask: np.ndarray, position: np.ndarray, velocity: np.ndarray,
               stamp_s: float) -> np.ndarray:
        """Update the tracks observed in slots (B, J, S) (ids index tracks); filtered velocities (B, J, S, 2)."""
        b, j, _ = np.nonzero(mask)
        if b.size == 0:
            return np.zeros(mask.shape + (2,))
        k = ids[mask]
        z = np.concatenate([position[mask], velocity[mask]], axis=-1)
        x, p, last = self.x[b, j, k], self.p[b, j, k], self.last[b, j, k]
        dt = stamp_s - last
        fresh = ~(dt <= self.cfg.timeout_s) | (dt < 0)
        step = np.where(fresh, 0.0, dt)
        f = np.broadcast_to(np.eye(4), (len(k), 4, 4)).copy()
        f[:, 0, 2] = f[:, 1, 3] = step
        q = (np.stack([motion_model(float(s), self.cfg.accel_std)[1] for s in step])
             if np.any(step > 0) else 0.0)
        x_pred = np.einsum("nij,nj->ni", f, x)
        p_pred = f @ p @ f.transpose(0, 2, 1) + q
        s = p_pred + self._r
        gain = p_pred @ np.linalg.inv(s)
        x_new = x_pred + np.einsum("nij,nj->ni", gain, z - x_pred)
        p_new = (np.eye(4) - gain) @ p_pred
        x_new = np.where(fresh[:, None], z, x_new)
        p_new = np.where(fresh[:, None, None], self._p0, p_new)
        self.x[b, j, k], self.p[b, j, k], self.last[b, j, k] = x_new, p_new, stamp_s
        out = np.zeros(mask.shape + (2,))
        out[mask] = x_new[:, 2:4]
        return out
