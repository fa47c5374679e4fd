"""The dense-fleet setting (``uav_msgs_py.fleets``: beyond 8 UAVs each UAV observes 10 neighbours;
up to 8 the paper's 4) and the learned navigator's ORCA shield: the networks read their trained
J_n nearest slots of a larger observation, and the shield is what cuts the collisions of a
crowded fleet."""

import numpy as np
import pytest

from uav_msgs_py.fleets import DENSE_OBSERVED_NEIGHBOURS, PAPER_FLEET_MAX, for_fleet, is_dense
from uav_msgs_py.observation import nearest_neighbours
from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.policies.orca_local import PerUavOrcaPolicy
from uav_nav_policy.policies.registry import make_policy
from uav_sim_world.cases import Case, CaseGenerator
from uav_sim_world.world import BatchedWorld
from uav_harness.evaluate import run_policy


@pytest.fixture(scope="module")
def paper():
    return load_scenario("paper")


def test_the_paper_fleets_keep_the_papers_setting_and_dense_ones_observe_more(paper):
    assert for_fleet(paper, PAPER_FLEET_MAX) is paper and not is_dense(PAPER_FLEET_MAX)
    dense = for_fleet(paper, PAPER_FLEET_MAX + 1)
    assert dense.uav.observed_neighbours == DENSE_OBSERVED_NEIGHBOURS
    assert dense.uav.radius_m == paper.uav.radius_m and dense.radio == paper.radio
    assert make_policy("rltcw-sp", agents=2).shield is not None
    assert make_policy("rltcw-sp", agents=64, shield=False).shield is None


def test_the_networks_read_their_trained_nearest_slots_of_a_larger_observation(paper):
    dense = for_fleet(paper, 12)
    world = BatchedWorld(dense, [CaseGenerator(dense).make("circle", 12, 2_000_000)])
    obs = world.observe()
    assert obs.neighbour_mask.shape[-1] == DENSE_OBSERVED_NEIGHBOURS
    near = nearest_neighbours(obs, 4)
    assert near.neighbour_position.shape[-2] == 4
    np.testing.assert_array_equal(near.neighbour_id, obs.neighbour_id[..., :4])
    assert nearest_neighbours(near, 4) is near
    policy = make_policy("rltcw-sp", agents=12, shield=False)
    policy.reset(dense, *world.shape)
    unshielded_paper = make_policy("rltcw-sp", agents=12, shield=False)
    unshielded_paper.reset(paper, *world.shape)
    # without the shield, the extra slots change nothing: the policy decides on the nearest four
    np.testing.assert_array_equal(policy.act(obs), unshielded_paper.act(near))


def test_the_shield_keeps_a_free_velocity_and_turns_a_head_on_one(paper):
    head_on = Case(0, "head-on", np.array([[150.0, 150.0], [180.0, 150.0]]),
                   np.array([[350.0, 150.0], [20.0, 150.0]]))
    obs = BatchedWorld(paper, [head_on]).observe()
    shield = PerUavOrcaPolicy()
    shield.reset(paper, 1, 2)
    away = -(obs.goal - obs.position)
    away *= paper.uav.max_speed_mps / np.linalg.norm(away, axis=-1, keepdims=True)
    np.testing.assert_allclose(shield.avoid(obs, away), away, atol=1e-6)
    towards = obs.goal - obs.position
    towards *= paper.uav.max_speed_mps / np.linalg.norm(towards, axis=-1, keepdims=True)
    turned = shield.avoid(obs, towards)
    assert not np.allclose(turned, towards, atol=1e-3)
    # more rows than it was reset for: it makes the simulators it needs
    twice = shield.avoid(type(obs)(**{k: (v if k in ("step", "time_s") else np.concatenate([v, v]))
                                      for k, v in vars(obs).items()}), np.concatenate([towards, towards]))
    np.testing.assert_allclose(twice, np.concatenate([turned, turned]), atol=1e-12)


def test_the_shield_cuts_the_collisions_of_a_crowded_fleet(paper):
    agents = 16
    dense = for_fleet(paper, agents)
    cases = CaseGenerator(dense).make_many("circle", agents, 1_000_000, 2)
    shielded = run_policy(dense, make_policy("rltcw-sp", agents=agents), cases).metrics
    bare = run_policy(dense, make_policy("rltcw-sp", agents=agents, shield=False), cases).metrics
    assert shielded.collision_rate < bare.collision_rate, (shielded, bare)
