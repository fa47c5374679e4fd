"""Flying deployments the navigator never saw: routes over its own predicted coverage, no UAV
hovering for ever, and ``uav-adapt`` from a scenario file or from recorded bags."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from uav_msgs_py import outgoing, qos
from uav_msgs_py.scenario import load_scenario
from uav_cellular_model.radio import RadioModel, to_db
from uav_nav_policy.networks.nets import RltcwModel
from uav_nav_policy.policies.registry import make_policy, shipped_model
from uav_cellular_model.levels import DISCONNECTED, MARGINAL
from uav_msgs_py.observation import nearest_neighbours
from uav_nav_policy.policies.rltcw import APPROACH_OFF_PROBABILITY, APPROACH_WINDOWS, Progress, RltcwPolicy
from uav_sim_world.world import BatchedWorld
from uav_nav_policy.policies.route_follow import RouteFollower
from uav_nav_policy.policies.routing import GAP_COST, Raster, RouteFields
from uav_sim_world.cases import SPLITS, CaseGenerator
from uav_nav_policy.training.trainer import selection_score
from uav_harness.adapt_cli import BAG_ROUTE_GAP_COST, DECISIONS, main as adapt_main
from uav_harness.model_card import decision_name
from uav_harness.evaluate import run_policy

OUTAGE = """extends: paper
name: outage-test
gbs:
  grid: {rows: 3, cols: 4, spacing_m: 100.0, origin_xy: [50.0, 50.0], jitter_m: 30.0, seed: 11}
  switched_off: [2, 5, 9]
"""
RADIO = """extends: paper
name: radio-test
radio: {tilt_deg: 8.0, beamwidth_3db_deg: 25.0, sinr_threshold_db: -3.5}
uav: {altitude_m: 75.0}
"""


def wall_with_gate(gate_row: int) -> RouteFields:
    """A 40 x 40 raster of 5 m cells cut by an impassable wall at column 20 but one gate."""
    raster = Raster.over(0.0, 200.0, 0.0, 200.0, 5.0)
    passable = np.ones((raster.rows, raster.cols), dtype=bool)
    passable[:, 20] = False
    passable[gate_row, 20] = True
    return RouteFields(raster, np.ones(passable.shape), passable, np.ones(passable.shape, dtype=bool))


def test_the_guide_is_the_goal_on_a_clear_line_and_leads_through_the_gate_otherwise():
    routes = wall_with_gate(gate_row=35)
    start, same_side, across = np.array([[20.0, 100.0]]), np.array([[60.0, 40.0]]), np.array([[180.0, 100.0]])
    point, cost = routes.guide(start, same_side)
    assert np.array_equal(point, same_side) and math.isfinite(cost[0])
    point, _ = routes.guide(start, across)
    gate = routes.raster.centre_of(np.array(35), np.array(20))
    heading = (point[0] - start[0]) / np.linalg.norm(point[0] - start[0])
    to_gate = (gate - start[0]) / np.linalg.norm(gate - start[0])
    assert heading @ to_gate > 0.95       # toward the gate, not straight at the wall


def test_a_goal_off_the_passable_cells_is_reached_from_the_nearest_one():
    routes = wall_with_gate(gate_row=35)
    wall_goal = np.array([102.5, 100.0])   # inside the wall
    field = routes.field(wall_goal)
    assert np.isfinite(field).sum() == routes.passable.sum()       # every passable cell has a route
    assert field.min() == pytest.approx(GAP_COST * 5.0)            # one 5 m cell off, at the gap cost


def test_progress_commits_at_a_check_instant_after_the_patience_and_for_one_window():
    progress = Progress(batch=1, agents=2, check_every=8)
    active = np.ones((1, 2), dtype=bool)
    blind_steps = []
    for step in range(40):
        remaining = np.array([[100.0, 100.0 - 5 * step]])   # uav0 hovers, uav1 makes progress
        blind = progress.committed(step, remaining, active)
        assert not blind[0, 1]
        if blind[0, 0]:
            blind_steps.append(step)
    assert blind_steps[:8] == list(range(16, 24))            # patience 12 steps, then the check at 16


def test_a_stalled_uav_approaches_its_crossing_and_commits_there_at_a_check_instant():
    progress = Progress(batch=1, agents=1, check_every=8)
    active = np.ones((1, 1), dtype=bool)
    blind_steps, approaching = [], []
    for step in range(48):
        ready = np.array([[step >= 26]])     # not at its crossing's start until step 26
        if progress.committed(step, np.array([[100.0]]), active, ready)[0, 0]:
            blind_steps.append(step)
        approaching.append(bool(progress.approach[0, 0]))
    assert blind_steps[:8] == list(range(32, 40))            # the first check instant once ready
    assert approaching[12:32] == [True] * 20 and not any(approaching[32:40])


def test_an_approach_that_gets_no_closer_commits_from_where_the_uav_is():
    routes = two_islands()
    policy = make_policy("rltcw-sp", agents=1)
    policy.reset(load_scenario("paper"), 1, 1)
    policy.routes = lambda: routes             # the two islands instead of the paper's coverage
    n_t = policy.check_every
    hovering = SimpleNamespace(active=np.ones((1, 1), dtype=bool), position=np.array([[[50.0, 22.5]]]),
                               goal=np.array([[[180.0, 22.5]]]), max_speed=np.array([[10.0]]))
    commits = []
    for step in range(80):
        launch, ready = policy.crossing_start(hovering, hovering.goal)
        if policy.progress.committed(step, np.array([[100.0]]), hovering.active, ready)[0, 0]:
            commits.append(step)
        elif policy.progress.approach[0, 0]:
            assert launch[0, 0] == pytest.approx([72.5, 22.5])   # asked about the launch point
    first = policy.progress.patience + APPROACH_WINDOWS * n_t
    assert commits[0] == int(np.ceil(first / n_t) * n_t)   # held back, then at the next check instant


def two_islands() -> RouteFields:
    """Two covered stretches of 5 m cells, columns 0-14 and 22-39, with a 7-cell gap between."""
    raster = Raster.over(0.0, 200.0, 0.0, 50.0, 5.0)
    covered = np.ones((raster.rows, raster.cols), dtype=bool)
    covered[:, 15:22] = False
    return RouteFields(raster, np.where(covered, 1.0, 20.0), np.ones(covered.shape, dtype=bool), covered)


def test_a_crossing_may_start_inside_the_island_where_a_window_still_clears_the_gap():
    raster = Raster.over(0.0, 200.0, 0.0, 50.0, 5.0)
    covered = np.ones((raster.rows, raster.cols), dtype=bool)
    covered[:, 15:18] = False                                # a 3-cell gap: 20 m from column 14 on
    routes = RouteFields(raster, np.where(covered, 1.0, 20.0), np.ones(covered.shape, dtype=bool), covered)
    policy = make_policy("rltcw-sp", agents=2)
    policy.reset(load_scenario("paper"), 1, 2)
    policy.routes = lambda: routes
    policy.progress.approach[:] = True
    # 15 m and 22.5 m short of the launch point (72.5 m): a 40 m window with a 5 m step to spare
    # clears 15 + 20 m, not 22.5 + 20 m
    obs = SimpleNamespace(active=np.ones((1, 2), dtype=bool), position=np.array([[[57.5, 22.5], [50.0, 22.5]]]),
                          goal=np.array([[[180.0, 22.5], [180.0, 22.5]]]), max_speed=np.array([[10.0, 10.0]]))
    _, ready = policy.crossing_start(obs, obs.goal)
    assert ready.tolist() == [[True, False]]


def test_an_approaching_uav_reads_its_predicted_coverage_as_covered_or_not():
    sc = load_scenario("paper")
    world = BatchedWorld(sc, CaseGenerator(sc).make_many("random", 2, SPLITS["validation"][0], 1))
    policy = make_policy("rltcw-sp", agents=2)
    policy.reset(sc, 1, 2)
    obs = nearest_neighbours(world.observe(), policy.layout.neighbours)
    v_hat = policy.filtered_velocity(obs)
    approach = np.ones((1, 2), dtype=bool)
    off = policy.reward.disconnected
    for p_off, binary in ((APPROACH_OFF_PROBABILITY - 0.05, 0.0), (APPROACH_OFF_PROBABILITY + 0.05, off)):
        def uncertain(xy, gbs, p_off=p_off):
            probs = np.zeros(xy.shape[:-1] + (policy.levels.count,))
            probs[..., DISCONNECTED], probs[..., MARGINAL] = p_off, 1.0 - p_off
            return probs
        policy.level_probabilities = uncertain
        plain = policy.one_step(obs, v_hat, np.array([8]))
        near_edge = policy.one_step(obs, v_hat, np.array([8]), approach=approach)
        expected = p_off * off + (1 - p_off) * policy.reward.marginal_sinr
        assert np.allclose(near_edge.reward - plain.reward, binary - expected)
    # at a check instant the link counts as lost where P(disconnected) reaches the threshold,
    # though another level is likelier
    assert not policy.one_step(obs, v_hat, np.array([1])).terminal.any()
    assert policy.one_step(obs, v_hat, np.array([1]), approach=approach).terminal.all()


def test_the_launch_point_is_the_last_covered_cell_before_the_gap_on_the_route():
    routes = two_islands()
    start = np.array([[50.0, 22.5], [50.0, 22.5]])
    goal = np.array([[180.0, 22.5], [60.0, 22.5]])      # across the gap, and on the same island
    edge, gap = routes.launch(start, goal)
    assert edge[0] == pytest.approx([72.5, 22.5])           # column 14's centre
    assert gap[0] == pytest.approx(40.0)                    # from column 14 to column 22
    assert gap[1] == 0.0 and np.array_equal(edge[1], start[1])


def test_a_gap_priced_below_a_coverage_border_is_still_found_as_a_gap():
    cheap = two_islands()
    cheap = RouteFields(cheap.raster, np.where(cheap.covered, 1.0, 1.5), cheap.passable, cheap.covered)
    edge, gap = cheap.launch(np.array([[50.0, 22.5]]), np.array([[180.0, 22.5]]))
    assert edge[0] == pytest.approx([72.5, 22.5]) and gap[0] == pytest.approx(40.0)


@pytest.fixture(scope="module")
def outage(tmp_path_factory):
    path = tmp_path_factory.mktemp("outage") / "outage.yaml"
    path.write_text(OUTAGE)
    return load_scenario(path)


def longest_hover(track: np.ndarray, radius_m: float = 2.0) -> int:
    """The most consecutive steps (T, 2) a UAV stays within ``radius_m`` of where they began."""
    longest = start = 0
    for k in range(1, len(track)):
        if np.hypot(*(track[k] - track[start])) > radius_m:
            start = k
        longest = max(longest, k - start)
    return longest


def test_no_uav_hovers_for_ever_where_three_gbss_are_off(outage):
    cases = CaseGenerator(outage).make_many("random", 2, SPLITS["validation"][0], 24)
    guided = run_policy(outage, make_policy("rltcw-sp", agents=2), cases, record=len(cases))
    unguided = run_policy(outage, make_policy("rltcw-sp", agents=2, route_guidance=False), cases).metrics
    print(f"\nguided SR {guided.metrics.success_rate:.3f} stuck {guided.metrics.stuck_rate:.3f}; "
          f"unguided SR {unguided.success_rate:.3f} stuck {unguided.stuck_rate:.3f}")
    assert guided.metrics.success_rate > unguided.success_rate
    n_t = outage.timing.check_every
    patience = Progress(1, 1, n_t).patience
    for trajectory, outcome in zip(guided.trajectories, guided.outcome):
        for j in range(trajectory.shape[1]):
            flown = trajectory[:, j]
            flown = flown[: np.flatnonzero(np.any(np.diff(flown, axis=0) != 0, axis=1))[-1] + 2]
            # a stall is noticed after the patience and ends by the next check instant at the latest
            assert longest_hover(flown) <= patience + n_t + 1, (outcome, j)


def test_route_guidance_leaves_the_paper_world_as_it_flew():
    scenario = load_scenario("paper")
    cases = CaseGenerator(scenario).make_many("random", 2, SPLITS["validation"][0], 40)
    metrics = run_policy(scenario, make_policy("rltcw-sp", agents=2), cases).metrics
    assert metrics.success_rate >= 0.975 and metrics.stuck_rate == 0.0


def test_uav_adapt_scenario_writes_a_model_and_its_card(tmp_path, capsys):
    scenario = tmp_path / "radio.yaml"
    scenario.write_text(RADIO)
    out = tmp_path / "adapted"
    code = adapt_main(["--scenario", str(scenario), "--out", str(out), "--episodes", "1",
                       "--warmup-cases", "30", "--validation-cases", "20", "--evaluate", "10",
                       "--no-progress"])
    printed = capsys.readouterr().out
    assert code == 0
    model = RltcwModel.load(out / "model.pt")
    assert model.layout.altitude_m == 75.0            # features at the deployment's altitude
    assert model.training["adapted_from"].endswith("rltcw_sp_2uav.pt")
    assert model.training["refit"]["sinr_accuracy_after"] > model.training["refit"]["sinr_accuracy_before"]
    card = (out / "model.md").read_text()
    assert card.count("| `") == 2
    assert "SINR accuracy on the warm-up flights" in printed
    selected = torch.load(out / "best.pt", map_location="cpu", weights_only=False)
    for key, weights in selected["sinr"].items():   # the selected round's SINR network, not the last
        assert torch.equal(weights, model.sinr_net.state_dict()[key])
    sweep = model.training["decision_validation"]
    assert [r["decision"] for r in sweep] == DECISIONS
    chosen = max(sweep, key=selection_score)["decision"]
    assert {key: model.decision[key] for key in chosen} == chosen
    assert f"decision {decision_name(chosen)}" in card
    policy = make_policy("rltcw-sp", model=out / "model.pt")
    assert (policy.planner, policy.route_gap_cost) == (chosen["planner"], chosen["route_gap_cost"])


def test_a_lower_route_gap_cost_crosses_a_predicted_gap_a_higher_one_goes_round():
    passable = np.ones((3, 21), dtype=bool)
    covered = passable.copy()
    covered[1:, 10] = False          # a gap one cell wide, open along row 0 only
    raster = Raster.over(0.0, 21.0, 0.0, 3.0, 1.0)
    start, goal = np.array([[0.5, 2.5]]), np.array([[20.5, 2.5]])
    lengths = {}
    for cost in (1.5, 20.0):
        fields = RouteFields(raster, np.where(covered, 1.0, cost), passable, covered)
        lengths[cost] = float(fields.field(goal[0])[raster.cell_of(start)][0])
    assert lengths[1.5] == pytest.approx(18 + 2 * 1.25)          # straight through the gap
    assert lengths[20.0] == pytest.approx(16 + 4 * math.sqrt(2))  # round it, through row 0
    with pytest.raises(ValueError, match="route_gap_cost"):
        make_policy("rltcw-sp", route_gap_cost=0.5)


def test_uav_adapt_needs_a_scenario_or_bags(tmp_path, capsys):
    assert adapt_main(["--out", str(tmp_path)]) == 2
    assert "give --scenario FILE or --bags" in capsys.readouterr().err
    assert adapt_main(["--scenario", str(tmp_path / "none.yaml"), "--out", str(tmp_path)]) == 2
    assert "scenario file not found" in capsys.readouterr().err
    assert adapt_main(["--scenario", "paper", "--out", str(tmp_path), "--survey-points", "-1"]) == 2
    assert "--survey-points >= 0" in capsys.readouterr().err


def write_flight_bag(path: Path, scenario, seed: int) -> None:
    """A recorded flight as the stack writes it: GBSs, and per UAV odometry and measured SINR
    along a straight line across the area, SINR from the deployment's own radio."""
    from rclpy.serialization import serialize_message
    from rosbags.rosbag2 import StoragePlugin, Writer
    from uav_flight_data.typestore import STORE as store

    from uav_flight_data.qos_map import bag_qos

    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conns = {}

    def put(topic, msgtype, msg, t_s, profile=qos.SENSOR_PUB):
        if topic not in conns:
            conns[topic] = writer.add_connection(topic, msgtype, typestore=store,
                                                 offered_qos_profiles=[bag_qos(profile)])
        writer.write(conns[topic], int(t_s * 1e9) + 1, serialize_message(msg))

    put("/gbs", "geometry_msgs/msg/PoseArray",
        outgoing.gbs_msg(0.0, scenario.active_gbs_xy, scenario.radio.gbs_height_m), 0, qos.LATCHED)
    radio = RadioModel(scenario)
    rng = np.random.default_rng(seed)
    a = scenario.area
    for j in range(3):
        start = rng.uniform([a.x_min, a.y_min], [a.x_max, a.y_max])
        end = rng.uniform([a.x_min, a.y_min], [a.x_max, a.y_max])
        for k in range(60):
            t = 0.5 * k
            xy = start + (end - start) * k / 59
            sinr, serving = radio.measure(xy[None], rng)
            put(f"/uav{j}/odom", "nav_msgs/msg/Odometry",
                outgoing.to_msg(outgoing.odometry(f"uav{j}", t, xy, scenario.uav.altitude_m, 0.0, (1.0, 0.0))), t)
            put(f"/uav{j}/sinr", "uav_interfaces/msg/SinrMeasurement",
                outgoing.to_msg(outgoing.sinr(f"uav{j}", t, float(to_db(sinr[0])), int(serving[0]),
                                     tuple(scenario.active_gbs_xy[int(serving[0])]),
                                     scenario.radio.sinr_threshold_db, -2.0, 5, k)), t)
    writer.close()


def test_uav_adapt_bags_refits_the_sinr_network_and_keeps_the_value_network(tmp_path, capsys):
    scenario = tmp_path / "radio.yaml"
    scenario.write_text(RADIO)
    deployment = load_scenario(scenario)
    bags = [tmp_path / f"flight{i}" for i in range(4)]
    for i, bag in enumerate(bags):
        write_flight_bag(bag, deployment, seed=i)
    out = tmp_path / "from_bags"
    assert adapt_main(["--bags", *map(str, bags), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    base, adapted = RltcwModel.load(shipped_model("rltcw-sp", 2)), RltcwModel.load(out / "model.pt")
    for key, value in base.value_net.state_dict().items():
        assert torch.equal(value, adapted.value_net.state_dict()[key])
    report = adapted.training["sinr_refit"]
    assert report["pairs"] == 4 * 3 * 60
    # the levels are the flights' threshold (-3.5 dB, carried by their SINR messages)
    assert adapted.level_edges_linear[0] == pytest.approx(10 ** -0.35)
    assert report["accuracy_after"] > report["accuracy_before"]
    assert "measurements from 4 bag(s)" in printed and (out / "model.md").is_file()
    # its routes price a predicted gap as chosen for bag-refitted models, and the node reads it
    assert adapted.decision["route_gap_cost"] == BAG_ROUTE_GAP_COST
    assert RltcwPolicy(adapted).route_gap_cost == BAG_ROUTE_GAP_COST
    assert RltcwPolicy(adapted).planner == "lookahead"   # the kept value network decides
    assert "route gap cost: 10" in (out / "model.md").read_text()


def test_uav_adapt_bags_names_a_path_that_is_not_a_bag(tmp_path, capsys):
    assert adapt_main(["--bags", str(tmp_path / "missing"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing" in err[0]


def test_per_gbs_heights_change_the_coverage_a_scenario_file_states(tmp_path):
    base = load_scenario("paper")
    tall = dataclasses.replace(base, gbs_height_m=np.full(len(base.gbs_xy), 45.0))
    probe = np.array([[200.0, 150.0]])
    assert not np.allclose(RadioModel(base).power(probe), RadioModel(tall).power(probe))


def test_family_members_are_seeded_within_the_ranges_and_pins_hold(tmp_path, capsys):
    from uav_msgs_py.scenario import scenario_from_mapping
    from uav_cellular_model import deployments as fam
    from uav_cellular_model.scenario_cli import main as scenario_main

    assert fam.sample_deployment("paper", 2_000_001, radio=True) == fam.sample_deployment(
        "paper", 2_000_001, radio=True)
    for seed in range(2_000_000, 2_000_012):
        member = scenario_from_mapping(fam.sample_deployment("paper", seed, radio=True), f"m{seed}")
        assert fam.ALTITUDE_M[0] <= member.uav.altitude_m <= fam.ALTITUDE_M[1]
        assert fam.TILT_DEG[0] <= member.radio.tilt_deg <= fam.TILT_DEG[1]
        assert fam.BEAMWIDTH_DEG[0] <= member.radio.beamwidth_3db_deg <= fam.BEAMWIDTH_DEG[1]
        assert fam.THRESHOLD_DB[0] <= member.radio.sinr_threshold_db <= fam.THRESHOLD_DB[1]
        assert fam.TAU_S[0] <= member.uav.velocity_time_constant_s <= fam.TAU_S[1]
        assert (~member.gbs_active).sum() <= fam.MAX_OUTAGES
        assert member.gbs_active.sum() >= member.radio.observed_gbs
    city = scenario_from_mapping(fam.sample_deployment("paper", 7, size_m=(3000, 2000), gbs=100,
                                                       outages=3, layout="hexagonal"), "city")
    assert city.area.size == (3000.0, 2000.0) and (~city.gbs_active).sum() == 3
    assert 80 <= len(city.gbs_xy) <= 120
    out = tmp_path / "member.yaml"
    assert scenario_main(["sample", "--seed", "2000002", "--outages", "3", "--out", str(out)]) == 0
    assert (~load_scenario(out).gbs_active).sum() == 3 and out.with_suffix(".png").is_file()


@pytest.mark.parametrize("width,height,count", [(425, 265, 11), (405, 261, 9), (800, 600, 48)])
def test_every_family_layout_places_the_gbs_count_it_draws(width, height, count):
    from uav_cellular_model.deployments import PLACERS

    for kind, place in PLACERS.items():   # a short hexagonal lattice once left 6 of 11 (seed 901027)
        xy = place(np.random.default_rng(0), count, width, height)
        assert len(xy) >= count, kind


def test_training_draws_flyable_family_members_from_training_seeds():
    from uav_nav_policy.training.trainer import TrainConfig
    from uav_harness.train_cli import family_cases

    cfg = TrainConfig(deployment_family="full")
    scenario, cases = family_cases(load_scenario("paper"), cfg, 100_000,
                                   lambda generator: generator.make_many("random", 2, 100_000, 3))
    assert scenario.name.startswith("family-") and [c.agents for c in cases] == [2, 2, 2]
    with pytest.raises(ValueError, match="deployment_family"):
        TrainConfig.from_dict({"deployment_family": "everything"})


def test_surveys_start_the_sinr_memory_with_the_deployment_and_family_members(tmp_path):
    from uav_nav_policy.training.trainer import TrainConfig, Trainer
    from uav_harness.train_cli import SimEpisodeSource
    from uav_sim_world.survey import survey

    paper = load_scenario("paper")
    once = survey(paper, 300, 900_000)
    assert np.array_equal(once.sinr_db, survey(paper, 300, 900_000).sinr_db)     # seeded
    area = paper.area
    assert ((once.positions >= [area.x_min, area.y_min]) & (once.positions <= [area.x_max, area.y_max])).all()
    power = RadioModel(paper).power(once.positions)
    assert np.corrcoef(to_db(power.max(axis=-1)), once.sinr_db)[0, 1] > 0.3       # a measurement, not noise
    cfg = TrainConfig(episodes=0, warmup_cases=10, validation_cases=4, sinr_survey_points=400,
                      sinr_survey_members=4)
    source = SimEpisodeSource(paper, cfg)
    surveys = list(source.surveys())
    assert [len(s.positions) for s in surveys] == [400, 100, 100, 100, 100]
    assert len({s.gbs_xy.tobytes() for s in surveys}) == 5            # four other layouts
    trainer = Trainer(cfg, source, tmp_path)
    trainer.run(progress=False)
    assert trainer.warmup["survey_pairs"] == 800
    assert trainer.sinr_memory.size == 800 + trainer.warmup["sinr_pairs"]
    assert list(SimEpisodeSource(paper, TrainConfig()).surveys()) == []     # off by default


def test_uav_eval_online_sinr_reports_sr_by_batch(tmp_path, capsys):
    from uav_harness.eval_cli import main as eval_main

    scenario = tmp_path / "radio.yaml"
    scenario.write_text(RADIO)
    out = tmp_path / "online.json"
    assert eval_main(["--scenario", str(scenario), "--policy", "rltcw-sp", "--episodes", "8",
                      "--batch", "4", "--online-sinr", "--no-progress", "--json", str(out)]) == 0
    assert "SR by batch of 4:" in capsys.readouterr().out
    batches = json.loads(out.read_text())["online_sinr_batches"]
    assert [b["episodes"] for b in batches] == [4, 4]
    assert batches[1]["measurements"] > batches[0]["measurements"] > 0
    assert eval_main(["--policy", "orca", "--episodes", "2", "--online-sinr", "--no-progress"]) == 2


def _one_uav_at(x: float, step: int, goal_x: float = 60.0) -> SimpleNamespace:
    """The fields ``RouteFollower`` reads of one UAV at (x, 0) flying east at 10 m/s."""
    return SimpleNamespace(position=np.array([[[x, 0.0]]]), goal=np.array([[[goal_x, 0.0]]]),
                           max_speed=np.array([[10.0]]), active=np.array([[True]]), step=step)


def test_the_route_follower_waits_in_coverage_for_a_check_that_would_fall_in_a_gap():
    def straight(xy, goal):
        return np.hypot(*(goal - xy).T)

    def covered(xy):                         # a gap from x = 10 to 20 m
        return (xy[..., 0] < 10.0) | (xy[..., 0] > 20.0)

    follower = RouteFollower(straight, covered, check_every=4)   # 5 m a step, a check every 4 steps
    wait = follower.preferred_velocity(_one_uav_at(5.0, step=2), dt=0.5)   # next check at x = 15
    assert np.array_equal(wait, np.zeros((1, 1, 2)))
    for x, step in ((5.0, 0), (4.0, 3)):  # at a check (a window's flight clears the gap); a covered next check
        go = follower.preferred_velocity(_one_uav_at(x, step=step), dt=0.5)
        assert go[0, 0] == pytest.approx([10.0, 0.0])

    def endless(xy):                         # no coverage after x = 10: waiting would not help
        return xy[..., 0] < 10.0

    on = RouteFollower(straight, endless, check_every=4).preferred_velocity(_one_uav_at(5.0, step=2), dt=0.5)
    assert on[0, 0] == pytest.approx([10.0, 0.0])


def test_the_routes_planner_flies_orca_along_the_predicted_routes():
    scenario = load_scenario("paper")
    cases = CaseGenerator(scenario).make_many("random", 2, SPLITS["test"][0], 8)
    policy, lookahead = (make_policy("rltcw-sp", agents=2, **options)
                         for options in ({"planner": "routes", "route_gap_probability": 0.2}, {}))
    result = run_policy(scenario, policy, cases)
    lookahead.reset(scenario, 1, 2)
    assert policy.shield is not None and policy.routes().covered.mean() < lookahead.routes().covered.mean()
    assert (result.outcome == 1).mean() >= 0.9 and not (result.outcome == 2).any()
    # it times crossings to where coverage ends, on the oracle's 2 m cells; the lookahead's stay 5 m
    assert policy.routes().raster.resolution_m == 2.0 and lookahead.routes().raster.resolution_m == 5.0
    for bad, match in (({"planner": "search"}, "planner"), ({"route_gap_probability": 0.0}, "route_gap_probability")):
        with pytest.raises(ValueError, match=match):
            make_policy("rltcw-sp", **bad)
