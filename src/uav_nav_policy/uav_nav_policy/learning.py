"""RLTCW-SP training (Algorithm 1) on any batched world, without importing a simulator.

The trainer is handed worlds by an ``EpisodeSource`` (the simulator package provides one), so
the same code trains on the batched core today and could train on another world tomorrow:

1. ORCA flights -> state-value pairs V = R_arrival * γ^{t_g} -> supervised fit of the value net;
2. per episode: n cases flown by all UAVs at once with the current networks (ε-greedy), then
   TD targets V_t = R_t + γ^Δt V(s_{t+1}) (V_T = R_T at terminal events) into the replay memory D
   and measured (location, SINR level) pairs into D_w; then minibatch updates of both networks.
3. the value network of the validation round with the best success rate is the one returned,
   with the SINR-prediction network as trained on all measurements.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Callable, Iterable, Protocol

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from uav_msgs_py.observation import Observation
from uav_msgs_py.scenario import Scenario
from uav_cellular_model.levels import SinrLevels
from uav_nav_policy.features import sinr_features
from uav_nav_policy.networks import SINR_HIDDEN, VALUE_HIDDEN, RltcwModel
from uav_nav_policy.policy import Policy
from uav_nav_policy.reward import RewardConfig, collision_reward, sinr_reward
from uav_nav_policy.rltcw import RltcwPolicy, layout_for

SUCCESS, COLLISION, DISCONNECTION, STUCK = 1, 2, 3, 4  # outcome codes of the world contract


class World(Protocol):
    """The batched-world interface the trainer needs (``uav_sim_world.world.BatchedWorld`` has it)."""

    scenario: Scenario
    step_index: int
    check_every: int
    outcome: np.ndarray
    end_time: np.ndarray
    position: np.ndarray

    @property
    def done(self) -> bool: ...

    def observe(self) -> Observation: ...

    def step(self, command: np.ndarray): ...


class EpisodeSource(Protocol):
    """Where worlds come from: demonstrations, training episodes and the fixed validation set."""

    scenario: Scenario

    def demonstrations(self) -> Iterable[tuple[World, Policy]]:
        """Worlds, each with the expert (an ORCA flavour) that flies it for the initial value fit."""
        ...

    def training_world(self, episode: int) -> World: ...

    def validation_world(self) -> World: ...


@dataclass
class TrainConfig:
    """Hyper-parameters of Algorithm 1 (paper values where it gives them); read from YAML."""

    seed: int = 0
    scenario: str = "paper"
    variant: str = "rltcw-sp"
    agents: int = 2
    episodes: int = 300
    cases_per_episode: int = 50
    demo_cases: int = 400
    demo_epochs: int = 30
    epsilon_start: float = 0.5
    epsilon_end: float = 0.1
    epsilon_decay_episodes: int = 200
    replay_capacity: int = 30_000
    sinr_capacity: int = 100_000
    batch_size: int = 200
    learning_rate: float = 0.01
    weight_decay: float = 1e-4
    value_updates: int = 50
    sinr_updates: int = 50
    validate_every: int = 10
    validation_cases: int = 100
    checkpoint_every: int = 10
    randomise_gbs: bool = False
    td_lambda: float = 0.0
    project_to_check: bool = False
    demo_fraction: float = 0.0
    """Share of every value minibatch drawn from the demonstrations, which stay in memory."""
    init_model: str = ""
    """Warm start: a model file whose networks replace the demonstrations' initial fit."""
    torch_threads: int = 2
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
        return cls(**data, reward=RewardConfig(**reward))

    def as_dict(self) -> dict:
        return asdict(self)

    def epsilon(self, episode: int) -> float:
        frac = min(1.0, episode / max(1, self.epsilon_decay_episodes))
        return self.epsilon_start + frac * (self.epsilon_end - self.epsilon_start)


class Memory:
    """A fixed-capacity ring buffer of (input row, target) pairs."""

    def __init__(self, capacity: int, width: int, target_dtype=np.float32):
        self.x = np.zeros((capacity, width), dtype=np.float32)
        self.y = np.zeros(capacity, dtype=target_dtype)
        self.size = 0
        self.head = 0

    def add(self, x: np.ndarray, y: np.ndarray) -> None:
        for start in range(0, len(x), len(self.x)):
            xs, ys = x[start:start + len(self.x)], y[start:start + len(self.x)]
            idx = (self.head + np.arange(len(xs))) % len(self.x)
            self.x[idx], self.y[idx] = xs, ys
            self.head = (self.head + len(xs)) % len(self.x)
            self.size = min(len(self.x), self.size + len(xs))

    def sample(self, rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
        idx = rng.integers(self.size, size=count)
        return self.x[idx], self.y[idx]

    def state(self) -> dict:
        return {"x": self.x[:self.size] if self.size < len(self.x) else self.x,
                "y": self.y[:self.size] if self.size < len(self.y) else self.y,
                "head": self.head}

    def restore(self, state: dict) -> None:
        n = len(state["x"])
        self.x[:n], self.y[:n] = state["x"], state["y"]
        self.size, self.head = n, int(state["head"])


@dataclass
class Rollout:
    """What one batched episode produced for learning."""

    state_x: np.ndarray     # (N, F) features of s_t of every flying UAV-step
    target: np.ndarray      # (N,) TD targets
    sinr_x: np.ndarray      # (M, S) SINR features at measured positions
    sinr_level: np.ndarray  # (M,) measured levels
    outcome: np.ndarray     # (B, J)
    end_time: np.ndarray    # (B, J)
    initial_value: float


def actual_reward(report, world: World, active: np.ndarray, levels: SinrLevels,
                  cfg: RewardConfig) -> tuple[np.ndarray, np.ndarray]:
    """The reward each flying UAV received in the step just taken, and whether it was terminal."""
    events = report.events
    reward = np.where(events == SUCCESS, cfg.arrival,
                      np.where(events == COLLISION, cfg.collision, collision_reward(report.min_gap, cfg)))
    if world.step_index % world.check_every == 0:
        measured = ~np.isin(events, (SUCCESS, COLLISION))
        level = levels.quantise(10.0 ** (world.sinr_db / 10.0))
        reward = reward + np.where(measured, sinr_reward(level, cfg), 0.0)
    reward = reward + cfg.per_step
    terminal = np.isin(events, (SUCCESS, COLLISION, DISCONNECTION))
    if cfg.stuck:
        reward = reward + np.where(events == STUCK, cfg.stuck, 0.0)
        terminal |= events == STUCK
    return np.where(active, reward, 0.0), terminal


def lambda_returns(reward: np.ndarray, terminal: np.ndarray, flying_next: np.ndarray,
                   next_value: np.ndarray, discount: float, lam: float) -> np.ndarray:
    """TD(λ) targets over (T, ...) arrays; λ = 0 gives the paper's R_t + γ V(s_{t+1}).

    A flight that ends without a terminal event (time limit) bootstraps from V(s_{t+1}).
    """
    target = np.zeros_like(reward)
    after = np.zeros_like(reward[0])
    for t in range(len(reward) - 1, -1, -1):
        blended = np.where(flying_next[t], (1.0 - lam) * next_value[t] + lam * after, next_value[t])
        target[t] = reward[t] + np.where(terminal[t], 0.0, discount * blended)
        after = target[t]
    return target


def fly(world: World, policy: RltcwPolicy, actor: Policy | None = None, td_lambda: float = 0.0) -> Rollout:
    """Fly one batched episode; ``actor`` (default: ``policy``) chooses the actions."""
    actor = actor or policy
    scenario = world.scenario
    levels = policy.levels
    layout = policy.model.layout
    cfg = policy.reward
    xs, rewards, terminals, actives = [], [], [], []
    sinr_x, sinr_y = [], []
    obs = world.observe()
    initial = None
    while True:
        active = obs.active.copy()
        feats = policy.state_features(obs)
        if initial is None:
            initial = float(policy.values(feats[active]).mean()) if active.any() else 0.0
        xs.append(feats)
        actives.append(active)
        measured = active
        sinr_x.append(sinr_features(obs.position[measured], obs.gbs_position[measured], layout))
        sinr_y.append(levels.quantise(10.0 ** (obs.sinr_db[measured] / 10.0)))
        if world.done:
            break
        report = world.step(actor.act(obs))
        reward, terminal = actual_reward(report, world, active, levels, cfg)
        rewards.append(reward)
        terminals.append(terminal)
        obs = world.observe()
        departed = active & ~obs.active & np.isin(report.events, (DISCONNECTION, STUCK))
        if departed.any():  # measured at their last instant, then gone
            sinr_x.append(sinr_features(obs.position[departed], obs.gbs_position[departed], layout))
            sinr_y.append(levels.quantise(10.0 ** (obs.sinr_db[departed] / 10.0)))
    x = np.stack(xs)                      # (T+1, B, J, F)
    next_value = policy.values(x[1:])     # (T, B, J)
    r, term, act = np.stack(rewards), np.stack(terminals), np.stack(actives)
    target = lambda_returns(r, term, act[1:], next_value, policy.discount, td_lambda)
    act = act[:-1]
    return Rollout(x[:-1][act].astype(np.float32), target[act].astype(np.float32),
                   np.concatenate(sinr_x).astype(np.float32), np.concatenate(sinr_y),
                   world.outcome.copy(), world.end_time.copy(), initial or 0.0)


def demonstration_pairs(world: World, policy: RltcwPolicy, actor: Policy) -> tuple[np.ndarray, np.ndarray]:
    """State-value pairs V = R_arrival γ^{t_g} from a flight of ``actor`` (ORCA), successes only."""
    xs, times, actives = [], [], []
    obs = world.observe()
    while True:
        xs.append(policy.state_features(obs))
        actives.append(obs.active.copy())
        times.append(obs.time_s)
        if world.done:
            break
        world.step(actor.act(obs))
        obs = world.observe()
    x, act = np.stack(xs), np.stack(actives)
    t_goal = world.end_time[None] - np.asarray(times)[:, None, None]
    keep = act & (world.outcome == SUCCESS)[None]
    value = policy.reward.arrival * policy.reward.gamma_per_s ** t_goal
    return x[keep].astype(np.float32), value[keep].astype(np.float32)


def summary(outcome: np.ndarray, end_time: np.ndarray, straight_time: np.ndarray | None = None) -> dict:
    """SR, CR, DR (and AMT when straight-line times are given) of a batch of flights."""
    out = {"sr": float(np.mean(outcome == SUCCESS)), "cr": float(np.mean(outcome == COLLISION)),
           "dr": float(np.mean(outcome == DISCONNECTION))}
    if straight_time is not None:
        ok = outcome == SUCCESS
        out["amt"] = float(np.mean((end_time - straight_time)[ok])) if ok.any() else float("nan")
    return out


class Trainer:
    """Runs Algorithm 1 with checkpoints, a CSV log and a progress bar."""

    LOG_FIELDS = ("episode", "epsilon", "value_loss", "mean_value", "sinr_accuracy", "sinr_loss",
                  "replay_size", "sinr_memory", "train_sr", "train_cr", "train_dr", "val_sr", "val_cr",
                  "val_dr", "val_amt", "wall_s")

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
        self.model.decision = {"reward": asdict(config.reward), "project_to_check": config.project_to_check}
        self.value_opt = torch.optim.Adam(self.model.value.parameters(), lr=config.learning_rate,
                                          weight_decay=config.weight_decay)
        self.sinr_opt = torch.optim.Adam(self.model.sinr.parameters(), lr=config.learning_rate,
                                         weight_decay=config.weight_decay)
        self.replay = Memory(config.replay_capacity, layout.value_size)
        self.demos = Memory(1, layout.value_size)
        self.sinr_memory = Memory(config.sinr_capacity, layout.sinr_size, target_dtype=np.int64)
        self.episode = 0
        self.elapsed = 0.0

    # ----- persistence -------------------------------------------------------------------------
    @property
    def checkpoint_path(self) -> Path:
        return self.out / "checkpoint.pt"

    def save_checkpoint(self) -> None:
        tmp = self.checkpoint_path.with_suffix(".tmp")
        torch.save({"episode": self.episode, "elapsed": self.elapsed,
                    "value": self.model.value.state_dict(), "sinr": self.model.sinr.state_dict(),
                    "value_opt": self.value_opt.state_dict(), "sinr_opt": self.sinr_opt.state_dict(),
                    "replay": self.replay.state(), "sinr_memory": self.sinr_memory.state(),
                    "demos": self.demos.state(),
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
        self.model.value.load_state_dict(blob["value"])
        self.model.sinr.load_state_dict(blob["sinr"])
        self.value_opt.load_state_dict(blob["value_opt"])
        self.sinr_opt.load_state_dict(blob["sinr_opt"])
        self.replay.restore(blob["replay"])
        self.sinr_memory.restore(blob["sinr_memory"])
        self.demos = Memory(max(1, len(blob["demos"]["x"])), self.model.layout.value_size)
        self.demos.restore(blob["demos"])
        self.rng.bit_generator.state = blob["rng"]
        torch.set_rng_state(blob["torch_rng"])
        self.episode, self.elapsed = blob["episode"], blob["elapsed"]
        return True

    # ----- learning steps ----------------------------------------------------------------------
    def policy(self, epsilon: float) -> RltcwPolicy:
        return RltcwPolicy(self.model, self.cfg.variant, self.cfg.reward, epsilon=epsilon,
                           seed=int(self.rng.integers(2 ** 31)),
                           project_to_check=self.cfg.project_to_check)

    def fit_value(self, updates: int, demo_fraction: float | None = None) -> float:
        """Minibatch updates of the value network on D (and the demonstrations' share)."""
        if self.replay.size == 0:
            return float("nan")
        share = self.cfg.demo_fraction if demo_fraction is None else demo_fraction
        from_demos = int(round(share * self.cfg.batch_size)) if self.demos.size else 0

        def batch() -> tuple[np.ndarray, np.ndarray]:
            x, y = self.replay.sample(self.rng, self.cfg.batch_size - from_demos)
            if from_demos:
                dx, dy = self.demos.sample(self.rng, from_demos)
                x, y = np.concatenate([x, dx]), np.concatenate([y, dy])
            return x, y

        return _fit(self.model.value, self.value_opt, batch, nn.functional.mse_loss, updates)

    def fit_sinr(self, updates: int) -> float:
        """Minibatch updates of the SINR-prediction network on D_w (cross-entropy over levels)."""
        if self.sinr_memory.size == 0:
            return float("nan")
        return _fit(self.model.sinr, self.sinr_opt,
                    lambda: self.sinr_memory.sample(self.rng, self.cfg.batch_size),
                    nn.functional.cross_entropy, updates)

    def sinr_accuracy(self, x: np.ndarray, y: np.ndarray) -> float:
        """Accuracy on data not yet trained on (the newest episode's measurements)."""
        if len(x) == 0:
            return float("nan")
        with torch.no_grad():
            pred = self.model.sinr(torch.from_numpy(x)).argmax(dim=-1).numpy()
        return float(np.mean(pred == y))

    def initialise(self) -> None:
        """Lines 1-4: ORCA demonstrations -> standardisation statistics and a supervised value fit."""
        policy = self.policy(0.0)
        xs, ys, sx = [], [], []
        for world, expert in self.source.demonstrations():
            policy.reset(world.scenario, *world.outcome.shape)
            expert.reset(world.scenario, *world.outcome.shape)
            x, y = demonstration_pairs(world, policy, expert)
            xs.append(x)
            ys.append(y)
            obs = world.observe()
            sx.append(sinr_features(obs.position.reshape(-1, 2),
                                    obs.gbs_position.reshape(-1, *obs.gbs_position.shape[-2:]),
                                    self.model.layout))
        x, y = np.concatenate(xs), np.concatenate(ys)
        if len(x) == 0:
            raise RuntimeError("ORCA demonstrations produced no successful flight to learn from")
        self.model.value.standardise.fit(x)
        self.model.sinr.standardise.fit(np.concatenate(sx))
        self.demos = Memory(len(x), x.shape[1])
        self.demos.add(x, y)
        self.replay.add(x, y)
        before = self.demo_loss(x, y)
        updates = max(1, self.cfg.demo_epochs * len(x) // self.cfg.batch_size)
        self.fit_value(updates, demo_fraction=1.0)
        self.demo_fit = {"pairs": len(x), "loss_before": before, "loss_after": self.demo_loss(x, y)}
        write_json(self.out / "demo_fit.json", self.demo_fit)

    def warm_start(self, path: Path) -> None:
        """Start from another model's networks (e.g. the 2-UAV ones for the multi-UAV model)."""
        source = RltcwModel.load(path, expect=self.model.layout)
        self.model.value.load_state_dict(source.value.state_dict())
        self.model.sinr.load_state_dict(source.sinr.state_dict())
        self.demo_fit = {"warm_start": str(path)}
        write_json(self.out / "demo_fit.json", self.demo_fit)

    def demo_loss(self, x: np.ndarray, y: np.ndarray) -> float:
        with torch.no_grad():
            return float(nn.functional.mse_loss(self.model.value(torch.from_numpy(x)), torch.from_numpy(y)))

    def validate(self) -> dict:
        world = self.source.validation_world()
        policy = self.policy(0.0)
        policy.reset(world.scenario, *world.outcome.shape)
        while not world.done:
            world.step(policy.act(world.observe()))
        return summary(world.outcome, world.end_time, getattr(world, "straight_time", None))

    def run(self, progress: bool = True, resume: bool = True) -> RltcwModel:
        """Train to ``cfg.episodes`` (resuming from the checkpoint if one exists)."""
        resumed = resume and self.load_checkpoint()
        log_path = self.out / "train_log.csv"
        started = time.perf_counter() - self.elapsed
        if not resumed:
            self.best_path.unlink(missing_ok=True)
            if self.cfg.init_model:
                self.warm_start(Path(self.cfg.init_model))
            else:
                self.initialise()
            with log_path.open("w", newline="") as f:
                csv.writer(f).writerow(self.LOG_FIELDS)
            val = self.validate()
            self.keep_if_best(val)
            self.log(self._row(-1, float("nan"), float("nan"), float("nan"), float("nan"), float("nan"),
                               {}, val, started))
        bar = tqdm(total=self.cfg.episodes, initial=self.episode, unit="episode", disable=not progress,
                   desc=f"train {self.cfg.variant}")
        while self.episode < self.cfg.episodes:
            eps = self.cfg.epsilon(self.episode)
            policy = self.policy(eps)
            world = self.source.training_world(self.episode)
            policy.reset(world.scenario, *world.outcome.shape)
            roll = fly(world, policy, td_lambda=self.cfg.td_lambda)
            accuracy = self.sinr_accuracy(roll.sinr_x, roll.sinr_level)
            self.replay.add(roll.state_x, roll.target)
            self.sinr_memory.add(roll.sinr_x, roll.sinr_level)
            value_loss = self.fit_value(self.cfg.value_updates)
            sinr_loss = self.fit_sinr(self.cfg.sinr_updates)
            self.episode += 1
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
        self.model.value.load_state_dict(best["value"])  # the SINR network keeps all its data
        self.model.training = {"config": self.cfg.as_dict(), "episodes": self.episode,
                               "wall_time_s": round(self.elapsed, 1), "selected_episode": best["episode"],
                               "selected_validation": best["validation"]}
        return self.model

    @property
    def best_path(self) -> Path:
        return self.out / "best.pt"

    def keep_if_best(self, val: dict) -> None:
        """Model selection on the validation cases (never the test ones): keep the best SR so far."""
        score = (val["sr"], -val["cr"] - val["dr"])
        if self.best_path.is_file():
            best = torch.load(self.best_path, map_location="cpu", weights_only=False)
            if tuple(best["score"]) >= score:
                return
        torch.save({"episode": self.episode, "score": score, "validation": val,
                    "value": self.model.value.state_dict(), "sinr": self.model.sinr.state_dict()},
                   self.best_path)

    def _row(self, episode, eps, value_loss, mean_value, accuracy, sinr_loss, train, val, started) -> dict:
        return {"episode": episode, "epsilon": eps, "value_loss": value_loss, "mean_value": mean_value,
                "sinr_accuracy": accuracy, "sinr_loss": sinr_loss, "replay_size": self.replay.size,
                "sinr_memory": self.sinr_memory.size, "train_sr": train.get("sr", ""),
                "train_cr": train.get("cr", ""), "train_dr": train.get("dr", ""),
                "val_sr": val.get("sr", ""), "val_cr": val.get("cr", ""), "val_dr": val.get("dr", ""),
                "val_amt": val.get("amt", ""), "wall_s": round(time.perf_counter() - started, 2)}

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
            "connectivity_window_s": scenario.timing.connectivity_window_s,
            "sinr_threshold_db": scenario.radio.sinr_threshold_db,
            "altitude_m": scenario.uav.altitude_m, "observed_neighbours": scenario.uav.observed_neighbours,
            "observed_gbs": scenario.radio.observed_gbs}


def write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=2) + "\n")
