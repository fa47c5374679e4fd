"""The Gymnasium and PettingZoo environments pass their libraries' own checks and fly the world."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test

from uav_msgs_py.outcomes import OUTCOME_NAMES
from uav_harness.envs import ENV_ID, parallel_env
from uav_harness.envs.encoding import OWN_SIZE


def test_parallel_env_passes_pettingzoos_api_and_seed_tests():
    parallel_api_test(parallel_env(scenario="paper", agents=3), num_cycles=300)
    parallel_seed_test(lambda: parallel_env(scenario="paper", agents=3, action="discrete"))


@pytest.mark.parametrize("others", ["straight", "rltcw-sp"])
def test_single_uav_env_passes_gymnasiums_checker(others):
    check_env(gymnasium.make(ENV_ID, scenario="paper", others=others).unwrapped, skip_render_check=True)


def test_a_random_action_episode_ends_with_an_outcome_for_every_uav():
    env = parallel_env(scenario="de1", agents=2)
    observations, infos = env.reset(seed=3)
    assert set(observations) == {"uav0", "uav1"} and infos["uav0"]["outcome"] == "flying"
    spaces = {a: env.action_space(a) for a in env.possible_agents}
    for a, space in spaces.items():
        space.seed(7)
    outcomes = {}
    for _ in range(10_000):
        if not env.agents:
            break
        _, rewards, terms, truncs, infos = env.step({a: spaces[a].sample() for a in env.agents})
        assert all(np.isfinite(r) for r in rewards.values())
        outcomes.update({a: infos[a]["outcome"] for a in infos if terms[a] or truncs[a]})
    assert not env.agents and set(outcomes) == {"uav0", "uav1"}
    assert set(outcomes.values()) <= set(OUTCOME_NAMES) - {"flying"}


@pytest.mark.parametrize("case_seed,outcome", [(13, "success"), (11, "disconnection")])
def test_a_uav_flying_straight_home_earns_the_papers_reward_for_its_outcome(case_seed, outcome):
    env = gymnasium.make(ENV_ID, scenario="paper", agents=1, others="straight")
    obs, info = env.reset(seed=0, options={"case_seed": case_seed})      # train-range cases
    total, done = 0.0, False
    while not done:
        to_goal = obs[5:7]
        obs, reward, terminated, truncated, info = env.step(to_goal / max(np.hypot(*to_goal), 1e-9))
        total, done = total + reward, terminated or truncated
    assert info["outcome"] == outcome and terminated and len(obs) > OWN_SIZE
    assert total > 1.0 if outcome == "success" else total < -1.0   # arrival +2, disconnection -1


def test_cases_come_from_the_split_asked_for():
    env = parallel_env(scenario="paper", agents=2, split="test")
    _, infos = env.reset(seed=0)
    assert 2_000_000 <= infos["uav0"]["case_seed"] < 3_000_000
    with pytest.raises(ValueError, match="split"):
        parallel_env(split="holdout")


def test_an_sb3_agent_trained_on_the_env_flies_as_a_uav_eval_policy(tmp_path):
    from stable_baselines3 import PPO

    from uav_msgs_py.scenario import load_scenario
    from uav_nav_policy.policies.registry import make_policy
    from uav_sim_world.cases import CaseGenerator
    from uav_harness import harness_policies  # noqa: F401  (sb3-*)
    from uav_harness.envs.encoding import Encoding
    from uav_harness.evaluate import run_policy

    env = gymnasium.make(ENV_ID, scenario="paper", others="straight")
    agent = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    agent.learn(64)
    agent.save(tmp_path / "ppo.zip")
    policy = make_policy("sb3-ppo", model=str(tmp_path / "ppo.zip"), agents=2)
    scenario = load_scenario("paper")
    cases = CaseGenerator(scenario).make_many("random", 2, 2_000_000, 3)
    result = run_policy(scenario, policy, cases, record=1)
    assert result.outcome.shape == (3, 2) and len(result.trajectories) == 1
    # Each UAV's command is what the agent does with that UAV's own environment observation.
    from uav_sim_world.world import BatchedWorld

    world = BatchedWorld(scenario, cases)
    obs = world.observe()
    policy.reset(scenario, *world.shape)
    commands = policy.act(obs)
    encoding = Encoding(scenario)
    for row in range(3):
        for uav in range(2):
            action, _ = agent.predict(encoding.observe(obs, row, uav), deterministic=True)
            assert np.allclose(commands[row, uav], encoding.command(action, obs, row, uav))


def test_the_sb3_policy_needs_its_model_file():
    from uav_nav_policy.policies.registry import make_policy
    from uav_harness import harness_policies  # noqa: F401

    with pytest.raises(ValueError, match="--model"):
        make_policy("sb3-ppo", agents=2)
    with pytest.raises(FileNotFoundError, match="no stable-baselines3 model"):
        make_policy("sb3-ppo", model="/nonexistent/ppo.zip", agents=2)
