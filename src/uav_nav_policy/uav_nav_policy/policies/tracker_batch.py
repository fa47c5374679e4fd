"""Several UAVs' filterpy neighbour trackers updated in one vectorised pass (no rclpy).

``StackedTrackers`` stands in for ``rltcw.TrackerFilter`` in a batched decision: row b is UAV b's
own ``NeighbourTracker``, whose tracks it reads and writes back, with the same rules (a new,
stale or out-of-order track restarts from the observation; others predict by Δt, then update)
and filterpy's equations (``KalmanFilter.predict`` and ``update``, Joseph-form covariance), run
for all tracks of all rows at once instead of one Python call per track.
"""

from __future__ import annotations

import numpy as np

from uav_nav_policy.policies.velocity_filter import FilterConfig, NeighbourTracker, motion_model, prototype_track

EYE = np.eye(4)


class StackedTrackers:
    """The (B, 1) filter of a batched decision over the trackers of B UAVs."""

    def __init__(self, rows: list[NeighbourTracker], cfg: FilterConfig):
        self.rows = rows
        self.cfg = cfg
        self.r = prototype_track(cfg).R  # the cached R every track reads (one StackedTrackers a decision)

    def update(self, ids: np.ndarray, mask: np.ndarray, position: np.ndarray, velocity: np.ndarray,
               stamp_s: float) -> np.ndarray:
        """Fold in the observed slots (B, 1, S); filtered velocities (B, 1, S, 2)."""
        out = np.zeros(mask.shape + (2,))
        kept, rows, slots, steps = [], [], [], []
        for b, tracker in enumerate(self.rows):
            row_ids = ids[b, 0].tolist()
            for s in mask[b, 0].nonzero()[0].tolist():
                key = row_ids[s]
                track = tracker.continued(key, stamp_s)
                if track is None:
                    kf = tracker.start_track(position[b, 0, s], velocity[b, 0, s])
                    out[b, 0, s] = kf.x[2:4]
                else:
                    kf = track[0]
                    kept.append(kf)
                    rows.append(b)
                    slots.append(s)
                    steps.append(stamp_s - track[1])
                tracker.tracks[key] = (kf, stamp_s)
        if kept:
            self._correct(kept, rows, slots, steps, position, velocity, out)
        for tracker in self.rows:
            tracker.prune(stamp_s)
        return out

    def _correct(self, kept: list, rows: list[int], slots: list[int], steps: list[float],
                 position: np.ndarray, velocity: np.ndarray, out: np.ndarray) -> None:
        """Predict (where Δt > 0) and update the kept tracks (track i in slot ``slots[i]`` of row
        ``rows[i]``) together; write them back."""
        x = np.array([kf.x for kf in kept])  # np.stack's copy, without its Python checks
        p = np.array([kf.P for kf in kept])
        moved = [i for i, dt in enumerate(steps) if dt > 0]
        if moved:
            models = [motion_model(float(steps[i]), self.cfg.accel_std) for i in moved]
            f = np.array([fq[0] for fq in models])
            q = np.array([fq[1] for fq in models])
            x[moved] = (f @ x[moved][..., None])[..., 0]
            p[moved] = (f @ p[moved]) @ f.transpose(0, 2, 1) + q
        z = np.concatenate([position, velocity], axis=-1)[rows, 0, slots]
        y = z - x
        gain = p @ np.linalg.inv(p + self.r)
        x = x + (gain @ y[..., None])[..., 0]
        i_kh = EYE - gain
        p = (i_kh @ p) @ i_kh.transpose(0, 2, 1) + (gain @ self.r) @ gain.transpose(0, 2, 1)
        for kf, xi, pi in zip(kept, x, p):
            kf.x, kf.P = xi, pi
        out[rows, 0, slots] = x[:, 2:4]
