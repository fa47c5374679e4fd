"""``launch_sim.sh --backend mavlink``: 2 emulated vehicles behind MAVLink bridges fly the case the
simulator flies, judged by the referee, to the same outcomes.

Both backends fly the ``autopilot`` scenario, whose vehicles have the emulator's velocity time
constant (τ = 0.3 s), so the simulator models the vehicles it is compared with. What is checked:
both runs complete (exit 0), every UAV's outcome is the same on both, and over the first steps
(before the UAVs of this case meet, where a near-tie between two actions can part the flights)
each position is within v_max x τ (the distance the vehicle's lag would put it behind) of the
simulator's. The policy nodes' command lines are the same for both backends (test_launcher);
scripts/compare_backends.py measures the agreement over more cases (docs/autopilot.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from ros_support import launch, learned_variant

from uav_msgs_py.outcomes import OUTCOME_NAMES
from uav_msgs_py.scenario import load_scenario
from uav_sim_world.run_record import read_record

SEED = 2_000_000
SCENARIO = "autopilot"
STEPS_COMPARED = 8     # 4 s: from about step 9 the UAVs of this case start to meet


@pytest.mark.skipif(learned_variant(2) is None, reason="no shipped 2-UAV rltcw-sp model")
def test_emulated_vehicles_fly_the_simulators_case(tmp_path):
    common = ("--uavs", "2", "--policy", "rltcw-sp", "--seed", str(SEED), "--case", "random",
              "--scenario", SCENARIO)
    sim_dir, mav_dir = tmp_path / "sim", tmp_path / "mavlink"
    sim = launch(sim_dir, *common, "--lockstep", timeout_s=150)
    assert sim.returncode == 0, sim.stdout + sim.stderr
    mav = launch(mav_dir, *common, "--backend", "mavlink", timeout_s=240)
    assert mav.returncode == 0, mav.stdout + mav.stderr
    simulated, flown = read_record(sim_dir / "record.json"), read_record(mav_dir / "record.json")
    assert flown["backend"] == "mavlink" and flown["starts"] == simulated["starts"]
    assert all(o in OUTCOME_NAMES and o != "flying" for o in flown["outcomes"]), flown["outcomes"]
    assert flown["outcomes"] == simulated["outcomes"]
    a = np.array(simulated["positions"])[:STEPS_COMPARED]
    b = np.array(flown["positions"])[:STEPS_COMPARED]
    gap = np.hypot(*(a - b).transpose(2, 0, 1))
    uav = load_scenario(SCENARIO).uav
    assert gap.max() <= uav.max_speed_mps * uav.velocity_time_constant_s, gap.round(2)
    for j in range(2):
        assert "variant rltcw-sp" in (mav_dir / "logs" / f"policy_uav{j}.log").read_text()
