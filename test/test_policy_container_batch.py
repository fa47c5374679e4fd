"""A container's batched decisions give the commands each UAV's policy gives alone (no ROS).

Two fleets of per-UAV ``Decider``s fly the same world: one decides every UAV alone, the other
decides all flying UAVs of a step in one ``decide_together`` call; every command must agree.
"""

import numpy as np
import pytest

from uav_msgs_py.observation import Observation
from uav_msgs_py.scenario import load_scenario
from uav_nav_policy import rltcw
from uav_nav_policy.batch_decider import decide_together, filter_row
from uav_nav_policy.decider import Decider
from uav_sim_world.cases import CaseGenerator
from uav_sim_world.world import BatchedWorld

AGENTS = 6
STEPS = 60


def own_row(obs: Observation, j: int) -> Observation:
    """UAV j's (1, 1) observation out of a (1, J) one."""
    return Observation(**{name: value if name in ("step", "time_s") else value[:, j:j + 1].copy()
                          for name, value in vars(obs).items()})


@pytest.mark.parametrize("variant,scenario_name", [("rltcw-sp", "paper"), ("rltcw-sp", "obstacles"),
                                                   ("orca", "paper")])
def test_batched_decisions_equal_separate_ones(variant, scenario_name, monkeypatch):
    sc = load_scenario(scenario_name)
    case = CaseGenerator(sc).make("circle", AGENTS, 2_000_000)
    alone = [Decider(variant, None, sc, fallback="", fleet_size=AGENTS) for _ in range(AGENTS)]
    batched = [Decider(variant, None, sc, fallback="", fleet_size=AGENTS) for _ in range(AGENTS)]
    assert all(d.variant == variant for d in alone + batched)
    assert all((filter_row(d) is not None) == variant.startswith("rltcw") for d in batched)
    calls = []
    real_act = rltcw.RltcwPolicy.act
    monkeypatch.setattr(rltcw.RltcwPolicy, "act",
                        lambda self, obs: calls.append(obs.shape) or real_act(self, obs))
    world = BatchedWorld(sc, [case])
    decided = 0
    while not world.done and world.step_index < STEPS:
        obs = world.observe()
        flying = np.flatnonzero(world.active[0])
        rows = [own_row(obs, j) for j in flying]
        calls.clear()
        together = decide_together([batched[j] for j in flying], rows)
        if variant.startswith("rltcw") and len(flying) > 1:
            assert calls == [(len(flying), 1)]  # one call for every flying UAV
        command = np.zeros((1, AGENTS, 2))
        for j, row, mine in zip(flying, rows, together):
            command[0, j] = alone[j].act(row)
            np.testing.assert_allclose(mine, command[0, j], rtol=0, atol=1e-9,
                                       err_msg=f"UAV {j} at step {world.step_index}")
            decided += 1
        world.step(command)
    assert decided > AGENTS * 30


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the bad row's NaNs
def test_a_bad_row_does_not_change_the_others():
    sc = load_scenario("paper")
    world = BatchedWorld(sc, [CaseGenerator(sc).make("circle", 3, 2_000_000)])
    rows = [own_row(world.observe(), j) for j in range(3)]
    rows[1].goal[:] = np.nan
    rows[1].neighbour_position[:] = np.inf
    out = decide_together([Decider("rltcw-sp", None, sc, fallback="", fleet_size=3) for _ in range(3)],
                          rows)
    for j in (0, 2):
        alone = Decider("rltcw-sp", None, sc, fallback="", fleet_size=3).act(rows[j])
        np.testing.assert_allclose(out[j], alone, rtol=0, atol=1e-9)
