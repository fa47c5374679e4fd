"""The navigator's networks as ONNX files, for the runtimes companion computers use.

Each network becomes one ONNX graph with its standardisation inside (Sub, Div, then MatMul, Add
and Relu per layer, float32, any batch size), built from the same numpy layers the decision
path runs (``inference.layers_of``), so an ONNX runtime computes what the node computes.
``inputs.json`` says what each input column holds and what each output means.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from uav_nav_policy.networks.inference import layers_of

OPSET = 17
NETWORKS = {
    "value": "the learned correction to the straight-line value; V = V_sl + min(correction, 0) "
             "(uav_nav_policy/policies/value.py)",
    "sinr": "logits over the SINR levels whose edges are level_edges_db (level 0: below T_s)",
}


def onnx_graph(layers: list[tuple], inputs: int, outputs: int, name: str):
    """An ONNX model of numpy layers taking ``input`` (N, inputs) to ``output`` (N, outputs)."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    nodes, weights, current = [], [], "input"
    for i, layer in enumerate(layers):
        out = f"h{i}"
        if layer[0] == "std":
            weights += [numpy_helper.from_array(layer[1].astype(np.float32), f"mean{i}"),
                        numpy_helper.from_array(layer[2].astype(np.float32), f"std{i}")]
            nodes += [helper.make_node("Sub", [current, f"mean{i}"], [f"c{i}"]),
                      helper.make_node("Div", [f"c{i}", f"std{i}"], [out])]
        elif layer[0] == "linear":
            weights += [numpy_helper.from_array(layer[1].astype(np.float32), f"w{i}"),
                        numpy_helper.from_array(layer[2].astype(np.float32), f"b{i}")]
            nodes += [helper.make_node("MatMul", [current, f"w{i}"], [f"m{i}"]),
                      helper.make_node("Add", [f"m{i}", f"b{i}"], [out])]
        else:
            nodes.append(helper.make_node("Relu", [current], [out]))
        current = out
    nodes.append(helper.make_node("Identity", [current], ["output"]))
    graph = helper.make_graph(
        nodes, name, [helper.make_tensor_value_info("input", TensorProto.FLOAT, ["N", inputs])],
        [helper.make_tensor_value_info("output", TensorProto.FLOAT, ["N", outputs])], weights)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                              producer_name="uav_nav_policy.networks.export")
    onnx.checker.check_model(model)
    return model


def export_onnx(model, out_dir: str | Path, source: str) -> list[Path]:
    """Write ``value.onnx``, ``sinr.onnx`` and ``inputs.json`` for ``model`` (an ``RltcwModel`` or
    its ``FrozenModel``) into ``out_dir``."""
    import onnx

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    columns = {"value": model.layout.value_columns(), "sinr": model.layout.sinr_columns()}
    nets = {"value": model.value_net, "sinr": model.sinr_net}
    written = []
    for name, network in nets.items():
        layers = layers_of(network)
        graph = onnx_graph(layers, len(columns[name]), layers[-1][2].shape[0], f"rltcw_{name}")
        path = out / f"{name}.onnx"
        onnx.save(graph, path)
        written.append(path)
    description = {
        "source": source,
        "layout": model.layout.as_dict(),
        "level_edges_db": [float(10.0 * np.log10(e)) for e in model.level_edges_linear],
        "networks": {name: {"file": f"{name}.onnx", "input": "input", "output": "output",
                            "columns": columns[name], "output_means": NETWORKS[name]}
                     for name in nets},
    }
    path = out / "inputs.json"
    path.write_text(json.dumps(description, indent=2) + "\n")
    return written + [path]
