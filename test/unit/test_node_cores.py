"""The cores the ROS nodes adapt, without ROS: what makes a ROS run equal to a core run.

- ``FleetView`` (policy node) builds, from what the topics carry, the same observation the
  batched world builds for that UAV;
- ``PerUavOrcaPolicy`` (ORCA from one UAV's observation) flies exactly like ``JointOrcaPolicy``;
- ``RadioModel.measure_uav`` and ``measure_uavs`` (cellular node) reproduce ``measure_episodes`` per UAV;
- ``SimSession`` (sim node) applies the command-timeout and stamp rules;
- ``Decider`` falls back with a clear error.
"""

import numpy as np
import pytest

from uav_msgs_py.observation import OBSTACLE_ID_BASE, ROW_FIELDS
from uav_msgs_py.scenario import load_scenario
from uav_cellular_model.radio import RadioModel
from uav_msgs_py.odometry import OdomState
from uav_nav_policy.policies.baselines import JointOrcaPolicy
from uav_nav_policy.node.decider import Decider
from uav_nav_policy.node.fleet_view import FleetView, observe_together
from uav_nav_policy.policies.orca_local import PerUavOrcaPolicy
from uav_sim_world.cases import CaseGenerator
from uav_harness.evaluate import run_policy
from uav_sim_world.run_record import outcome_table
from uav_sim_world.sim_session import SimSession
from uav_sim_world.world import BatchedWorld

FIELDS = ("position", "velocity", "heading", "goal", "radius", "max_speed", "neighbour_position",
          "neighbour_velocity", "neighbour_radius", "neighbour_id", "neighbour_mask", "gbs_position")


@pytest.fixture(scope="module", params=["paper", "obstacles"])
def scenario(request):
    return load_scenario(request.param)


def view_of(world: BatchedWorld, j: int, scenario) -> FleetView:
    """A FleetView fed what the topics would carry at the world's current step."""
    view = FleetView(j, scenario, scenario.uav.sensing_range_m)
    t = world.time_s
    view.goal = world.goal[0, j].copy()
    view.set_own(OdomState(t, world.position[0, j].copy(), world.velocity[0, j].copy(),
                       float(world.heading[0, j])))
    for k in range(world.shape[1]):
        if k != j:
            view.add_known(k)
            if world.active[0, k]:
                view.set_peer(k, OdomState(t, world.position[0, k].copy(), world.velocity[0, k].copy(),
                                       float(world.heading[0, k])))
            else:  # a finished UAV's last odometry is a step old, and outcomes report it
                view.set_peer(k, OdomState(t - world.dt, world.position[0, k].copy(), np.zeros(2), 0.0))
    view.set_departed(np.flatnonzero(~world.active[0]))
    return view


def test_fleet_view_observation_equals_the_world_observation(scenario):
    cases = CaseGenerator(scenario).make_many("circle", 5, 2_000_000, 3)
    checked = 0
    for case in cases:
        world = BatchedWorld(scenario, [case])
        policy = JointOrcaPolicy()
        policy.reset(scenario, 1, case.agents)
        while not world.done and world.step_index < 60:
            obs = world.observe()
            for j in np.flatnonzero(world.active[0]):
                mine = view_of(world, j, scenario).observation()
                for name in FIELDS:
                    np.testing.assert_array_equal(getattr(mine, name)[0, 0], getattr(obs, name)[0, j],
                                                  err_msg=f"{name} of UAV {j} at step {world.step_index}")
                assert mine.step == obs.step and mine.time_s == obs.time_s
                checked += 1
            world.step(policy.act(obs))
    assert checked > 100


def test_observations_built_together_equal_each_built_alone(scenario):
    """A container builds its hosted UAVs' observations in one call: every row is bit for bit
    the UAV's own (peer sets of different sizes, departed peers, a different GBS list)."""
    world = BatchedWorld(scenario, [CaseGenerator(scenario).make("circle", 6, 2_000_003)])
    policy = JointOrcaPolicy()
    policy.reset(scenario, 1, 6)
    checked = 0
    while not world.done and world.step_index < 40:
        views = [view_of(world, j, scenario) for j in np.flatnonzero(world.active[0])]
        if len(views) > 2:
            views[1].peers.pop(max(views[1].peers))  # one view has heard from fewer peers
        for group in (views, views[:1] + [replace_gbs(v) for v in views[1:2]]):
            together = observe_together(scenario, scenario.uav.sensing_range_m,
                                        [v.snapshot() for v in group])
            for r, view in enumerate(group):
                alone = view.observation()
                for name in ROW_FIELDS:
                    np.testing.assert_array_equal(getattr(together, name)[r], getattr(alone, name)[0],
                                                  err_msg=f"{name}, row {r}, step {world.step_index}")
                checked += 1
        world.step(policy.act(world.observe()))
    assert checked > 50


def replace_gbs(view: FleetView) -> FleetView:
    """The view with the GBS list it would have before ``/gbs`` arrived, in another order."""
    view.gbs_xy = view.gbs_xy[::-1].copy()
    return view


def test_fleet_view_waits_only_for_peers_that_matter():
    sc = load_scenario("paper")
    view = FleetView(0, sc, 100.0)
    view.set_own(OdomState(1.0, np.array([0.0, 0.0]), np.zeros(2), 0.0))
    view.add_known(1)
    view.add_known(2)
    view.add_known(3)
    assert view.waiting_for(1.0) == {1, 2, 3}           # never heard from
    view.set_peer(1, OdomState(1.0, np.array([50.0, 0.0]), np.zeros(2), 0.0))    # up to date
    view.set_peer(2, OdomState(0.5, np.array([300.0, 0.0]), np.zeros(2), 0.0))   # far: cannot matter
    view.set_peer(3, OdomState(0.5, np.array([104.0, 0.0]), np.zeros(2), 0.0))   # may have come in range
    assert view.waiting_for(1.0) == {3}
    view.set_departed([3])
    assert view.waiting_for(1.0) == set()
    view.sinr_expected = True
    assert view.waiting_for(1.0) == {"sinr"}
    view.give_up({"sinr"})
    assert view.waiting_for(1.0) == set()
    view.set_sinr(1.0, 3.0)
    assert view.sinr_for(1.0) == 3.0 and np.isnan(view.sinr_for(5.0))
    # Stale peers are not observed; obstacles are, with their ids.
    obs = view.observation() if view.goal is not None else None
    assert obs is None
    view.goal = np.array([200.0, 0.0])
    obs = view.observation()
    assert obs.neighbour_id[0, 0].tolist() == [1, -1, -1, -1]
    sc_obst = load_scenario("obstacles")
    v2 = FleetView(0, sc_obst, 1000.0)
    v2.goal = np.zeros(2)
    v2.set_own(OdomState(0.0, sc_obst.obstacles[0, :2] + [0.0, 30.0], np.zeros(2), 0.0))
    assert v2.observation().neighbour_id[0, 0, 0] == OBSTACLE_ID_BASE


@pytest.mark.parametrize("kind,agents", [("random", 3), ("circle", 6), ("swap", 4)])
def test_observed_orca_flies_like_joint_orca(kind, agents):
    sc = load_scenario("paper")
    cases = CaseGenerator(sc).make_many(kind, agents, 2_000_000, 6)
    joint = run_policy(sc, JointOrcaPolicy(), cases, record=len(cases))
    local = run_policy(sc, PerUavOrcaPolicy(), cases, record=len(cases))
    for a, b in zip(joint.trajectories, local.trajectories):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(joint.outcome, local.outcome)


def test_measure_uav_reproduces_the_batched_measurement():
    for name in ("paper", "de1"):
        radio = RadioModel(load_scenario(name))
        rng = np.random.default_rng(3)
        for _ in range(10):
            agents = int(rng.integers(1, 12))
            pos = rng.uniform(0, 300, (1, agents, 2))
            seed, step = int(rng.integers(0, 3_000_000)), int(rng.integers(0, 400))
            sinr, serving = radio.measure_episodes(pos, radio.fading([seed], agents), step,
                                                   np.ones((1, agents), dtype=bool))
            for j in range(agents):
                assert radio.measure_uav(pos[0, j], seed, step, j) == (sinr[j], serving[j])
            some = sorted(rng.choice(agents, size=int(rng.integers(1, agents + 1)), replace=False).tolist())
            together = radio.measure_uavs(pos[0, some], seed, step, some)  # the cellular node's batch
            np.testing.assert_array_equal(together[0], sinr[some])
            np.testing.assert_array_equal(together[1], serving[some])


def test_measure_uav_reproduces_any_uav_of_a_large_batch():
    """Bit-exact whichever UAVs a step measures, however many, and in whatever order of steps."""
    radio = RadioModel(load_scenario("paper"))
    rng = np.random.default_rng(4)
    batch, agents = 96, 8
    pos = rng.uniform(0, 400, (batch, agents, 2))
    seeds = [int(s) for s in rng.integers(0, 3_000_000, batch)]
    fading = radio.fading(seeds, agents)
    for step in (0, 1, 9, 7, 300):
        which = rng.random((batch, agents)) < 0.6
        sinr, serving = radio.measure_episodes(pos, fading, step, which)
        assert sinr.shape == serving.shape == (int(which.sum()),)
        for m, (b, j) in enumerate(zip(*np.nonzero(which))):
            if m % 5 == 0:
                assert radio.measure_uav(pos[b, j], seeds[b], step, int(j)) == (sinr[m], serving[m])


def test_sim_session_command_rules():
    sc = load_scenario("paper")
    case = CaseGenerator(sc).make("random", 2, 2_000_000)
    s = SimSession(sc, case, cmd_timeout_s=0.5)
    assert s.missing() == [0, 1]
    assert s.submit(0, 0.5, np.array([1.0, 0.0])) is not None   # from the future
    assert s.submit(0, 0.0, np.array([5.0, 0.0])) is None
    assert s.missing() == [1]
    s.step()                                                   # UAV 1 holds
    assert s.held.tolist() == [0, 1] and np.hypot(*s.velocity(1)) == 0.0
    assert np.hypot(*s.velocity(0)) == pytest.approx(5.0)
    assert s.missing() == [0, 1]
    s.step()                                                   # 0.5 s old: still used
    assert s.held.tolist() == [0, 2]
    s.step()                                                   # 1.0 s old: dropped, hold
    assert s.held.tolist() == [1, 3] and np.hypot(*s.velocity(0)) == 0.0
    assert s.submit(0, 0.5, np.array([1.0, 0.0])) is None
    assert s.submit(0, 0.0, np.array([1.0, 0.0])) is not None  # older than the one held
    record = s.record()
    assert len(record["positions"]) == 4 and record["outcomes"] == ["flying", "flying"]
    assert "SR 0.000" in outcome_table(record)


def test_decider_falls_back_loudly():
    sc = load_scenario("paper")
    errors = []
    d = Decider("no-such-policy", None, sc, fallback="orca", report=errors.append)
    assert d.variant == "orca" and d.error and "falling back to 'orca'" in errors[0]
    errors.clear()
    d = Decider("no-such-policy", None, sc, fallback="hold", report=errors.append)
    assert d.variant == "hold" and d.policy is None and "holding" in errors[0]
    d = Decider("straight", None, sc, report=errors.append)
    assert d.variant == "straight" and d.error is None


def test_graph_scans_slow_down_while_nothing_changes_and_speed_up_on_news():
    """ScanBackoff: a scan every tick while scans find something or nothing is known, then 2, 4,
    4 (the cap) ticks of 0.5 s apart while they find nothing; news brings the next scan back to
    the next tick."""
    from uav_msgs_py.node_main import ScanBackoff

    now = [0.0]
    scans = ScanBackoff(0.5, 2.0, clock=lambda: now[0])

    def ticks_until_due() -> int:
        for tick in range(1, 20):
            now[0] += 0.5 + (0.002 if tick % 2 else -0.002)  # a timer's jitter either way
            if scans.due():
                return tick
        raise AssertionError("never due")

    assert scans.due()
    scans.scanned(found=0, known=0)  # nothing in the graph yet
    assert ticks_until_due() == 1
    scans.scanned(found=3, known=3)
    assert ticks_until_due() == 1
    gaps = []
    for _ in range(4):
        scans.scanned(found=0, known=3)
        gaps.append(ticks_until_due())
    assert gaps == [2, 4, 4, 4]
    scans.scanned(found=1, known=4)
    assert ticks_until_due() == 1
    assert ScanBackoff(1.0, 0.5).max_period_s == 1.0  # a cap below the period is the period
