"""The privileged oracle (ORCA along coverage-aware routes) and the straight-line-value baselines."""

from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.policies.baselines import StraightPolicy
from uav_nav_policy.policies.registry import make_policy
from uav_sim_world.cases import SPLITS, CaseGenerator
from uav_harness.eval_cli import main as eval_main
from uav_harness.evaluate import run_policy
from uav_harness.oracle import OraclePolicy

SCENARIO = load_scenario("paper")


def test_oracle_beats_flying_straight():
    cases = CaseGenerator(SCENARIO).make_many("random", 2, SPLITS["validation"][0], 24)
    straight = run_policy(SCENARIO, StraightPolicy(), cases).metrics
    oracle = run_policy(SCENARIO, OraclePolicy(), cases).metrics
    print(f"\nstraight SR {straight.success_rate:.3f} DR {straight.disconnection_rate:.3f}; "
          f"oracle SR {oracle.success_rate:.3f} DR {oracle.disconnection_rate:.3f}")
    assert oracle.success_rate > straight.success_rate
    assert oracle.disconnection_rate < straight.disconnection_rate


def test_oracle_and_straight_value_baselines_are_selectable_in_uav_eval(tmp_path, capsys):
    for policy in ("oracle", "slv-sp", "slv-aw"):
        assert eval_main(["--policy", policy, "--episodes", "2", "--no-progress",
                          "--json", str(tmp_path / f"{policy}.json")]) == 0
        assert (tmp_path / f"{policy}.json").is_file()
    assert make_policy("slv-sp", agents=2).learned_value is False
