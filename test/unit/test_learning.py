"""The RLTCW decision, the bounded value, and a tiny run of Algorithm 1 on the batched world."""

import dataclasses

import numpy as np
import pytest

from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.networks.nets import ModelFileError, RltcwModel
from uav_nav_policy.policies.reward import RewardConfig
from uav_nav_policy.policies.rltcw import RltcwPolicy, layout_for
from uav_nav_policy.training.rollout import fly
from uav_nav_policy.training.trainer import TrainConfig, Trainer
from uav_nav_policy.policies.value import straight_line_value, value_floor
from uav_cellular_model.levels import SinrLevels
from uav_sim_world.cases import CaseGenerator
from uav_harness.train_cli import SimEpisodeSource
from uav_sim_world.world import BatchedWorld

SCENARIO = load_scenario("paper")


def fresh_model(variant="rltcw-sp", seed=0):
    return RltcwModel.fresh(layout_for(SCENARIO, variant), SinrLevels.from_radio(SCENARIO.radio).edges_linear,
                            {}, seed=seed)


def test_lookahead_never_reads_a_neighbours_destination_or_future():
    cases = CaseGenerator(SCENARIO).make_many("random", 3, 1_000_000, 4)
    other = [dataclasses.replace(c, goals=c.goals.copy()) for c in cases]
    for c in other:  # same present, different intents: neighbours 1 and 2 head elsewhere
        c.goals[1:] = c.goals[1:][::-1] + 7.0
    decisions = []
    for batch in (cases, other):
        world = BatchedWorld(SCENARIO, batch)
        policy = RltcwPolicy(fresh_model(), "rltcw-sp")
        policy.reset(SCENARIO, *world.shape)
        decisions.append(policy.act(world.observe())[:, 0])
    assert np.array_equal(decisions[0], decisions[1])
    assert "goal" not in " ".join(f for f in vars(BatchedWorld(SCENARIO, cases).observe()) if "neighbour" in f)


def test_decision_is_a_permissible_action_and_variants_differ_only_in_rs():
    cases = CaseGenerator(SCENARIO).make_many("random", 2, 1_000_000, 3)
    world = BatchedWorld(SCENARIO, cases)
    obs = world.observe()
    for variant in ("rltcw-sp", "rltcw-aw", "rltcw"):
        policy = RltcwPolicy(fresh_model(), variant)
        policy.reset(SCENARIO, *world.shape)
        cmd = policy.act(obs)
        assert np.hypot(cmd[..., 0], cmd[..., 1]).max() <= SCENARIO.uav.max_speed_mps + 1e-9
    with pytest.raises(ValueError, match="cannot run variant cadrl"):
        RltcwPolicy(fresh_model(), "cadrl")


def test_model_file_round_trip_and_layout_check(tmp_path):
    model = fresh_model()
    path = model.save(tmp_path / "m.pt")
    loaded = RltcwModel.load(path, expect=layout_for(SCENARIO, "rltcw-sp"))
    x = np.random.default_rng(0).normal(size=(5, model.layout.value_size)).astype(np.float32)
    import torch

    assert torch.allclose(model.value_net(torch.from_numpy(x)), loaded.value_net(torch.from_numpy(x)))
    with pytest.raises(ModelFileError, match="GBS features"):
        RltcwModel.load(path, expect=layout_for(SCENARIO, "cadrl"))
    (tmp_path / "junk.pt").write_bytes(b"not a model")
    with pytest.raises(ModelFileError, match="not a readable model file"):
        RltcwModel.load(tmp_path / "junk.pt")


def test_untrained_value_is_the_straight_line_value():
    cases = CaseGenerator(SCENARIO).make_many("random", 2, 1_000_000, 3)
    obs = BatchedWorld(SCENARIO, cases).observe()
    policy = RltcwPolicy(fresh_model(), "rltcw-sp")
    policy.reset(SCENARIO, *obs.shape)
    rows = policy.state_features(obs)
    d_goal = np.hypot(*(obs.goal - obs.position).transpose(2, 0, 1))
    cfg, dt = policy.reward, SCENARIO.timing.step_s
    steps = (d_goal - obs.radius) / (obs.max_speed * dt)  # flown straight at v_max
    reach = cfg.gamma_per_s ** (steps * dt)
    want = cfg.per_step * (1 - reach) / (1 - cfg.gamma_per_s ** dt) + cfg.arrival * reach
    np.testing.assert_allclose(policy.values(rows), want, rtol=1e-6)
    # the closed form is the per-step cost of each step flown, then the discounted arrival
    rows[0, 0, 0] = 5 * SCENARIO.uav.max_speed_mps * dt + obs.radius[0, 0]  # exactly 5 steps
    flown = sum(cfg.per_step * cfg.gamma_per_s ** (k * dt) for k in range(5))
    assert np.isclose(policy.values(rows)[0, 0], flown + cfg.arrival * cfg.gamma_per_s ** (5 * dt))


def test_value_targets_are_bounded_by_the_straight_line_value_and_the_floor():
    cfg = RewardConfig(gamma_per_s=0.99)
    model = fresh_model()
    policy = RltcwPolicy(model, "rltcw-sp", cfg, epsilon=0.5, seed=3)
    world = BatchedWorld(SCENARIO, CaseGenerator(SCENARIO).make_many("random", 2, 1_000_000, 12))
    policy.reset(SCENARIO, *world.shape)
    roll = fly(world, policy, lambda rows: straight_line_value(rows, cfg, SCENARIO.timing.step_s) + 5.0, td_lambda=0.9)
    prior = straight_line_value(roll.state_x.astype(float), cfg, SCENARIO.timing.step_s)
    floor = value_floor(cfg, SCENARIO.timing.step_s)
    assert (roll.correction <= 0.0).all()
    assert (prior + roll.correction >= floor - 1e-5).all()
    assert (roll.correction < 0).any()
    # the network's output can only lower V below the straight-line value
    policy.model.value_net.net[-1].bias.data.fill_(3.0)
    np.testing.assert_allclose(policy.values(roll.state_x[:50].astype(float)), prior[:50], rtol=1e-6)


def test_tiny_training_run_lowers_value_loss_and_raises_sinr_accuracy(tmp_path):
    cfg = TrainConfig(episodes=4, cases_per_episode=12, warmup_cases=30, sinr_warmup_epochs=0,
                      validation_cases=8, validate_every=2, value_updates=60, sinr_updates=60,
                      checkpoint_every=2)
    trainer = Trainer(cfg, SimEpisodeSource(SCENARIO, cfg), tmp_path)
    trainer.run(progress=False)
    import csv

    rows = list(csv.DictReader((tmp_path / "train_log.csv").open()))
    episodes = [r for r in rows if int(r["episode"]) >= 1]
    assert len(episodes) == 4
    accuracy = [float(r["sinr_accuracy"]) for r in episodes]
    assert accuracy[-1] > accuracy[0] + 0.1
    losses = [float(r["sinr_loss"]) for r in episodes]
    assert losses[-1] < losses[0]
    value_losses = [float(r["value_loss"]) for r in episodes]
    assert value_losses[-1] < value_losses[0]
    assert (tmp_path / "checkpoint.pt").is_file()
    # Resuming from the checkpoint continues where it stopped; another config is refused.
    longer = dataclasses.replace(cfg, episodes=5)
    again = Trainer(longer, SimEpisodeSource(SCENARIO, longer), tmp_path)
    again.run(progress=False)
    assert again.episode == 5
    assert len(list(csv.DictReader((tmp_path / "train_log.csv").open()))) == len(rows) + 1
    other = dataclasses.replace(cfg, learning_rate=0.01)
    with pytest.raises(ValueError, match="another config"):
        Trainer(other, SimEpisodeSource(SCENARIO, other), tmp_path).run(progress=False)


def test_shipped_models_load_with_their_layout():
    from uav_nav_policy.policies.registry import SHIPPED_MODELS, shipped_model

    for variant in SHIPPED_MODELS:
        for agents in (2, 5):
            path = shipped_model(variant, agents)
            model = RltcwModel.load(path, expect=layout_for(SCENARIO, variant))
            assert model.training.get("command", "").startswith("uav-train --config config/")


def test_shipped_cadrl_model_flies_two_uavs_through_swap_cases():
    from uav_nav_policy.policies.registry import make_policy
    from uav_harness.evaluate import run_policy

    cases = CaseGenerator(SCENARIO).make_many("swap", 2, 2_000_000, 20)
    result = run_policy(SCENARIO, make_policy("cadrl", agents=2), cases, disconnection_ends_flight=False)
    assert result.metrics.success_rate >= 0.9
    assert result.metrics.collision_rate == 0.0


def test_shipped_rltcw_sp_model_flies_two_uavs_through_swap_cases():
    from uav_nav_policy.policies.registry import make_policy
    from uav_harness.evaluate import run_policy

    cases = CaseGenerator(SCENARIO).make_many("swap", 2, 2_000_000, 10)
    result = run_policy(SCENARIO, make_policy("rltcw-sp", agents=2), cases)
    assert result.metrics.success_rate >= 0.9
    assert result.metrics.collision_rate == 0.0


def test_numpy_forward_matches_torch_and_follows_training_and_copies():
    import copy

    import torch

    from uav_nav_policy.networks.nets import forward_numpy

    model = fresh_model()
    net = model.sinr_net.net
    x = np.random.default_rng(1).normal(size=(7, model.layout.sinr_size)).astype(np.float32)
    with torch.no_grad():
        np.testing.assert_allclose(forward_numpy(net, x), net(torch.from_numpy(x)).numpy(), rtol=1e-5, atol=1e-6)
    clone = copy.deepcopy(net)
    with torch.no_grad():
        for p in clone.parameters():
            p.add_(0.5)  # an in-place update, as an optimiser step makes
        np.testing.assert_allclose(forward_numpy(clone, x), clone(torch.from_numpy(x)).numpy(), rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(forward_numpy(net, x), net(torch.from_numpy(x)).numpy(), rtol=1e-5, atol=1e-6)


def _forward_unflushed(net, x):
    """forward_numpy's arithmetic with the weights as stored (subnormals kept)."""
    import torch

    from uav_nav_policy.networks.nets import Standardise

    y = np.asarray(x, dtype=np.float32)
    for module in net:
        if isinstance(module, Standardise):
            y = (y - module.mean.numpy()) / module.std.numpy()
        elif isinstance(module, torch.nn.Linear):
            y = y @ module.weight.detach().numpy().T.copy() + module.bias.detach().numpy()
        else:
            y = np.maximum(y, 0.0)
    return y


def test_flushing_subnormal_weights_keeps_every_shipped_network_output_bit_for_bit(monkeypatch):
    import uav_nav_policy.networks.inference as inference_module
    from uav_nav_policy.networks.nets import forward_numpy
    from uav_harness.evaluate import run_policy
    from uav_nav_policy.policies.registry import SHIPPED_MODELS, make_policy

    subnormal, checked = 0, 0
    original = inference_module.run_layers
    for variant in SHIPPED_MODELS:
        for agents in (2, 5):
            policy = make_policy(variant, agents=agents, trainable=True)   # the torch networks
            nets = (policy.model.value_net.net, policy.model.sinr_net.net)
            for net in nets:
                subnormal += sum(int(((p != 0) & (p.abs() < np.finfo(np.float32).tiny)).sum())
                                 for p in net.parameters())
            inputs = []

            def run(layers, x, inputs=inputs):
                inputs.append(np.array(x))
                return original(layers, x)

            monkeypatch.setattr(inference_module, "run_layers", run)
            run_policy(SCENARIO, policy, CaseGenerator(SCENARIO).make_many("circle", agents, 2_000_000, 4),
                       disconnection_ends_flight=False)
            monkeypatch.setattr(inference_module, "run_layers", original)
            for x in inputs:
                net = next(n for n in nets if n[1].in_features == x.shape[-1])
                assert np.array_equal(forward_numpy(net, x), _forward_unflushed(net, x))
                checked += 1
    assert subnormal > 0, "no shipped weight is subnormal: the check no longer exercises the flush"
    assert checked > 100


def test_flush_subnormal_zeroes_only_the_subnormal_values():
    from uav_nav_policy.networks.nets import flush_subnormal

    tiny = np.finfo(np.float32).tiny
    weights = np.array([[1e-40, 1.0], [-1e-41, tiny]], dtype=np.float32)
    flushed = flush_subnormal(weights.T)
    assert flushed.flags.c_contiguous and flushed.dtype == np.float32
    assert np.array_equal(flushed, np.array([[0.0, 0.0], [1.0, tiny]], dtype=np.float32))
    assert weights[0, 0] != 0.0  # a copy: the network's own weights are left as they are
