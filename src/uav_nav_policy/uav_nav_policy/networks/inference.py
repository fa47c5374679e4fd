"""Running the navigator's networks, with or without torch.

A network runs as float32 numpy layers (``("std", mean, std)``, ``("linear", W (in, out), b)``,
``("relu",)``), through ONNX Runtime, or through torch itself (``INFERENCE``). A policy node
needs no torch: ``FrozenModel`` reads the numpy form of a model that ``RltcwModel.save`` writes
beside every ``.pt`` (``model.npz``: the layers and the metadata, no pickles), and is used by
the registry wherever the networks are not trained. The ``.npz`` names the SHA-256 of its
``.pt``; one that does not match is not used.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uav_nav_policy.networks.features import FeatureLayout

INFERENCE = ("numpy", "onnx", "torch")
"""How the decision runs the networks: float32 numpy (the default), ONNX Runtime (the graph
``uav-export`` writes), or torch itself."""
FROZEN_FORMAT = "uav-rltcw-frozen"


def run_layers(layers: list[tuple], x: np.ndarray) -> np.ndarray:
    """The forward pass of numpy layers on rows x (N, in), float32."""
    y = np.asarray(x, dtype=np.float32)
    for layer in layers:  # in place where y is this function's own array (same values)
        if layer[0] == "std":
            y = y - layer[1] if y is x else np.subtract(y, layer[1], out=y)
            y /= layer[2]
        elif layer[0] == "linear":
            y = y @ layer[1]
            y += layer[2]
        else:
            y = np.maximum(y, 0.0, out=None if y is x else y)
    return y


def softmax(logits: np.ndarray) -> np.ndarray:
    """Row-wise softmax (N, L) in float64 of float32 logits, a column at a time: numpy reduces a
    short last axis row by row, so max and sum over the L columns as whole-array operations are
    twice as fast (the same values: the same maxima, the same sums in the same order)."""
    columns = np.ascontiguousarray(logits.T, dtype=np.float64)
    top = columns[0].copy()
    for column in columns[1:]:
        np.maximum(top, column, out=top)
    columns -= top
    np.exp(columns, out=columns)
    total = columns[0].copy()
    for column in columns[1:]:
        total += column
    columns /= total
    return np.ascontiguousarray(columns.T)


@dataclass
class FrozenNetwork:
    """A network as numpy layers only (its weights cannot be trained)."""

    layers: list[tuple]


@dataclass
class FrozenModel:
    """The numpy form of an ``RltcwModel``: what a decision reads of it, without torch."""

    layout: FeatureLayout
    level_edges_linear: tuple[float, ...]
    value_net: FrozenNetwork
    sinr_net: FrozenNetwork
    assumptions: dict = field(default_factory=dict)
    training: dict = field(default_factory=dict)
    decision: dict = field(default_factory=dict)

    @classmethod
    def load(cls, path: str | Path, source_sha256: str | None = None) -> "FrozenModel | None":
        """The model in a numpy-form file; None where ``source_sha256`` is given and the file was
        made from another model file."""
        with np.load(path, allow_pickle=False) as blob:
            meta = json.loads(str(blob["meta"]))
            if meta.get("format") != FROZEN_FORMAT:
                raise ValueError(f"{path}: not a {FROZEN_FORMAT} file")
            if source_sha256 is not None and meta.get("source_sha256") != source_sha256:
                return None
            nets = {name: FrozenNetwork([tuple([kind] + [blob[f"{name}/{i}/{k}"] for k in range(count)])
                                         for i, (kind, count) in enumerate(meta[f"{name}_layers"])])
                    for name in ("value", "sinr")}
        return cls(FeatureLayout(**meta["layout"]), tuple(meta["level_edges_linear"]), nets["value"],
                   nets["sinr"], meta["assumptions"], meta["training"], meta["decision"])


def file_digest(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def write_frozen(model, path: str | Path, source: str | Path) -> Path:
    """Write ``model``'s numpy form (an ``RltcwModel`` or a ``FrozenModel``) to ``path`` (.npz),
    naming the digest of the ``source`` model file it was made from."""
    path = Path(path)
    arrays: dict[str, np.ndarray] = {}
    meta = {"format": FROZEN_FORMAT, "source_sha256": file_digest(source),
            "layout": model.layout.as_dict(), "level_edges_linear": list(model.level_edges_linear),
            "assumptions": model.assumptions, "training": model.training, "decision": model.decision}
    for name, network in (("value", model.value_net), ("sinr", model.sinr_net)):
        layers = layers_of(network)
        meta[f"{name}_layers"] = [(layer[0], len(layer) - 1) for layer in layers]
        for i, layer in enumerate(layers):
            for k, array in enumerate(layer[1:]):
                arrays[f"{name}/{i}/{k}"] = array
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, meta=np.array(json.dumps(meta)), **arrays)
    tmp.replace(path)
    return path


def frozen_beside(model_path: str | Path) -> FrozenModel | None:
    """The numpy form saved beside a model file, if there is one made from that very file."""
    model_path = Path(model_path)
    frozen = model_path.with_suffix(".npz")
    if not (frozen.is_file() and model_path.is_file()):
        return None
    return FrozenModel.load(frozen, source_sha256=file_digest(model_path))


def layers_of(network) -> list[tuple]:
    """A network's numpy layers: a ``FrozenNetwork``'s own, or a torch network's (cached)."""
    if isinstance(network, FrozenNetwork):
        return network.layers
    from uav_nav_policy.networks.nets import cached_layers

    return cached_layers(network.net)


def forward(network, x: np.ndarray, inference: str = "numpy") -> np.ndarray:
    """The outputs (N, out) float32 of a network (torch ``ValueNetwork``/``SinrNetwork`` or
    ``FrozenNetwork``) for rows x (N, in), by the ``inference`` backend."""
    if inference == "numpy":
        return run_layers(layers_of(network), x)
    if inference == "onnx":
        return onnx_session(network).run(None, {"input": np.asarray(x, dtype=np.float32)})[0]
    if inference == "torch":
        if isinstance(network, FrozenNetwork):
            raise ValueError("inference 'torch' needs the .pt model, not its numpy form")
        import torch

        with torch.no_grad():
            return network.net(torch.as_tensor(np.asarray(x, dtype=np.float32))).numpy()
    raise ValueError(f"inference must be one of {', '.join(INFERENCE)}, got {inference!r}")


def onnx_session(network):
    """An onnxruntime session (one thread) of a network's graph, cached on the network until its
    layers change (training, or an online update), as its numpy layers are."""
    import onnxruntime

    from uav_nav_policy.networks.export import onnx_graph

    layers = layers_of(network)
    cached = network.__dict__.get("_onnx_session")
    if cached is None or cached[0] is not layers:
        graph = onnx_graph(layers, layers[0][1].shape[0], layers[-1][2].shape[0], "rltcw")
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = 1
        session = onnxruntime.InferenceSession(graph.SerializeToString(), options,
                                               providers=["CPUExecutionProvider"])
        cached = network.__dict__["_onnx_session"] = (layers, session)
    return cached[1]
