"""Direct tests of the harness's cores: the oracle's route planner (distance fields and the
preferred velocity) and the model card written from a model file and its training log."""

from __future__ import annotations

import csv
import shutil

import numpy as np
import pytest

from uav_harness.model_card import evaluate_and_write_card
from uav_harness.planner import RoutePlanner
from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.policies.registry import MODEL_DIR
from uav_nav_policy.training.trainer import TrainConfig
from uav_sim_world.cases import CaseGenerator
from uav_sim_world.world import BatchedWorld


@pytest.fixture(scope="module")
def paper_planner():
    scenario = load_scenario("paper")
    return scenario, RoutePlanner(CaseGenerator(scenario))


def test_the_distance_field_is_zero_at_the_goal_and_grows_along_the_route(paper_planner):
    _, planner = paper_planner
    goal = np.array([200.0, 150.0])
    field = planner.field(goal)
    row, col = planner.cov.cell_of(goal)
    assert field[row, col] == 0.0
    assert np.all(field[~planner.passable] == np.inf) and np.isfinite(field[planner.passable]).mean() > 0.9
    near, far = planner.route_length(np.array([[210.0, 150.0], [300.0, 150.0]]), goal)
    assert 0.0 < near < far and far >= 100.0 - planner.cov.resolution_m   # no shorter than the line
    assert planner.field(goal) is field                                    # cached per destination


def test_the_preferred_velocity_flies_at_most_v_max_and_heads_for_the_goal(paper_planner):
    scenario, planner = paper_planner
    case = CaseGenerator(scenario).make("random", 2, 2_000_000)
    world = BatchedWorld(scenario, [case])
    obs = world.observe()
    velocity = planner.preferred_velocity(obs, world.dt)
    speed = np.hypot(velocity[..., 0], velocity[..., 1])
    assert np.all(speed <= obs.max_speed + 1e-9)
    to_goal = obs.goal - obs.position
    moving = speed > 0
    assert np.all(np.sum(velocity * to_goal, axis=-1)[moving] > 0)       # never away from the goal


def test_a_model_card_names_its_command_and_measures_the_learned_and_the_straight_line_value(tmp_path):
    model = tmp_path / "rltcw_sp_2uav.pt"
    shutil.copy(MODEL_DIR / "rltcw_sp_2uav.pt", model)
    log = tmp_path / "rltcw_sp_2uav.train_log.csv"
    with log.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["episode", "val_sr"])
        writer.writeheader()
        writer.writerows([{"episode": 0, "val_sr": 0.9}, {"episode": 1, "val_sr": ""}])
    card = evaluate_and_write_card(model, TrainConfig(), episodes=4, log=log)
    text = card.read_text()
    assert card == tmp_path / "rltcw_sp_2uav.md" and text.startswith("# Model card: `rltcw_sp_2uav.pt`")
    assert "- command: `" in text and "| `rltcw-sp` | paper | 2 | 4 |" in text and "| `slv-sp` |" in text
    rows = (tmp_path / "rltcw_sp_2uav.json").read_text()
    assert '"variant": "rltcw-sp"' in rows and '"variant": "slv-sp"' in rows
