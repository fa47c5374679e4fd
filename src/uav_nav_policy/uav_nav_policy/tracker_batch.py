"""Several UAVs' filterpy neighbour trackers updated in one vectorised pass (no rclpy).

``StackedTrackers`` stands in for ``rltcw.TrackerFilter`` in a batched decision: row b is UAV b's
own ``NeighbourTracker``, whose tracks it reads and writes back, with the same rules (a new,
stale or out-of-order track restarts from the observation; others predict by Δt, then update)
and filterpy's equations (``KalmanFilter.predict`` and ``update``, Joseph-form covariance), run
for all tracks of all rows at once instead of one Python call per track.
"""

from __future__ import annotations

import numpy as np

from uav_nav_policy.velocity_filter import FilterConfig, NeighbourTracker, _motion_model, measurement_noise

EYE = np.eye(4)


class StackedTrackers:
    """The (B, 1) filter of a batched decision over the trackers of B UAVs."""

    def __init__(self, rows: list[NeighbourTracker], cfg: FilterConfig):
        self.rows = rows
        self.cfg = cfg
        self.r = measurement_noise(cfg)

    def update(self, ids: np.ndarray, mask: np.ndarray, position: np.ndarray, velocity: np.ndarray,
               stamp_s: float) -> np.ndarray:
        """Fold in the observed slots (B, 1, S); filtered velocities (B, 1, S, 2)."""
        out = np.zeros(mask.shape + (2,))
        kept, where, steps = [], [], []
        for b, tracker in enumerate(self.rows):
            for s in np.flatnonzero(mask[b, 0]):
                key = int(ids[b, 0, s])
                track = tracker.continued(key, stamp_s)
                if track is None:
                    kf = tracker._new(position[b, 0, s], velocity[b, 0, s])
                    out[b, 0, s] = kf.x[2:4]
                else:
                    kf = track[0]
                    kept.append(kf)
                    where.append((b, s))
                    steps.append(stamp_s - track[1])
                tracker.tracks[key] = (kf, stamp_s)
        if kept:
            self._correct(kept, where, np.array(steps), position, velocity, out)
        for tracker in self.rows:
            tracker.prune(stamp_s)
        return out

    def _correct(self, kept: list, where: list, steps: np.ndarray, position: np.ndarray,
                 velocity: np.ndarray, out: np.ndarray) -> None:
        """Predict (where Δt > 0) and update the kept tracks together; write them back."""
        b, s = np.array(where).T
        x = np.stack([kf.x for kf in kept])
        p = np.stack([kf.P for kf in kept])
        moved = steps > 0
        if moved.any():
            models = [_motion_model(float(dt), self.cfg.accel_std) for dt in steps[moved]]
            f = np.stack([fq[0] for fq in models])
            q = np.stack([fq[1] for fq in models])
            x[moved] = (f @ x[moved][..., None])[..., 0]
            p[moved] = (f @ p[moved]) @ f.transpose(0, 2, 1) + q
        z = np.concatenate([position[b, 0, s], velocity[b, 0, s]], axis=-1)
        y = z - x
        gain = p @ np.linalg.inv(p + self.r)
        x = x + (gain @ y[..., None])[..., 0]
        i_kh = EYE - gain
        p = (i_kh @ p) @ i_kh.transpose(0, 2, 1) + (gain @ self.r) @ gain.transpose(0, 2, 1)
        for kf, xi, pi in zip(kept, x, p):
            kf.x, kf.P = xi, pi
        out[b, 0, s] = x[:, 2:4]
