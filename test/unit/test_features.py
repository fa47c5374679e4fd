"""Agent-centric features, the action set and the velocity filters of the learned navigator."""

import numpy as np
from hypothesis import given, settings, strategies as st

from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.policies.actions import ActionSpace
from uav_nav_policy.networks.features import OWN_FEATURES, sinr_features, value_features
from uav_nav_policy.policies.rltcw import layout_for
from uav_nav_policy.policies.velocity_filter import BatchedVelocityFilter, FilterConfig, NeighbourTracker

SCENARIO = load_scenario("paper")
LAYOUT = layout_for(SCENARIO, "rltcw-sp")


def random_state(rng):
    own = rng.uniform(0, 300, 2)
    return dict(
        position=own, velocity=rng.normal(0, 5, 2), heading=rng.uniform(-np.pi, np.pi),
        goal=rng.uniform(0, 300, 2), radius=5.0, max_speed=10.0,
        nb_position=own + rng.normal(0, 30, (4, 2)), nb_velocity=rng.normal(0, 5, (4, 2)),
        nb_radius=np.full(4, 5.0), nb_mask=np.array([True, True, True, False]),
        gbs_xy=rng.uniform(0, 400, (8, 2)))


def transform(state, angle, shift):
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    out = dict(state)
    for key in ("position", "goal", "nb_position", "gbs_xy"):
        out[key] = state[key] @ rot.T + shift
    for key in ("velocity", "nb_velocity"):
        out[key] = state[key] @ rot.T
    out["heading"] = state["heading"] + angle
    return out


def features(state):
    return value_features(state["position"], np.asarray(state["heading"]),
                          state["goal"], np.asarray(state["radius"]), np.asarray(state["max_speed"]),
                          state["nb_position"], state["nb_velocity"], state["nb_radius"],
                          state["nb_mask"], state["gbs_xy"], LAYOUT)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), angle=st.floats(-np.pi, np.pi),
       dx=st.floats(-500, 500), dy=st.floats(-500, 500))
def test_features_invariant_to_rotating_and_translating_the_world(seed, angle, dx, dy):
    state = random_state(np.random.default_rng(seed))
    moved = transform(state, angle, np.array([dx, dy]))
    a, b = features(state), features(moved)
    assert a.shape == (LAYOUT.value_size,)
    wrap = lambda x: (x + np.pi) % (2 * np.pi) - np.pi  # noqa: E731  (angles compare modulo 2 pi)
    diff = a - b
    angles = np.zeros_like(a, dtype=bool)
    angles[OWN_FEATURES - 1] = True  # own heading in the goal frame
    angles[OWN_FEATURES + 8 * 4 + 1::3] = True
    assert np.allclose(np.where(angles, wrap(diff), diff), 0.0, atol=1e-6)
    sa = sinr_features(state["position"], state["gbs_xy"], LAYOUT)
    sb = sinr_features(moved["position"], moved["gbs_xy"], LAYOUT)
    assert np.allclose(wrap(sa - sb), 0.0, atol=1e-6)


def test_padded_neighbour_slots_are_masked_far_away_at_rest():
    state = random_state(np.random.default_rng(1))
    f = features(state)
    pad = f[OWN_FEATURES + 8 * 3: OWN_FEATURES + 8 * 4]
    assert pad[7] == 0.0 and pad[3] == pad[4] == pad[5] == 0.0
    assert pad[6] == 2 * SCENARIO.uav.sensing_range_m
    assert (f[OWN_FEATURES + 7: OWN_FEATURES + 8 * 3: 8] == 1.0).all()


def test_action_set_respects_kinematic_limits():
    max_turn = np.radians(SCENARIO.uav.max_turn_rate_dps) * SCENARIO.timing.step_s
    space = ActionSpace.build(max_turn)
    heading = np.array([0.3, -2.9])
    vel, new_heading = space.candidates(heading, np.array([10.0, 10.0]))
    assert vel.shape == (2, space.size, 2) and space.size == 46
    speed = np.hypot(vel[..., 0], vel[..., 1])
    assert speed.max() <= 10.0 + 1e-9
    assert np.all(vel[:, -1] == 0.0)
    turn = (new_heading - heading[:, None] + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(turn).max() <= max_turn + 1e-9
    moving = speed > 0
    assert np.allclose(np.arctan2(vel[..., 1], vel[..., 0])[moving], ((new_heading + np.pi) % (2 * np.pi) - np.pi)[moving])


def test_filter_tracks_a_constant_velocity_neighbour():
    rng = np.random.default_rng(3)
    tracker = NeighbourTracker()
    truth = np.array([4.0, -3.0])
    raw_err, est_err = [], []
    for k in range(60):
        t = 0.5 * k
        pos = np.array([10.0, 20.0]) + truth * t + rng.normal(0, 0.5, 2)
        measured = truth + rng.normal(0, 1.0, 2)
        est = tracker.update(7, pos, measured, t)
        if k >= 10:
            raw_err.append(np.linalg.norm(measured - truth))
            est_err.append(np.linalg.norm(est - truth))
    assert np.mean(est_err) < 0.6 * np.mean(raw_err)
    assert np.mean(est_err) < 0.7


def test_filter_drops_stale_tracks():
    tracker = NeighbourTracker(FilterConfig(timeout_s=1.0))
    tracker.update(1, np.zeros(2), np.ones(2), 0.0)
    tracker.prune(5.0)
    assert 1 not in tracker.tracks
    est = tracker.update(1, np.zeros(2), np.array([-2.0, 0.0]), 5.0)
    assert np.allclose(est, [-2.0, 0.0])


def test_batched_filter_matches_filterpy():
    rng = np.random.default_rng(4)
    batched = BatchedVelocityFilter(1, 1, 3)
    trackers = NeighbourTracker()
    for k in range(20):
        t = 0.5 * k
        ids = np.array([[[0, 2]]])
        mask = np.array([[[True, k % 5 != 3]]])
        pos, vel = rng.normal(0, 10, (1, 1, 2, 2)), rng.normal(0, 3, (1, 1, 2, 2))
        got = batched.update(ids, mask, pos, vel, t)
        for s in range(2):
            if mask[0, 0, s]:
                want = trackers.update(int(ids[0, 0, s]), pos[0, 0, s], vel[0, 0, s], t)
                assert np.allclose(got[0, 0, s], want, atol=1e-9)


def test_a_kalman_track_computes_filterpys_kalman_filter_bit_for_bit():
    from filterpy.kalman import KalmanFilter

    from uav_nav_policy.policies.velocity_filter import motion_model, initial_covariance, measurement_noise

    cfg = FilterConfig()
    rng = np.random.default_rng(9)
    trackers = NeighbourTracker(cfg)
    reference = KalmanFilter(dim_x=4, dim_z=4)
    reference.P, reference.H, reference.R = initial_covariance(cfg), np.eye(4), measurement_noise(cfg)
    last = None
    for k in range(40):
        t = 0.1 * k + (0.05 if k % 7 == 3 else 0.0)
        z = np.concatenate([rng.normal(0, 20, 2), rng.normal(0, 4, 2)])
        got = trackers.update(5, z[:2], z[2:], t)
        if last is None:
            reference.x = z.copy()
        else:
            reference.F, reference.Q = motion_model(t - last, cfg.accel_std)
            reference.predict()
            reference.update(z)
        last = t
        track = trackers.tracks[5][0]
        assert np.array_equal(track.x, reference.x) and np.array_equal(track.P, reference.P)
        assert np.array_equal(got, reference.x[2:4])
