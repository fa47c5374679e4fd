"""``launch_sim.sh --backend mavlink``: 2 emulated vehicles behind MAVLink bridges fly the case the
simulator flies, judged by the referee, with the positions apart by about the vehicles' lag.

What is checked: the run completes (exit 0) and every UAV gets an outcome from the referee, and
over the first steps (before the UAVs meet) each position is within v_max x (velocity time
constant + half a step) of the simulator's. Whether the outcomes then agree depends on how the
lag plays out near the other UAV and coverage edges: docs/autopilot.md gives the measured
agreement over several cases. The policy nodes' command lines are the same for both backends
(test_launcher).
"""

from __future__ import annotations

import numpy as np
import pytest

from ros_support import launch, learned_variant

from uav_msgs_py.outcomes import OUTCOME_NAMES
from uav_msgs_py.scenario import load_scenario
from uav_sim_world.run_record import read_record

SEED = 2_000_000
TAU_S = 0.3            # the emulator's default velocity time constant
STEPS_COMPARED = 8     # 4 s: from about step 9 the UAVs of this case start to meet and part


@pytest.mark.skipif(learned_variant(2) is None, reason="no shipped 2-UAV rltcw-sp model")
def test_emulated_vehicles_fly_the_simulators_case(tmp_path):
    common = ("--uavs", "2", "--policy", "rltcw-sp", "--seed", str(SEED), "--case", "random")
    sim_dir, mav_dir = tmp_path / "sim", tmp_path / "mavlink"
    sim = launch(sim_dir, *common, "--lockstep", timeout_s=150)
    assert sim.returncode == 0, sim.stdout + sim.stderr
    mav = launch(mav_dir, *common, "--backend", "mavlink", timeout_s=240)
    assert mav.returncode == 0, mav.stdout + mav.stderr
    simulated, flown = read_record(sim_dir / "record.json"), read_record(mav_dir / "record.json")
    assert flown["backend"] == "mavlink" and flown["starts"] == simulated["starts"]
    assert all(o in OUTCOME_NAMES and o != "flying" for o in flown["outcomes"]), flown["outcomes"]
    a = np.array(simulated["positions"])[:STEPS_COMPARED]
    b = np.array(flown["positions"])[:STEPS_COMPARED]
    gap = np.hypot(*(a - b).transpose(2, 0, 1))
    scenario = load_scenario("paper")
    lag_m = scenario.uav.max_speed_mps * (TAU_S + scenario.timing.step_s / 2)
    assert gap.max() <= lag_m, gap.round(2)
    for j in range(2):
        assert "variant rltcw-sp" in (mav_dir / "logs" / f"policy_uav{j}.log").read_text()
