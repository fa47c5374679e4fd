"""Kinematics, continuous collision detection and each terminal outcome of the batched world."""

import numpy as np
import pytest

from uav_msgs_py.geometry import first_contact_time, min_distance_in_step
from uav_msgs_py.scenario import load_scenario
from uav_sim_world.cases import Case
from uav_sim_world.kinematics import apply_limits
from uav_sim_world.world import BatchedWorld, Outcome


@pytest.fixture(scope="module")
def paper():
    return load_scenario("paper")


def covered_point(scenario, near):
    """A position inside coverage close to ``near`` (the mast of a GBS is always covered)."""
    from uav_cellular_model.coverage import coverage_map

    cov = coverage_map(scenario)
    grid = np.stack(np.meshgrid(cov.xs, cov.ys), axis=-1)[cov.covered]
    return grid[np.argmin(np.hypot(*(grid - near).T))]


def test_speed_is_clipped_to_vmax():
    v, _ = apply_limits(np.array([[30.0, 40.0]]), np.array([np.arctan2(4, 3)]), 10.0, np.pi / 4)
    assert np.hypot(*v[0]) == pytest.approx(10.0)
    assert np.arctan2(v[0, 1], v[0, 0]) == pytest.approx(np.arctan2(4, 3))


def test_heading_change_is_clipped_to_turn_limit():
    v, heading = apply_limits(np.array([[-5.0, 0.0]]), np.array([0.0]), 10.0, np.radians(45))
    assert abs(heading[0]) == pytest.approx(np.radians(45))
    assert np.hypot(*v[0]) == pytest.approx(5.0)


def test_stop_keeps_heading_and_nan_command_is_a_stop():
    v, heading = apply_limits(np.array([[0.0, 0.0], [np.nan, 1.0]]), np.array([1.0, -2.0]), 10.0, 0.5)
    assert np.all(v == 0.0)
    assert heading.tolist() == [1.0, -2.0]


def test_continuous_detection_catches_pass_through_inside_one_step():
    # Head-on, 12 m before and 12 m after the step: both ends clear of the 10 m contact distance.
    rel_p = np.array([-12.0, 0.0])
    rel_v = np.array([24.0, 0.0])
    assert np.hypot(*rel_p) > 10.0 and np.hypot(*(rel_p + rel_v * 1.0)) > 10.0
    assert min_distance_in_step(rel_p, rel_v, 1.0) == pytest.approx(0.0)
    assert first_contact_time(rel_p, rel_v, np.array(10.0), 1.0) == pytest.approx(2.0 / 24.0)
    assert first_contact_time(np.array([-3.0, 0.0]), rel_v, np.array(10.0), 1.0) == 0.0
    assert first_contact_time(np.array([-40.0, 0.0]), rel_v, np.array(10.0), 1.0) == np.inf


def world_for(scenario, starts, goals, **kw):
    case = Case(2_000_000, "constructed", np.asarray(starts, float), np.asarray(goals, float))
    return BatchedWorld(scenario, [case], **kw)


def grazing_pair(scenario):
    """Two UAVs that graze: 10.3 m apart at both ends of the first step, 9 m at its middle."""
    a = covered_point(scenario, scenario.active_gbs_xy[0])
    return a, a + [5.0, -9.0]


def test_two_uavs_overlapping_only_inside_a_step_collide(paper):
    a, b = grazing_pair(paper)
    world = world_for(paper, [a, b], [a + [200, 0], b - [200, 0]])
    report = world.step(np.array([[[10.0, 0.0], [-10.0, 0.0]]]))
    assert report.events[0].tolist() == [Outcome.COLLISION, Outcome.COLLISION]
    contact = (5.0 - np.sqrt(100.0 - 81.0)) / 20.0
    assert world.end_time[0, 0] == pytest.approx(contact)
    assert np.hypot(*(a + [5.0, 0] - (b - [5.0, 0]))) > 10.0  # the step's end positions are clear


def run_until_done(world, command_fn, limit=2000):
    for _ in range(limit):
        if world.done:
            return
        world.step(command_fn(world.observe()))
    raise AssertionError("world never finished")


def toward_goal(obs):
    d = obs.goal - obs.position
    n = np.hypot(d[..., 0], d[..., 1])[..., None]
    return np.where(n > 0, d / np.maximum(n, 1e-9) * np.minimum(10.0, n / 0.5), 0.0)


def test_success_is_reached_and_timed(paper):
    from uav_sim_world.cases import CaseGenerator

    case = CaseGenerator(paper).make("random", 1, 2_000_000)
    world = BatchedWorld(paper, [case], disconnection_ends_flight=False)
    run_until_done(world, toward_goal)
    assert world.outcome[0, 0] == Outcome.SUCCESS
    assert world.end_time[0, 0] == pytest.approx(world.straight_time[0, 0], abs=1e-6)


def test_disconnection_at_a_check_instant(paper):
    # Hover far from every GBS in a hole: disconnected at the first check (t = n_t steps).
    from uav_cellular_model.coverage import coverage_map

    cov = coverage_map(paper)
    grid = np.stack(np.meshgrid(cov.xs, cov.ys), axis=-1)
    hole = grid[np.unravel_index(np.argmin(cov.sinr_db), cov.sinr_db.shape)]
    world = world_for(paper, [hole], [hole + [0, 150.0] if hole[1] < 150 else hole - [0, 150.0]])
    for step in range(paper.timing.check_every):
        assert world.outcome[0, 0] == Outcome.FLYING
        world.step(np.zeros((1, 1, 2)))
    assert world.outcome[0, 0] == Outcome.DISCONNECTION
    assert world.end_time[0, 0] == pytest.approx(paper.timing.connectivity_window_s)


def test_stuck_when_not_arrived_within_three_straight_line_times(paper):
    g = paper.active_gbs_xy[0]
    a = covered_point(paper, g)
    goal = a + [150.0, 0.0]
    world = world_for(paper, [a], [goal], disconnection_ends_flight=False)
    run_until_done(world, lambda obs: np.zeros((1, 1, 2)))
    assert world.outcome[0, 0] == Outcome.STUCK
    assert world.end_time[0, 0] == pytest.approx(3 * 150.0 / 10.0)


def test_collision_with_static_obstacle():
    scenario = load_scenario("obstacles")
    x, y, radius = scenario.obstacles[0]
    start = np.array([x - radius - 5.0 - 3.0, y])
    world = world_for(scenario, [start], [start + [200.0, 0.0]], disconnection_ends_flight=False)
    world.step(np.array([[[10.0, 0.0]]]))
    assert world.outcome[0, 0] == Outcome.COLLISION
    assert world.end_time[0, 0] == pytest.approx(0.3)


def test_departed_uav_is_not_observed_or_moved(paper):
    a, b = grazing_pair(paper)
    c = a + [0.0, 30.0]
    world = world_for(paper, [a, b, c], [a + [200, 0], b - [200, 0], c + [0, 150]],
                      disconnection_ends_flight=False)
    world.step(np.array([[[10.0, 0.0], [-10.0, 0.0], [0.0, 0.0]]]))
    frozen = world.position[0, :2].copy()
    obs = world.observe()
    assert obs.neighbour_mask[0, 2].sum() == 0
    world.step(np.full((1, 3, 2), 10.0))
    assert np.array_equal(world.position[0, :2], frozen)


def test_measurements_reproducible_for_a_seed(paper):
    from uav_sim_world.cases import CaseGenerator

    cases = CaseGenerator(paper).make_many("random", 2, 2_000_000, 3)
    worlds = [BatchedWorld(paper, cases) for _ in range(2)]
    for w in worlds:
        for _ in range(5):
            w.step(toward_goal(w.observe()))
    assert np.array_equal(worlds[0].sinr_db, worlds[1].sinr_db)
    assert np.array_equal(worlds[0].position, worlds[1].position)


def test_velocity_response_integrates_the_first_order_loop():
    from uav_msgs_py.geometry import velocity_response

    v0, setpoint, tau, dt = np.array([3.0, -2.0]), np.array([-4.0, 6.0]), 0.3, 0.5
    assert velocity_response(v0, setpoint, 0.0, dt) == (setpoint, setpoint)
    fine, v, moved = 20_000, v0.copy(), np.zeros(2)
    for _ in range(fine):               # Euler on dv/dt = (setpoint - v) / tau
        moved += v * dt / fine
        v += (setpoint - v) / tau * dt / fine
    mean, final = velocity_response(v0, setpoint, tau, dt)
    np.testing.assert_allclose(mean * dt, moved, atol=1e-3)
    np.testing.assert_allclose(final, v, atol=1e-3)
    spans = np.array([[0.5], [2.0]])    # one duration per row
    means, _ = velocity_response(np.stack([v0, v0]), setpoint, tau, spans)
    np.testing.assert_allclose(means[1], velocity_response(v0, setpoint, tau, 2.0)[0])


def test_a_lagging_vehicle_moves_by_the_loops_mean_and_reports_its_final_velocity(paper):
    from dataclasses import replace

    lagging = replace(paper, uav=replace(paper.uav, velocity_time_constant_s=0.3))
    a = covered_point(paper, paper.active_gbs_xy[0])
    worlds = [world_for(s, [a, a + [0.0, 60.0]], [a + [200, 0], a + [200, 60]]) for s in (paper, lagging)]
    command = np.array([[[10.0, 0.0], [10.0, 0.0]]])
    ideal, lag = (w.step(command) for w in worlds)
    np.testing.assert_allclose(ideal.velocity, command)
    k = 1.0 - np.exp(-0.5 / 0.3)
    expected_mean = 10.0 * (1.0 - 0.3 * k / 0.5)
    np.testing.assert_allclose(lag.velocity[0, :, 0], expected_mean)
    np.testing.assert_allclose(worlds[1].position[0, :, 0] - a[0], expected_mean * 0.5)
    np.testing.assert_allclose(worlds[1].observe().velocity[0, :, 0], 10.0 * k)
    worlds[1].step(np.zeros((1, 2, 2)))  # a stop decays the velocity; the UAV coasts on
    np.testing.assert_allclose(worlds[1].velocity[0, :, 0], 10.0 * k * np.exp(-0.5 / 0.3))


def test_ideal_vehicle_scenarios_keep_the_papers_kinematics():
    assert load_scenario("paper").uav.velocity_time_constant_s == 0.0
    assert load_scenario("autopilot").uav.velocity_time_constant_s == pytest.approx(0.3)
