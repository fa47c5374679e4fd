"""The referee judges observed flights by the simulator's rules.

A world's own flight, replayed into a ``Referee`` as odometry and SINR messages would bring it
(one sample per step, in the world's stamps), gets the same outcome, end time and closest
approach for every UAV; samples that arrive between steps are interpolated; a silent UAV is
judged late on its extrapolated track.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_msgs_py.outcomes import Outcome
from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.policies.baselines import JointOrcaPolicy, StraightPolicy
from uav_sim_world.cases import CaseGenerator
from uav_sim_world.referee import Referee, Track
from uav_sim_world.world import BatchedWorld


def fly(scenario, case, policy):
    """A one-episode world flight as odometry would report it: per step, where each UAV would be
    had it flown the whole step (a real vehicle does not stop at its terminal event), its
    velocity, and the measured SINR."""
    world = BatchedWorld(scenario, [case], record=True)
    policy.reset(scenario, 1, case.agents)
    xy, velocity, sinr = [world.position[0].copy()], [world.velocity[0].copy()], [world.sinr_db[0].copy()]
    while not world.done:
        before = world.position[0].copy()
        report = world.step(policy.act(world.observe()))
        xy.append(before + report.velocity[0] * world.dt)
        velocity.append(report.velocity[0].copy())
        sinr.append(world.sinr_db[0].copy())
    return world, np.array(xy), np.array(velocity), np.array(sinr)


@pytest.mark.parametrize("kind,policy", [("swap", StraightPolicy), ("random", StraightPolicy),
                                         ("random", JointOrcaPolicy), ("circle", JointOrcaPolicy)])
def test_a_replayed_flight_gets_the_worlds_outcomes(kind, policy):
    scenario = load_scenario("paper")
    outcomes = set()
    for seed in range(2_000_000, 2_000_006):
        case = CaseGenerator(scenario).make(kind, 4, seed)
        world, xy, v, sinr = fly(scenario, case, policy())
        referee = Referee(scenario, case)
        dt = world.dt
        for j in range(case.agents):
            referee.add_odometry(j, 0.0, xy[0, j], v[0, j])
        referee.begin(0.0)
        for k in range(1, len(xy)):
            for j in range(case.agents):
                if world.end_time[0, j] >= (k - 1) * dt or math.isnan(world.end_time[0, j]):
                    referee.add_odometry(j, k * dt, xy[k, j], v[k, j])
                    referee.add_sinr(j, k * dt, float(sinr[k, j]))
            while referee.due(now_s=k * dt):
                referee.judge()
        judged = referee.world
        assert judged.done
        np.testing.assert_array_equal(judged.outcome, world.outcome)
        np.testing.assert_allclose(judged.end_time, world.end_time, atol=1e-6)
        np.testing.assert_allclose(judged.min_separation, world.min_separation, atol=1e-6)
        outcomes |= set(world.outcome[0].tolist())
    assert len(outcomes) >= 2, outcomes  # the cases exercise more than one rule


def test_a_track_interpolates_between_samples_and_extrapolates_past_the_newest():
    track = Track()
    track.add(1.0, np.array([0.0, 0.0]), np.array([2.0, 0.0]))
    track.add(1.5, np.array([1.0, 1.0]), np.array([2.0, 2.0]))
    track.add(1.2, np.array([9.0, 9.0]), np.array([0.0, 0.0]))   # reordered: dropped
    np.testing.assert_allclose(track.at(1.25), [0.5, 0.5])
    np.testing.assert_allclose(track.at(2.0), [2.0, 2.0])
    np.testing.assert_allclose(track.at(0.5), [-1.0, 0.0])


def test_a_silent_uav_is_judged_late_on_its_extrapolated_track():
    scenario = load_scenario("paper")
    case = CaseGenerator(scenario).make("random", 2, 2_000_000)
    referee = Referee(scenario, case, late_s=1.0)
    for j in range(2):
        referee.add_odometry(j, 0.0, case.starts[j], np.zeros(2))
    referee.begin(0.0)
    referee.add_odometry(0, referee.dt, case.starts[0], np.zeros(2))
    assert not referee.due(now_s=referee.dt + 0.5)       # uav1 has not reported the step yet
    assert referee.due(now_s=referee.dt + 1.0)            # now it is late
    referee.judge()
    assert referee.world.step_index == 1 and referee.extrapolated.tolist() == [0, 1]
    assert (referee.world.outcome == Outcome.FLYING).all()
