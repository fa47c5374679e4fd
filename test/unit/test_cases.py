"""Case generators: reproducible, disjoint between splits, winnable, and truly interacting."""

import numpy as np
import pytest

from uav_msgs_py.geometry import min_distance_in_step
from uav_msgs_py.scenario import load_scenario
from uav_sim_world.cases import SPLITS, CaseGenerator, split_of


@pytest.fixture(scope="module")
def gen():
    return CaseGenerator(load_scenario("paper"))


@pytest.mark.parametrize("kind,agents", [("random", 2), ("random", 5), ("swap", 2), ("circle", 4)])
def test_same_seed_same_case(gen, kind, agents):
    a, b = gen.make(kind, agents, 123), gen.make(kind, agents, 123)
    assert np.array_equal(a.starts, b.starts) and np.array_equal(a.goals, b.goals)
    c = gen.make(kind, agents, 124)
    assert not np.array_equal(a.starts, c.starts)


def test_split_ranges_are_disjoint_and_enforced(gen):
    ranges = sorted(SPLITS.values())
    assert all(hi <= lo for (_, hi), (lo, _) in zip(ranges, ranges[1:]))
    assert split_of(0) == "train" and split_of(SPLITS["test"][0]) == "test"
    with pytest.raises(ValueError, match="not in the train range"):
        gen.make("random", 2, SPLITS["test"][0], split="train")
    train = {tuple(gen.make("random", 2, s).starts.ravel()) for s in range(0, 40)}
    test = {tuple(gen.make("random", 2, s).starts.ravel())
            for s in range(SPLITS["test"][0], SPLITS["test"][0] + 40)}
    assert not train & test


@pytest.mark.parametrize("kind,agents", [("random", 2), ("random", 8), ("swap", 2), ("circle", 5)])
def test_cases_are_winnable_and_far_enough(gen, kind, agents):
    for case in gen.make_many(kind, agents, SPLITS["validation"][0], 15):
        assert case.agents == agents
        for s, g in zip(case.starts, case.goals):
            assert gen.winnable(s, g)
            assert np.hypot(*(g - s)) >= 150.0
            assert gen.cov.is_covered(s) and gen.cov.is_covered(g)


def test_swap_cases_trade_places(gen):
    case = gen.make("swap", 2, 7)
    assert np.array_equal(case.starts[0], case.goals[1]) and np.array_equal(case.starts[1], case.goals[0])


def straight_paths_conflict(case, i, j, vmax=10.0, contact=10.0):
    """Whether i and j, flying straight at v_max from the same instant, come within ``contact``."""
    ti = np.hypot(*(case.goals[i] - case.starts[i])) / vmax
    tj = np.hypot(*(case.goals[j] - case.starts[j])) / vmax
    vi = (case.goals[i] - case.starts[i]) / ti
    vj = (case.goals[j] - case.starts[j]) / tj
    horizon = min(ti, tj)
    return min_distance_in_step(case.starts[i] - case.starts[j], vi - vj, horizon) <= contact


def test_random_cases_guarantee_interaction(gen):
    for case in gen.make_many("random", 4, 500, 20):
        for k in range(1, case.agents):
            assert any(straight_paths_conflict(case, k, j) for j in range(k))


def test_a_seed_whose_first_draw_cannot_be_placed_draws_again_deterministically():
    generator = CaseGenerator(load_scenario("paper"))
    # seed 95 with 5 UAVs: the first draw cannot place agent 4 (it ended uav-eval before)
    a, b = generator.make("random", 5, 95), generator.make("random", 5, 95)
    assert a.agents == 5
    assert np.array_equal(a.starts, b.starts) and np.array_equal(a.goals, b.goals)
