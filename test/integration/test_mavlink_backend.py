"""``launch_sim.sh --backend mavlink``: emulated vehicles behind MAVLink bridges fly the case the
simulator flies, judged by the referee.

Both backends fly the ``autopilot`` scenario, whose vehicles have the emulator's velocity time
constant (τ = 0.3 s), so the simulator models the vehicles it is compared with. Two checks:

- **Tracking** (``straight``, whose command is a smooth function of the UAV's position): over
  every step both UAVs fly on both backends, each position is within v_max x τ (the distance the
  vehicle's lag would put it behind) of the simulator's.
- **The learned navigator end to end** (shipped ``rltcw-sp``): both runs complete, every UAV's
  outcome is the same on both, and the policy nodes run the learned variant. Its positions are
  not compared: the scores of its best two actions are within 1e-3 of each other at some step of
  the first 8 in every case drawn (seeds 2,000,000-2,000,019), so a real-time flight a few tens of
  centimetres off the simulator's can take the neighbouring action and part the flights by
  metres while ending the same. ``scripts/compare_backends.py`` measures that agreement over
  more cases (docs/autopilot.md).

The policy nodes' command lines are the same for both backends (test_launcher).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ros_support import launch, learned_variant

from uav_msgs_py.outcomes import OUTCOME_NAMES
from uav_msgs_py.scenario import load_scenario
from uav_sim_world.run_record import read_record

SEED = 2_000_000
SCENARIO = "autopilot"


def fly_both(tmp_path: Path, policy: str) -> tuple[dict, dict]:
    """The records of one case flown by the simulator (lockstep) and by the emulated vehicles."""
    common = ("--uavs", "2", "--policy", policy, "--seed", str(SEED), "--case", "random",
              "--scenario", SCENARIO)
    sim = launch(tmp_path / "sim", *common, "--lockstep", timeout_s=150)
    assert sim.returncode == 0, sim.stdout + sim.stderr
    mav = launch(tmp_path / "mavlink", *common, "--backend", "mavlink", timeout_s=240)
    assert mav.returncode == 0, mav.stdout + mav.stderr
    simulated = read_record(tmp_path / "sim" / "record.json")
    flown = read_record(tmp_path / "mavlink" / "record.json")
    assert flown["backend"] == "mavlink" and flown["starts"] == simulated["starts"]
    assert all(o in OUTCOME_NAMES and o != "flying" for o in flown["outcomes"]), flown["outcomes"]
    return simulated, flown


def test_emulated_vehicles_track_commands_as_the_simulator_models(tmp_path):
    simulated, flown = fly_both(tmp_path, "straight")
    scenario = load_scenario(SCENARIO)
    ended_s = min(min(simulated["end_time_s"]), min(flown["end_time_s"]))
    steps = int(ended_s / scenario.timing.step_s) + 1   # step 0 to the last before any UAV ended
    a, b = np.array(simulated["positions"])[:steps], np.array(flown["positions"])[:steps]
    assert len(a) == len(b) == steps >= 8, (len(a), len(b), steps)
    gap = np.hypot(*(a - b).transpose(2, 0, 1))
    uav = scenario.uav
    assert gap.max() <= uav.max_speed_mps * uav.velocity_time_constant_s, gap.round(2)


@pytest.mark.skipif(learned_variant(2) is None, reason="no shipped 2-UAV rltcw-sp model")
def test_learned_navigator_flies_the_emulated_vehicles_to_the_simulators_outcomes(tmp_path):
    simulated, flown = fly_both(tmp_path, "rltcw-sp")
    assert flown["outcomes"] == simulated["outcomes"]
    for j in range(2):
        assert "variant rltcw-sp" in (tmp_path / "mavlink" / "logs" / f"policy_uav{j}.log").read_text()
