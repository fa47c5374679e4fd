"""Direct tests of two small cores: the replay memory (D and D_w) and the stacked neighbour
trackers a batched decision runs in place of one filterpy call per track."""

from __future__ import annotations

import numpy as np

from uav_nav_policy.networks.replay import Memory
from uav_nav_policy.policies.tracker_batch import StackedTrackers
from uav_nav_policy.policies.velocity_filter import FilterConfig, NeighbourTracker


def test_the_memory_keeps_the_newest_pairs_samples_only_what_it_holds_and_restores():
    memory = Memory(capacity=4, width=2)
    memory.add(np.array([[0, 0], [1, 1], [2, 2]], dtype=np.float32), np.array([0, 1, 2], dtype=np.float32))
    assert memory.size == 3
    x, y = memory.sample(np.random.default_rng(0), 50)
    assert set(y.tolist()) <= {0.0, 1.0, 2.0} and np.all(x[:, 0] == y)
    memory.add(np.array([[k, k] for k in range(3, 10)], dtype=np.float32), np.arange(3, 10, dtype=np.float32))
    assert memory.size == 4 and sorted(memory.y.tolist()) == [6.0, 7.0, 8.0, 9.0]  # the newest four
    copy = Memory(capacity=4, width=2)
    copy.restore(memory.state())
    assert copy.size == 4 and copy.head == memory.head and np.array_equal(copy.x, memory.x)
    copy.add(np.array([[10, 10]], dtype=np.float32), np.array([10.0], dtype=np.float32))
    memory.add(np.array([[10, 10]], dtype=np.float32), np.array([10.0], dtype=np.float32))
    assert np.array_equal(copy.y, memory.y)   # the restored ring overwrites the same slot


def test_stacked_trackers_equal_each_uavs_own_tracker_step_by_step():
    """Rows of a batched decision give the velocities each UAV's NeighbourTracker gives alone:
    new tracks, continued ones, a gap past the timeout (restart) and a neighbour that leaves."""
    cfg = FilterConfig()
    rng = np.random.default_rng(7)
    alone = [NeighbourTracker(cfg) for _ in range(3)]
    stacked_rows = [NeighbourTracker(cfg) for _ in range(3)]
    slots = 4
    for step, stamp in enumerate([0.0, 0.5, 1.0, 1.5, 4.0, 4.5]):
        ids = np.tile(np.arange(slots), (3, 1, 1))
        mask = rng.random((3, 1, slots)) < 0.8
        mask[:, 0, 3] = step < 3                       # neighbour 3 leaves after three steps
        position = rng.normal(100.0, 20.0, (3, 1, slots, 2))
        velocity = rng.normal(0.0, 3.0, (3, 1, slots, 2))
        together = StackedTrackers(stacked_rows, cfg).update(ids, mask, position, velocity, stamp)
        for b, tracker in enumerate(alone):
            for s in np.flatnonzero(mask[b, 0]):
                one = tracker.update(int(ids[b, 0, s]), position[b, 0, s], velocity[b, 0, s], stamp)
                np.testing.assert_allclose(together[b, 0, s], one, rtol=1e-12, atol=1e-12)
            tracker.prune(stamp)
        assert [sorted(t.tracks) for t in alone] == [sorted(t.tracks) for t in stacked_rows]
