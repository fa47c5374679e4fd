"""ORCA through the real RVO2 library: swap cases with 2 UAVs avoid each other and arrive."""

import numpy as np

from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.policies.baselines import JointOrcaPolicy
from uav_sim_world.cases import SPLITS, CaseGenerator
from uav_harness.evaluate import run_policy
from uav_sim_world.metrics import summarise
from uav_sim_world.world import BatchedWorld, Outcome


def test_orca_swaps_succeed_when_connectivity_is_not_enforced():
    scenario = load_scenario("paper")
    cases = CaseGenerator(scenario).make_many("swap", 2, SPLITS["test"][0], 60)
    world = BatchedWorld(scenario, cases, disconnection_ends_flight=False)
    policy = JointOrcaPolicy()
    policy.reset(scenario, *world.shape)
    while not world.done:
        world.step(policy.act(world.observe()))
    m = summarise(world.outcome, world.end_time, world.straight_time, world.min_separation)
    print(f"ORCA swaps, connectivity not enforced: SR {m.success_rate:.3f} CR {m.collision_rate:.3f}"
          f" min separation {m.min_separation_m:.2f} m; failed checks in"
          f" {np.mean(world.disconnected_checks > 0):.1%} of flights")
    assert m.success_rate >= 0.9
    assert m.collision_rate <= 0.05
    enforced = run_policy(scenario, JointOrcaPolicy(), cases).metrics
    print(f"ORCA swaps, connectivity enforced: SR {enforced.success_rate:.3f}"
          f" DR {enforced.disconnection_rate:.3f}")
    assert enforced.disconnection_rate > 0.0  # ORCA ignores the network, and pays for it
    assert (world.outcome == Outcome.SUCCESS).sum() >= (enforced.success_rate * world.outcome.size)


def test_orca_steers_around_no_fly_discs():
    # RVO2 reads a polygon obstacle's vertices counter-clockwise; clockwise ones (an old bug here)
    # turn the disc inside out and the UAVs flew through it in 65 % of flights.
    scenario = load_scenario("obstacles")
    cases = CaseGenerator(scenario).make_many("random", 1, SPLITS["test"][0], 20)
    m = run_policy(scenario, JointOrcaPolicy(), cases, disconnection_ends_flight=False).metrics
    assert m.collision_rate == 0.0
    assert m.success_rate == 1.0
