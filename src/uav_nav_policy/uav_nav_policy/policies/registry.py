"""Policies by name, as ``uav-eval --policy`` and the nodes select them."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Callable

from uav_nav_policy.policies.baselines import JointOrcaPolicy, StraightPolicy
from uav_nav_policy.networks.inference import frozen_beside
from uav_nav_policy.policies.policy import Policy
from uav_nav_policy.policies.rltcw import VARIANTS, RltcwPolicy

MODEL_DIR = Path(__file__).resolve().parents[1] / "models"
SHIPPED_MODELS = {
    # variant: (model for one or two UAVs, model for more UAVs)
    "rltcw-sp": ("rltcw_sp_2uav.pt", "rltcw_sp_multi.pt"),
    "rltcw-aw": ("rltcw_sp_2uav.pt", "rltcw_sp_multi.pt"),
    "rltcw": ("rltcw_2uav.pt", "rltcw_2uav.pt"),
    "cadrl": ("cadrl_2uav.pt", "cadrl_2uav.pt"),
}
STRAIGHT_VALUE_BASELINES = {"slv-sp": "rltcw-sp", "slv-aw": "rltcw-aw", "slv-rltcw": "rltcw",
                            "slv-cadrl": "cadrl"}
"""The same lookahead with the straight-line value instead of the value network (no learned
value): what learning adds is the gap to the learned variant. ``slv-sp`` predicts SINR with the
shipped SINR network, ``slv-aw`` with the antenna model; ``slv-cadrl`` ignores connectivity."""


def straight_value_name(variant: str) -> str:
    """The ``slv-*`` baseline that flies ``variant``'s lookahead with the straight-line value."""
    return next(name for name, v in STRAIGHT_VALUE_BASELINES.items() if v == variant)


def shipped_model(variant: str, agents: int) -> Path:
    """The shipped weights a variant uses for ``agents`` UAVs (2-UAV networks for 1-2)."""
    two, multi = SHIPPED_MODELS[variant]
    return MODEL_DIR / (two if agents <= 2 else multi)


def load_model(path: Path, trainable: bool = False):
    """The networks to decide with: the numpy form saved beside ``path`` (no torch needed) where
    one made from that file exists and nothing will train them, else the torch model. The
    numpy form is read once per file version and shared (nothing writes to it), so a container's
    hosted UAVs hold one copy and share its route fields (``rltcw.SHARED_ROUTES``)."""
    if not trainable:
        path = Path(path).resolve()
        frozen = _frozen_beside(str(path), _version(path), _version(path.with_suffix(".npz")))
        if frozen is not None:
            return frozen
    from uav_nav_policy.networks.nets import RltcwModel

    return RltcwModel.load(path)


def _version(path: Path) -> tuple[int, int] | None:
    """A file's version as its modification time and size (None: no such file)."""
    try:
        stat = path.stat()
    except OSError:
        return None
    return stat.st_mtime_ns, stat.st_size


@lru_cache(maxsize=16)
def _frozen_beside(path: str, model_version, numpy_version):
    """``frozen_beside`` of one version of a model file and of the numpy form beside it."""
    return frozen_beside(path)


def _learned(variant: str, learned_value: bool = True, name: str | None = None):
    """A factory of ``variant``'s policy; ``trainable=True`` (online SINR learning) or torch
    inference loads the torch networks. It flies with its ORCA shield unless ``shield=False``
    (training's rollouts fly without)."""
    def factory(model: str | Path | None = None, agents: int = 2, trainable: bool = False,
                **options) -> Policy:
        path = Path(model) if model else shipped_model(variant, agents)
        torch_needed = trainable or options.get("inference") == "torch"
        options.setdefault("shield", True)
        policy = RltcwPolicy(load_model(path, torch_needed), variant, learned_value=learned_value,
                             **options)
        policy.name = name or variant
        return policy
    return factory

_FACTORIES: dict[str, Callable[..., Policy]] = {
    "straight": lambda **_: StraightPolicy(),
    "orca": lambda **_: JointOrcaPolicy(),
    **{variant: _learned(variant) for variant in VARIANTS},
    **{name: _learned(variant, learned_value=False, name=name)
       for name, variant in STRAIGHT_VALUE_BASELINES.items()},
}


def policy_names() -> list[str]:
    return sorted(_FACTORIES)


def register(name: str, factory: Callable[..., Policy]) -> None:
    """Make a policy selectable by name; factories accept keyword options they may ignore."""
    _FACTORIES[name] = factory


def make_policy(name: str, **options) -> Policy:
    """Build a policy by name; unknown names list the known ones."""
    try:
        factory = _FACTORIES[name]
    except KeyError:
        raise ValueError(f"unknown policy {name!r}; choose from {', '.join(policy_names())}") from None
    return factory(**options)
