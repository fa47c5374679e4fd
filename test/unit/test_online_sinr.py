"""Online SINR learning (the policy node's D_w and background refits), without ROS."""

import time

import numpy as np
import pytest

from uav_msgs_py.scenario import load_scenario
from uav_cellular_model.radio import RadioModel, to_db
from uav_nav_policy.node.online_sinr import OnlineSinrLearner


def _policy(scenario):
    from uav_nav_policy.policies.registry import make_policy

    try:
        return make_policy("rltcw-sp", agents=2, trainable=True)   # online learning trains it
    except Exception as exc:  # noqa: BLE001
        pytest.skip(f"no shipped rltcw-sp model: {exc}")


@pytest.fixture
def one_torch_thread():
    """As in a policy node (torch_threads = 1): no OpenMP threads contending with the refit."""
    import torch

    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)


def test_learner_collects_measurements_and_swaps_in_a_refit_network(one_torch_thread):
    sc = load_scenario("paper")
    policy = _policy(sc)
    policy.reset(sc, 1, 1)
    assert OnlineSinrLearner.for_policy(object(), sc) is None
    learner = OnlineSinrLearner.for_policy(policy, sc, min_samples=60, update_every=30, updates=40,
                                           report=pytest.fail)
    try:
        before = policy.model.sinr_net
        weights = [p.detach().clone() for p in before.parameters()]
        radio = RadioModel(sc)
        rng = np.random.default_rng(0)
        positions = rng.uniform([0, 0], [400, 300], (150, 2))
        sinr, _ = radio.measure(positions, rng)
        # two batches, each waited for: wake-ups that arrive while a refit (or the start-up
        # warm-up) runs are served by one refit, so a single burst may give a single round
        for batch, rounds in ((slice(0, 90), 1), (slice(90, 150), 2)):
            for xy, db in zip(positions[batch], to_db(sinr)[batch]):
                learner.add(xy, sc.active_gbs_xy, float(db))
            deadline = time.monotonic() + 30
            while learner.rounds < rounds and time.monotonic() < deadline:
                time.sleep(0.05)
        assert learner.added == 150 and learner.memory.size == 150
        assert learner.rounds >= 2 and np.isfinite(learner.last_loss)
        after = policy.model.sinr_net
        assert after is not before  # swapped in, never trained in place
        assert all(np.array_equal(w, p.detach()) for w, p in zip(weights, before.parameters()))
        assert any(not np.array_equal(w, p.detach()) for w, p in zip(weights, after.parameters()))
        # the policy keeps deciding with the new network
        level = policy.predict_levels(positions[:5][None], np.broadcast_to(
            sc.active_gbs_xy[:8], (1, 5, 8, 2)))
        assert level.shape == (1, 5)
    finally:
        learner.close()
