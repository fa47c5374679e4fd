"""``uav-export``: the networks as ONNX files that onnxruntime runs to the node's own outputs."""

from __future__ import annotations

import json

import numpy as np
import onnxruntime
import pytest

from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.networks.features import sinr_features
from uav_nav_policy.networks.inference import run_layers
from uav_nav_policy.networks.nets import RltcwModel, forward_numpy
from uav_nav_policy.policies.registry import make_policy, shipped_model
from uav_sim_world.cases import CaseGenerator
from uav_sim_world.world import BatchedWorld
from uav_harness.export_cli import main as export_main


def flown_rows(agents: int, steps: int = 20):
    """Value and SINR rows of observations met in flight (the navigator flying de2)."""
    scenario = load_scenario("de2")
    world = BatchedWorld(scenario, CaseGenerator(scenario).make_many("random", agents, 1_000_000, 4))
    policy = make_policy("rltcw-sp", agents=agents)
    policy.reset(scenario, *world.shape)
    value, sinr = [], []
    for _ in range(steps):
        obs = world.observe()
        value.append(policy.state_features(obs).reshape(-1, policy.layout.value_size))
        sinr.append(sinr_features(obs.position, obs.gbs_position, policy.layout).reshape(
            -1, policy.layout.sinr_size))
        world.step(policy.act(obs))
    return np.concatenate(value).astype(np.float32), np.concatenate(sinr).astype(np.float32)


def test_exported_networks_compute_the_nodes_outputs_on_flown_inputs(tmp_path, capsys):
    assert export_main(["--policy", "rltcw-sp", "--onnx", str(tmp_path)]) == 0
    assert "value.onnx" in capsys.readouterr().out
    model = RltcwModel.load(shipped_model("rltcw-sp", 2))
    value_rows, sinr_rows = flown_rows(2)
    for name, net, rows in (("value", model.value_net.net, value_rows), ("sinr", model.sinr_net.net, sinr_rows)):
        session = onnxruntime.InferenceSession(str(tmp_path / f"{name}.onnx"))
        got = session.run(None, {"input": rows})[0]
        np.testing.assert_allclose(got, forward_numpy(net, rows), rtol=1e-5, atol=1e-5)
    described = json.loads((tmp_path / "inputs.json").read_text())
    assert len(described["networks"]["value"]["columns"]) == model.layout.value_size
    assert described["networks"]["sinr"]["columns"][:3] == ["gbs0.distance_3d", "gbs0.bearing", "gbs0.elevation"]
    assert described["level_edges_db"][0] == np.float64(10 * np.log10(model.level_edges_linear[0]))


def test_uav_export_refuses_a_policy_without_networks_and_a_bad_model(tmp_path, capsys):
    assert export_main(["--policy", "orca", "--onnx", str(tmp_path)]) == 2
    assert "no networks to export" in capsys.readouterr().err
    bad = tmp_path / "bad.pt"
    bad.write_text("not a model")
    assert export_main(["--policy", "rltcw-sp", "--model", str(bad), "--onnx", str(tmp_path)]) == 2
    assert "not a readable model file" in capsys.readouterr().err


def test_every_inference_backend_decides_as_numpy_does():
    scenario = load_scenario("paper")
    cases = CaseGenerator(scenario).make_many("random", 3, 1_000_000, 3)
    commands = {}
    for inference in ("numpy", "onnx", "torch"):
        world = BatchedWorld(scenario, cases)
        policy = make_policy("rltcw-sp", agents=3, inference=inference)
        policy.reset(scenario, *world.shape)
        steps = []
        for _ in range(15):
            command = policy.act(world.observe())
            steps.append(command)
            world.step(command)
        commands[inference] = np.array(steps)
    np.testing.assert_array_equal(commands["onnx"], commands["numpy"])
    np.testing.assert_array_equal(commands["torch"], commands["numpy"])
    with pytest.raises(ValueError, match="inference must be one of"):
        make_policy("rltcw-sp", inference="tensorrt")


def test_the_policy_node_imports_neither_torch_nor_scipy_and_decides_from_the_numpy_form():
    import subprocess
    import sys

    probe = ("import sys, time; t = time.perf_counter(); import uav_nav_policy.node.policy_node; "
             "from uav_nav_policy.node.decider import Decider; from uav_msgs_py.scenario import load_scenario; "
             "d = Decider('rltcw-sp', None, load_scenario('paper'), fleet_size=3); "
             "print(type(d.policy.model).__name__, *(m in sys.modules for m in ('torch', 'scipy', 'filterpy')))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["FrozenModel", "False", "False", "False"], out


def test_a_numpy_form_is_used_only_beside_the_model_file_it_was_made_from(tmp_path, capsys):
    from uav_nav_policy.networks.inference import FrozenModel
    from uav_nav_policy.policies.registry import load_model

    path = RltcwModel.load(shipped_model("rltcw-sp", 2)).save(tmp_path / "m.pt")   # writes m.npz
    assert isinstance(load_model(path), FrozenModel)
    assert isinstance(load_model(path, trainable=True), RltcwModel)
    frozen, model = load_model(path), RltcwModel.load(path)
    rows = np.random.default_rng(0).normal(size=(50, model.layout.value_size)).astype(np.float32)
    assert np.array_equal(forward_numpy(model.value_net.net, rows), run_layers(frozen.value_net.layers, rows))
    model.value_net.net[-1].bias.data += 1.0
    torch_path = tmp_path / "other.pt"
    model.save(torch_path)
    (tmp_path / "other.npz").replace(tmp_path / "m.npz")                        # a stale numpy form
    assert isinstance(load_model(path), RltcwModel)
    assert export_main(["--policy", "rltcw-sp", "--model", str(path), "--numpy"]) == 0
    assert isinstance(load_model(path), FrozenModel) and "m.npz" in capsys.readouterr().out
