"""RLTCW-SP training (Algorithm 1) on any batched world, without importing a simulator.

Read top to bottom, ``Trainer.run`` is the algorithm:

1. warm-up: ``warmup_cases`` flights with the straight-line value (the value network's output
   layer starts at zero, ``value.py``) give the standardisation statistics and the first SINR
   measurements, on which the SINR-prediction network is fitted (this replaces the paper's ORCA
   imitation step: the straight-line value already flies, and ORCA's waits taught hovering);
2. per episode: ``cases_per_episode`` cases flown by all UAVs at once, ε-greedy, with the current
   networks; TD(λ) targets bootstrapped from a *target* value network, bounded, into the replay
   memory D; measured (location, SINR level) pairs into D_w; minibatch updates of both networks;
   the target network follows every ``target_update_every`` episodes;
3. the value network of the validation round with the best score is the one returned (episode 0
   is the straight-line value itself), with the SINR network trained on every measurement.
"""

from __future__ import annotations

import copy
import csv
import json
import math
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Callable, Iterable, Protocol

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from uav_msgs_py.scenario import Scenario
from uav_cellular_model.levels import SinrLevels
from uav_nav_policy.networks.nets import SINR_HIDDEN, VALUE_HIDDEN, RltcwModel
from uav_nav_policy.networks.replay import Memory
from uav_nav_policy.policies.reward import RewardConfig
from uav_nav_policy.policies.rltcw import COLLISION_HORIZON_S, VARIANTS, RltcwPolicy, layout_for
from uav_nav_policy.training.rollout import World, fly, summary
from uav_nav_policy.training.sinr_pairs import measured_pairs
from uav_nav_policy.policies.value import state_value


DEPLOYMENT_FAMILIES = ("none", "layouts", "full")


class Measurements(Protocol):
    """SINR (dB) measured at positions (N, 2) with a deployment's active GBSs (K, 2)."""

    positions: np.ndarray
    sinr_db: np.ndarray
    gbs_xy: np.ndarray


class EpisodeSource(Protocol):
    """Where worlds come from: warm-up and training episodes, the fixed validation set, and the
    surveys whose measurements start D_w (``sinr_survey_points``)."""

    scenario: Scenario

    def warmup_worlds(self) -> Iterable[World]: ...

    def surveys(self) -> Iterable[Measurements]: ...

    def training_world(self, episode: int) -> World: ...

    def validation_world(self) -> World: ...


@dataclass
class TrainConfig:
    """Hyper-parameters of Algorithm 1 (paper values where it gives them); read from YAML."""

    seed: int = 0
    scenario: str = "paper"
    variant: str = "rltcw-sp"
    agents: int = 2
    episodes: int = 40
    cases_per_episode: int = 50
    warmup_cases: int = 200
    sinr_warmup_epochs: int = 20
    epsilon_start: float = 0.05
    epsilon_end: float = 0.01
    epsilon_decay_episodes: int = 30
    replay_capacity: int = 100_000
    sinr_capacity: int = 100_000
    batch_size: int = 200
    learning_rate: float = 1e-3
    sinr_learning_rate: float = 0.01
    weight_decay: float = 1e-4
    value_updates: int = 200
    sinr_updates: int = 100
    target_update_every: int = 1
    validate_every: int = 5
    validation_cases: int = 200
    checkpoint_every: int = 5
    deployment_family: str = "none"
    """Where training episodes fly: ``none`` (the scenario), ``layouts`` (family members with the
    scenario's radio: layouts, GBS counts, outages, areas, vehicle lags) or ``full`` (the radio
    drawn too); validation stays on the scenario. See ``uav_cellular_model.deployments``."""
    td_lambda: float = 0.5
    project_to_check: bool = True
    collision_horizon_s: float = COLLISION_HORIZON_S
    init_model: str = ""
    """Warm start: a model file whose networks replace the warm-up's SINR fit (e.g. 2 -> 5 UAVs)."""
    refit_sinr: bool = False
    """After a warm start, fly the warm-up cases with the loaded networks and refit the SINR
    network on what they measured (adapting a model to another radio); ``uav-adapt`` sets it."""
    sinr_survey_points: int = 0
    """Survey measurements of the training deployment that start D_w: evenly spread over the
    area, they teach the SINR network the holes the flights' lines miss (``uav_sim_world.survey``)."""
    sinr_survey_members: int = 0
    """Members of the layout family (the scenario's radio) surveyed too, as many points in all
    as the deployment's, so the SINR network reads coverage from GBS geometry, not one layout."""
    torch_threads: int = 1
    value_hidden: tuple[int, ...] = VALUE_HIDDEN
    sinr_hidden: tuple[int, ...] = SINR_HIDDEN
    reward: RewardConfig = field(default_factory=RewardConfig)

    @classmethod
    def from_dict(cls, data: dict, source: str = "config") -> "TrainConfig":
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"{source}: unknown field '{unknown[0]}' (known: {', '.join(sorted(known))})")
        data = dict(data)
        reward = data.pop("reward", {}) or {}
        rknown = {f.name for f in fields(RewardConfig)}
        bad = sorted(set(reward) - rknown)
        if bad:
            raise ValueError(f"{source}: unknown field 'reward.{bad[0]}'")
        for key in ("value_hidden", "sinr_hidden"):
            if key in data:
                data[key] = tuple(int(v) for v in data[key])
        config = cls(**data, reward=RewardConfig(**reward))
        _check_fields(config, source)
        _check_fields(config.reward, source, "reward.")
        if config.deployment_family not in DEPLOYMENT_FAMILIES:
            raise ValueError(f"{source}: field 'deployment_family': expected one of "
                             f"{', '.join(DEPLOYMENT_FAMILIES)}, got {config.deployment_family!r}")
        if config.variant not in VARIANTS:
            raise ValueError(f"{source}: field 'variant': unknown variant {config.variant!r}; "
                             f"choose from {', '.join(VARIANTS)}")
        return config

    def as_dict(self) -> dict:
        return asdict(self)

    def epsilon(self, episode: int) -> float:
        frac = min(1.0, episode / max(1, self.epsilon_decay_episodes))
        return self.epsilon_start + frac * (self.epsilon_end - self.epsilon_start)


POSITIVE_FIELDS = frozenset({
    "agents", "cases_per_episode", "warmup_cases", "replay_capacity", "sinr_capacity", "batch_size",
    "learning_rate", "sinr_learning_rate", "target_update_every", "validate_every",
    "validation_cases", "checkpoint_every", "collision_horizon_s", "torch_threads",
    "epsilon_decay_episodes", "gamma_per_s"})
"""Numeric config fields that must be > 0 (the other counts and rates must be >= 0)."""
UNIT_FIELDS = frozenset({"epsilon_start", "epsilon_end", "td_lambda", "gamma_per_s"})
"""Fields that must lie in [0, 1]."""
SIGNED_FIELDS = frozenset({"collision", "marginal_sinr", "disconnected", "per_step", "stuck", "arrival"})
"""Reward magnitudes, which may take either sign."""


def _check_fields(config, source: str, prefix: str = "") -> None:
    """Raise ValueError naming the first field of a config dataclass whose value has the wrong
    type or is out of range, so a bad YAML value fails at load, not deep inside training."""
    defaults = type(config)()
    for f in fields(config):
        value, default, name = getattr(config, f.name), getattr(defaults, f.name), prefix + f.name
        if isinstance(default, bool):
            why = None if isinstance(value, bool) else "expected true or false"
        elif isinstance(default, int):
            why = None if isinstance(value, int) and not isinstance(value, bool) else "expected an integer"
        elif isinstance(default, float):
            why = (None if isinstance(value, (int, float)) and not isinstance(value, bool)
                   and math.isfinite(value) else "expected a finite number")
        elif isinstance(default, str):
            why = None if isinstance(value, str) else "expected a string"
        else:
            continue
        if why is None and isinstance(default, (int, float)) and not isinstance(default, bool):
            if f.name in POSITIVE_FIELDS and value <= 0:
                why = "must be > 0"
            elif f.name not in SIGNED_FIELDS and value < 0:
                why = "must be >= 0"
            elif f.name in UNIT_FIELDS and value > 1:
                why = "must be <= 1"
        if why is not None:
            raise ValueError(f"{source}: field '{name}': {why}, got {value!r}")


def selection_score(val: dict) -> tuple[float, float, float]:
    """How validation results (a ``summary``) rank, higher first: best SR, then fewest failures,
    then the shortest added mission time."""
    amt = val.get("amt", float("nan"))
    return val["sr"], -val["cr"] - val["dr"], -amt if amt == amt else -1e9


class Trainer:
    """Runs Algorithm 1 with checkpoints, a CSV log and a progress bar."""

    LOG_FIELDS = ("episode", "epsilon", "value_loss", "mean_value", "sinr_accuracy", "sinr_loss",
                  "replay_size", "sinr_memory", "train_sr", "train_cr", "train_dr", "train_stuck",
                  "val_sr", "val_cr", "val_dr", "val_stuck", "val_amt", "wall_s")

    def __init__(self, config: TrainConfig, source: EpisodeSource, out_dir: str | Path):
        self.cfg = config
        self.source = source
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(config.torch_threads)
        self.rng = np.random.default_rng(config.seed)
        scenario = source.scenario
        layout = layout_for(scenario, config.variant)
        levels = SinrLevels.from_radio(scenario.radio)
        self.model = RltcwModel.fresh(layout, levels.edges_linear, assumptions=scenario_assumptions(scenario),
                                      seed=config.seed, value_hidden=config.value_hidden,
                                      sinr_hidden=config.sinr_hidden)
        self.model.decision = {"reward": asdict(config.reward), "project_to_check": config.project_to_check,
                               "collision_horizon_s": config.collision_horizon_s}
        self.target = copy.deepcopy(self.model.value_net)
        self.value_opt = torch.optim.Adam(self.model.value_net.parameters(), lr=config.learning_rate,
                                          weight_decay=config.weight_decay)
        self.sinr_opt = torch.optim.Adam(self.model.sinr_net.parameters(), lr=config.sinr_learning_rate,
                                         weight_decay=config.weight_decay)
        self.replay = Memory(config.replay_capacity, layout.value_size)
        self.sinr_memory = Memory(config.sinr_capacity, layout.sinr_size, target_dtype=np.int64)
        self.episode = 0
        self.elapsed = 0.0

    # ----- the algorithm -----------------------------------------------------------------------
    def run(self, progress: bool = True, resume: bool = True, selected_sinr: bool = False) -> RltcwModel:
        """Train to ``cfg.episodes`` (resuming from the checkpoint if one exists). The returned
        model has the selected validation round's value network and the SINR network trained
        through the last episode, or with ``selected_sinr`` the selected round's (``uav-adapt``:
        in a new radio, fine-tuning flights that end at their first disconnection made it worse,
        tilt15 validation SR 0.78 -> 0.69)."""
        resumed = resume and self.load_checkpoint()
        log_path = self.out / "train_log.csv"
        started = time.perf_counter() - self.elapsed
        if not resumed:
            self.best_path.unlink(missing_ok=True)
            if self.cfg.init_model:
                self.warm_start(Path(self.cfg.init_model))
                if self.cfg.refit_sinr:
                    self.refit_sinr()
            else:
                self.warm_up()
            with log_path.open("w", newline="") as f:
                csv.writer(f).writerow(self.LOG_FIELDS)
            val = self.validate()
            self.keep_if_best(val)
            self.log(self._row(0, float("nan"), float("nan"), float("nan"), float("nan"), float("nan"),
                               {}, val, started))
        bar = tqdm(total=self.cfg.episodes, initial=self.episode, unit="episode", disable=not progress,
                   desc=f"train {self.cfg.variant}")
        while self.episode < self.cfg.episodes:
            eps = self.cfg.epsilon(self.episode)
            policy = self.policy(eps)
            world = self.source.training_world(self.episode)
            policy.reset(world.scenario, *world.outcome.shape)
            roll = fly(world, policy, self.target_values, td_lambda=self.cfg.td_lambda)
            accuracy = self.sinr_accuracy(roll.sinr_x, roll.sinr_level)
            self.replay.add(roll.state_x, roll.correction)
            self.sinr_memory.add(roll.sinr_x, roll.sinr_level)
            value_loss = self.fit_value(self.cfg.value_updates)
            sinr_loss = self.fit_sinr(self.cfg.sinr_updates)
            self.episode += 1
            if self.episode % self.cfg.target_update_every == 0:
                self.target.load_state_dict(self.model.value_net.state_dict())
            val = self.validate() if self.episode % self.cfg.validate_every == 0 else {}
            if val:
                self.keep_if_best(val)
            self.elapsed = time.perf_counter() - started
            self.log(self._row(self.episode, eps, value_loss, roll.initial_value, accuracy, sinr_loss,
                               summary(roll.outcome, roll.end_time), val, started))
            if self.episode % self.cfg.checkpoint_every == 0 or self.episode == self.cfg.episodes:
                self.save_checkpoint()
            bar.set_postfix(sr=f"{val.get('sr', float('nan')):.2f}", acc=f"{accuracy:.2f}")
            bar.update(1)
        bar.close()
        best = torch.load(self.best_path, map_location="cpu", weights_only=False)
        self.model.value_net.load_state_dict(best["value"])  # the SINR network keeps all its data
        if selected_sinr:
            self.model.sinr_net.load_state_dict(best["sinr"])
        self.model.training = {"config": self.cfg.as_dict(), "episodes": self.episode,
                               "wall_time_s": round(self.elapsed, 1), "selected_episode": best["episode"],
                               "selected_validation": best["validation"]}
        return self.model

    def warm_up(self) -> None:
        """Straight-line-value flights: standardisation statistics and the first SINR fit."""
        rolls = self.fly_warmup()
        x, sx, sy = (np.concatenate([getattr(r, k) for r in rolls])
                     for k in ("state_x", "sinr_x", "sinr_level"))
        self.model.value_net.standardise.fit(x)
        self.target.standardise.fit(x)
        self.warmup = {"state_rows": len(x)}
        self.fit_sinr_on(sx, sy)

    def warm_start(self, path: Path) -> None:
        """Start from another model's networks (e.g. the 2-UAV ones for the multi-UAV model)."""
        source = RltcwModel.load(path, expect=self.model.layout)
        self.model.value_net.load_state_dict(source.value_net.state_dict())
        self.target.load_state_dict(source.value_net.state_dict())
        self.model.sinr_net.load_state_dict(source.sinr_net.state_dict())
        self.warmup = {"warm_start": str(path)}
        if not self.cfg.refit_sinr:  # the surveys stay in D_w, so training keeps what they taught
            x, y = self.survey_pairs()
            self.sinr_memory.add(x, y)
            self.warmup["survey_pairs"] = len(x)
        write_json(self.out / "warmup.json", self.warmup)

    def refit_sinr(self) -> None:
        """Fly the warm-up cases with the warm-started networks and refit the SINR network (its
        standardisation included) on their measurements: the paper's D_w, gathered in the new world."""
        rolls = self.fly_warmup()
        sx, sy = (np.concatenate([getattr(r, k) for r in rolls]) for k in ("sinr_x", "sinr_level"))
        self.fit_sinr_on(sx, sy)

    def fit_sinr_on(self, sx: np.ndarray, sy: np.ndarray) -> None:
        """Start D_w with the warm-up flights' pairs (sx, sy) and the surveys', and fit the SINR
        network (its standardisation included) on them; accuracies are the flights'."""
        before = self.sinr_accuracy(sx, sy)
        vx, vy = self.survey_pairs()
        x, y = np.concatenate([sx, vx]), np.concatenate([sy, vy])
        self.model.sinr_net.standardise.fit(x)
        self.sinr_memory.add(x, y)
        self.fit_sinr(max(1, self.cfg.sinr_warmup_epochs * len(x) // self.cfg.batch_size))
        self.warmup = {**self.warmup, "sinr_pairs": len(sx), "survey_pairs": len(vx),
                       "sinr_accuracy_before": before, "sinr_accuracy_after": self.sinr_accuracy(sx, sy)}
        write_json(self.out / "warmup.json", self.warmup)

    def survey_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """D_w rows (x, y) of the source's surveys (none unless ``sinr_survey_points``)."""
        pairs = [measured_pairs(self.model, s.positions, s.gbs_xy, s.sinr_db)
                 for s in self.source.surveys()]
        if not pairs:
            return (np.zeros((0, self.model.layout.sinr_size), dtype=np.float32),
                    np.zeros(0, dtype=np.int64))
        return np.concatenate([p[0] for p in pairs]), np.concatenate([p[1] for p in pairs])

    # ----- pieces ------------------------------------------------------------------------------
    def fly_warmup(self) -> list:
        """The warm-up cases flown with the current networks (ε at its start), one rollout a world."""
        policy = self.policy(self.cfg.epsilon_start)
        rolls = []
        for world in self.source.warmup_worlds():
            policy.reset(world.scenario, *world.outcome.shape)
            rolls.append(fly(world, policy, self.target_values))
        return rolls

    def policy(self, epsilon: float) -> RltcwPolicy:
        return RltcwPolicy(self.model, self.cfg.variant, self.cfg.reward, epsilon=epsilon,
                           seed=int(self.rng.integers(2 ** 31)),
                           project_to_check=self.cfg.project_to_check,
                           collision_horizon_s=self.cfg.collision_horizon_s)

    def target_values(self, rows: np.ndarray) -> np.ndarray:
        """V of feature rows (..., F) by the target network: the bootstrap of the TD targets."""
        return state_value(rows, self.target, self.cfg.reward, self.source.scenario.timing.step_s)

    def fit_value(self, updates: int) -> float:
        """Minibatch updates of the value network's correction on D (mean squared error)."""
        return self._fit_on(self.model.value_net, self.value_opt, self.replay, nn.functional.mse_loss, updates)

    def fit_sinr(self, updates: int) -> float:
        """Minibatch updates of the SINR-prediction network on D_w (cross-entropy over levels)."""
        return self._fit_on(self.model.sinr_net, self.sinr_opt, self.sinr_memory, nn.functional.cross_entropy,
                            updates)

    def _fit_on(self, net: nn.Module, optimiser, memory: Memory, loss_fn: Callable, updates: int) -> float:
        if memory.size == 0:
            return float("nan")
        return _fit(net, optimiser, lambda: memory.sample(self.rng, self.cfg.batch_size), loss_fn, updates)

    def sinr_accuracy(self, x: np.ndarray, y: np.ndarray) -> float:
        """Accuracy on data not yet trained on (the newest episode's measurements)."""
        if len(x) == 0:
            return float("nan")
        with torch.no_grad():
            pred = self.model.sinr_net(torch.from_numpy(x)).argmax(dim=-1).numpy()
        return float(np.mean(pred == y))

    def validate(self, policy: RltcwPolicy | None = None) -> dict:
        """``summary`` of ``policy`` (default: the greedy training policy) on the validation cases."""
        world = self.source.validation_world()
        policy = policy or self.policy(0.0)
        policy.reset(world.scenario, *world.outcome.shape)
        while not world.done:
            world.step(policy.act(world.observe()))
        return summary(world.outcome, world.end_time, getattr(world, "straight_time", None))

    @property
    def best_path(self) -> Path:
        return self.out / "best.pt"

    def keep_if_best(self, val: dict) -> None:
        """Model selection on the validation cases (never the test ones, ``selection_score``)."""
        score = selection_score(val)
        if self.best_path.is_file():
            best = torch.load(self.best_path, map_location="cpu", weights_only=False)
            if tuple(best["score"]) >= score:
                return
        torch.save({"episode": self.episode, "score": score, "validation": val,
                    "value": self.model.value_net.state_dict(), "sinr": self.model.sinr_net.state_dict()},
                   self.best_path)

    # ----- persistence and log -----------------------------------------------------------------
    @property
    def checkpoint_path(self) -> Path:
        return self.out / "checkpoint.pt"

    def save_checkpoint(self) -> None:
        tmp = self.checkpoint_path.with_suffix(".tmp")
        torch.save({"episode": self.episode, "elapsed": self.elapsed,
                    "value": self.model.value_net.state_dict(), "target": self.target.state_dict(),
                    "sinr": self.model.sinr_net.state_dict(),
                    "value_opt": self.value_opt.state_dict(), "sinr_opt": self.sinr_opt.state_dict(),
                    "replay": self.replay.state(), "sinr_memory": self.sinr_memory.state(),
                    "rng": self.rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
                    "config": self.cfg.as_dict()}, tmp)
        tmp.replace(self.checkpoint_path)

    def load_checkpoint(self) -> bool:
        if not self.checkpoint_path.is_file():
            return False
        blob = torch.load(self.checkpoint_path, map_location="cpu", weights_only=False)
        saved, current = dict(blob["config"]), self.cfg.as_dict()
        saved.pop("episodes"), current.pop("episodes")
        if saved != current:
            raise ValueError(f"{self.checkpoint_path}: checkpoint was made with another config; "
                             "use a new --out directory or the same config (only 'episodes' may change)")
        self.model.value_net.load_state_dict(blob["value"])
        self.target.load_state_dict(blob["target"])
        self.model.sinr_net.load_state_dict(blob["sinr"])
        self.value_opt.load_state_dict(blob["value_opt"])
        self.sinr_opt.load_state_dict(blob["sinr_opt"])
        self.replay.restore(blob["replay"])
        self.sinr_memory.restore(blob["sinr_memory"])
        self.rng.bit_generator.state = blob["rng"]
        torch.set_rng_state(blob["torch_rng"])
        self.episode, self.elapsed = blob["episode"], blob["elapsed"]
        return True

    def _row(self, episode, eps, value_loss, mean_value, accuracy, sinr_loss, train, val, started) -> dict:
        return {"episode": episode, "epsilon": eps, "value_loss": value_loss, "mean_value": mean_value,
                "sinr_accuracy": accuracy, "sinr_loss": sinr_loss, "replay_size": self.replay.size,
                "sinr_memory": self.sinr_memory.size,
                **{f"train_{k}": train.get(k, "") for k in ("sr", "cr", "dr", "stuck")},
                **{f"val_{k}": val.get(k, "") for k in ("sr", "cr", "dr", "stuck", "amt")},
                "wall_s": round(time.perf_counter() - started, 2)}

    def log(self, row: dict) -> None:
        with (self.out / "train_log.csv").open("a", newline="") as f:
            csv.DictWriter(f, self.LOG_FIELDS).writerow(
                {k: (f"{v:.5g}" if isinstance(v, float) else v) for k, v in row.items()})


def _fit(net: nn.Module, optimiser: torch.optim.Optimizer, batch: Callable[[], tuple[np.ndarray, np.ndarray]],
         loss_fn: Callable, updates: int) -> float:
    """``updates`` gradient steps of ``net`` on minibatches from ``batch``; the mean loss."""
    net.train()
    losses = []
    for _ in range(updates):
        x, y = batch()
        loss = loss_fn(net(torch.from_numpy(x)), torch.from_numpy(y))
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        losses.append(loss.item())
    net.eval()
    return float(np.mean(losses))


def scenario_assumptions(scenario: Scenario) -> dict:
    """The scenario facts a trained model depends on, stored in its file."""
    return {"scenario": scenario.name, "radius_m": scenario.uav.radius_m,
            "max_speed_mps": scenario.uav.max_speed_mps, "step_s": scenario.timing.step_s,
            "max_turn_rate_dps": scenario.uav.max_turn_rate_dps,
            "velocity_time_constant_s": scenario.uav.velocity_time_constant_s,
            "connectivity_window_s": scenario.timing.connectivity_window_s,
            "sinr_threshold_db": scenario.radio.sinr_threshold_db,
            "altitude_m": scenario.uav.altitude_m, "observed_neighbours": scenario.uav.observed_neighbours,
            "observed_gbs": scenario.radio.observed_gbs}


def write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=2) + "\n")
