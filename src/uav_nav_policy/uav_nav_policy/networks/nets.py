"""The value network and the SINR-prediction network (Section VI-A sizes), and their model files.

Both start with a standardisation layer whose statistics are fitted on data and saved with the
weights. A model file holds everything needed to run the networks: the feature layout (checked
on load), the SINR level edges, the scenario assumptions they were trained under and how they
were trained.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn

from uav_nav_policy.networks.features import FEATURE_LAYOUT_VERSION, FeatureLayout
from uav_nav_policy.networks.inference import run_layers, write_frozen

MODEL_FORMAT = "uav-rltcw-model"
VALUE_HIDDEN = (64, 32, 16)
SINR_HIDDEN = (32, 16, 8)


class ModelFileError(ValueError):
    """A model file is missing, of another format, or built for another feature layout."""


def _first_line(exc: Exception) -> str:
    """One line of why torch.load failed (its messages run to paragraphs of advice)."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    if lines and lines[0].startswith("Weights only load failed"):
        return f"{type(exc).__name__}: not a weights-only torch file"
    return f"{type(exc).__name__}: {lines[0]}" if lines else type(exc).__name__


class Standardise(nn.Module):
    """(x - mean) / std with statistics stored as buffers (saved with the weights)."""

    def __init__(self, size: int):
        super().__init__()
        self.register_buffer("mean", torch.zeros(size))
        self.register_buffer("std", torch.ones(size))

    def fit(self, data: np.ndarray) -> None:
        x = torch.as_tensor(np.asarray(data), dtype=torch.float32)
        self.mean.copy_(x.mean(dim=0))
        self.std.copy_(x.std(dim=0).clamp_min(1e-3))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std


def forward_numpy(net: nn.Sequential, x: np.ndarray) -> np.ndarray:
    """The network's forward pass in float32 numpy: the decision path, where torch's per-call
    overhead (tens of microseconds a layer) would dominate batches of a few dozen rows."""
    return run_layers(cached_layers(net), x)


def cached_layers(net: nn.Sequential) -> list[tuple]:
    """The network's numpy layers, read once and cached until a parameter changes (training) or
    the network object is swapped (online SINR learning), with subnormal weights flushed to
    zero (``flush_subnormal``)."""
    params = net.__dict__.get("_numpy_tensors")
    if params is None:
        params = net.__dict__["_numpy_tensors"] = list(net.parameters()) + list(net.buffers())
    version = [(id(p), p._version) for p in params]  # a deep copy has other tensors
    cache = net.__dict__.get("_numpy_cache")
    if cache is None or cache[0] != version:
        cache = net.__dict__["_numpy_cache"] = (version, numpy_layers(net))
    return cache[1]


def numpy_layers(net: nn.Sequential) -> list[tuple]:
    """The network as float32 numpy layers: ("std", mean, std), ("linear", W (in, out), b),
    ("relu",); what ``inference.run_layers`` runs and ``export`` writes."""
    layers: list[tuple] = []
    for module in net:
        if isinstance(module, Standardise):
            layers.append(("std", module.mean.numpy().copy(), module.std.numpy().copy()))
        elif isinstance(module, nn.Linear):
            layers.append(("linear", flush_subnormal(module.weight.detach().numpy().T),
                           flush_subnormal(module.bias.detach().numpy())))
        elif isinstance(module, nn.ReLU):
            layers.append(("relu",))
        else:
            raise TypeError(f"unsupported layer {type(module).__name__}")
    return layers


def flush_subnormal(weights: np.ndarray) -> np.ndarray:
    """A contiguous copy with the subnormal values set to zero. Weight decay leaves the weights of
    inputs that never vary (standardised to 0) subnormal, and x86 multiplies subnormals some 35
    times slower (the shipped value network's first-layer product on 92 rows: 187 us against 5 us).
    Each such weight's product is below half an ulp of any sum it joins, so the outputs are the
    same bit for bit (``test_learning.py`` checks it on flown observations)."""
    out = np.array(weights, order="C", copy=True)
    out[np.abs(out) < np.finfo(out.dtype).tiny] = 0.0
    return out


def mlp(inputs: int, hidden: tuple[int, ...], outputs: int) -> nn.Sequential:
    layers: list[nn.Module] = [Standardise(inputs)]
    width = inputs
    for h in hidden:
        layers += [nn.Linear(width, h), nn.ReLU()]
        width = h
    layers.append(nn.Linear(width, outputs))
    return nn.Sequential(*layers)


class ValueNetwork(nn.Module):
    """The correction V(s^jn) - V_sl(s^jn) to the straight-line value (``value.py``).

    The output layer starts at zero, so an untrained network gives the straight-line value.
    """

    def __init__(self, inputs: int, hidden: tuple[int, ...] = VALUE_HIDDEN):
        super().__init__()
        self.hidden = tuple(hidden)
        self.net = mlp(inputs, self.hidden, 1)
        nn.init.zeros_(self.net[-1].weight)
        nn.init.zeros_(self.net[-1].bias)

    @property
    def standardise(self) -> Standardise:
        return self.net[0]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x).squeeze(-1)


class SinrNetwork(nn.Module):
    """L_w(s_B^jn): logits over the quantised SINR levels at a position."""

    def __init__(self, inputs: int, levels: int, hidden: tuple[int, ...] = SINR_HIDDEN):
        super().__init__()
        self.hidden = tuple(hidden)
        self.net = mlp(inputs, self.hidden, levels)

    @property
    def standardise(self) -> Standardise:
        return self.net[0]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


@dataclass
class RltcwModel:
    """The pair of networks with the metadata needed to use them correctly."""

    layout: FeatureLayout
    level_edges_linear: tuple[float, ...]
    value_net: ValueNetwork
    sinr_net: SinrNetwork
    assumptions: dict = field(default_factory=dict)
    training: dict = field(default_factory=dict)
    decision: dict = field(default_factory=dict)
    """Lookahead settings the networks were trained with (reward terms, γ, R_s projection)."""

    @classmethod
    def fresh(cls, layout: FeatureLayout, level_edges_linear: tuple[float, ...], assumptions: dict,
              seed: int, value_hidden: tuple[int, ...] = VALUE_HIDDEN,
              sinr_hidden: tuple[int, ...] = SINR_HIDDEN) -> "RltcwModel":
        torch.manual_seed(seed)
        return cls(layout, tuple(level_edges_linear), ValueNetwork(layout.value_size, value_hidden),
                   SinrNetwork(layout.sinr_size, len(level_edges_linear) + 1, sinr_hidden),
                   dict(assumptions))

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save({
            "format": MODEL_FORMAT,
            "layout": self.layout.as_dict(),
            "level_edges_linear": list(self.level_edges_linear),
            "value_hidden": list(self.value_net.hidden),
            "sinr_hidden": list(self.sinr_net.hidden),
            "value": self.value_net.state_dict(),
            "sinr": self.sinr_net.state_dict(),
            "assumptions": self.assumptions,
            "training": self.training,
            "decision": self.decision,
        }, path)
        write_frozen(self, path.with_suffix(".npz"), source=path)  # what a torch-free node loads
        return path

    @classmethod
    def load(cls, path: str | Path, expect: FeatureLayout | None = None) -> "RltcwModel":
        """Load a model file; ``expect`` (if given) must match the file's feature layout."""
        path = Path(path)
        if not path.is_file():
            raise ModelFileError(f"{path}: model file not found")
        try:
            blob = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as exc:  # torch raises many types for a corrupt file
            raise ModelFileError(f"{path}: not a readable model file ({_first_line(exc)})") from exc
        if not isinstance(blob, dict) or blob.get("format") != MODEL_FORMAT:
            raise ModelFileError(f"{path}: not a {MODEL_FORMAT} file")
        layout_dict = blob["layout"]
        if layout_dict.get("version") != FEATURE_LAYOUT_VERSION:
            raise ModelFileError(f"{path}: feature layout version {layout_dict.get('version')} "
                                 f"but this code reads version {FEATURE_LAYOUT_VERSION}")
        layout = FeatureLayout(**layout_dict)
        if expect is not None and (expect.neighbours, expect.gbs, expect.include_gbs) != (
                layout.neighbours, layout.gbs, layout.include_gbs):
            raise ModelFileError(
                f"{path}: built for {layout.neighbours} neighbours, {layout.gbs} GBSs, "
                f"GBS features {'on' if layout.include_gbs else 'off'}; this policy needs "
                f"{expect.neighbours}, {expect.gbs}, {'on' if expect.include_gbs else 'off'}")
        edges = tuple(blob["level_edges_linear"])
        model = cls(layout, edges,
                    ValueNetwork(layout.value_size, tuple(blob.get("value_hidden", VALUE_HIDDEN))),
                    SinrNetwork(layout.sinr_size, len(edges) + 1,
                                tuple(blob.get("sinr_hidden", SINR_HIDDEN))),
                    blob.get("assumptions", {}), blob.get("training", {}), blob.get("decision", {}))
        model.value_net.load_state_dict(blob["value"])
        model.sinr_net.load_state_dict(blob["sinr"])
        model.value_net.eval()
        model.sinr_net.eval()
        return model
