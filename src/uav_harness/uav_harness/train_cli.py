"""``uav-train --config FILE``: train RLTCW networks (Algorithm 1) on the batched world.

The learning algorithm lives in ``uav_nav_policy.training.trainer`` and never imports the simulator;
this module only hands it worlds: warm-up and training episodes (optionally in deployments drawn
from the family of ``uav_cellular_model.deployments``) and the fixed validation set, all from the training and validation seed ranges. After training it saves the model and, with ``--evaluate``, measures it on test cases and
writes a model card.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Callable, Iterator

import numpy as np
import yaml

from uav_msgs_py.heap import keep_freed_memory
from uav_msgs_py.scenario import Scenario, ScenarioError, load_scenario, scenario_from_mapping
from uav_cellular_model.deployments import sample_deployment
from uav_nav_policy.networks.nets import RltcwModel
from uav_nav_policy.policies.rltcw import layout_for
from uav_nav_policy.training.trainer import TrainConfig, Trainer
from uav_sim_world.cases import SPLITS, Case, CaseError, CaseGenerator
from uav_sim_world.survey import Survey, survey
from uav_sim_world.world import BatchedWorld

TRAIN_FIRST_EPISODE_SEED = 100_000
"""Training episodes draw case seeds from here on (the warm-up flights use the seeds below)."""
WARMUP_BATCH = 100
SURVEY_FIRST_SEED = 900_000
"""Surveys (and the family members they survey) draw their seeds from here on (train range)."""
FAMILY_REDRAWS = 20
FAMILY_SEED_STRIDE = 7_919
"""A redrawn deployment's seed steps by this prime (still in the train range)."""


class SimEpisodeSource:
    """Worlds for the trainer, built from one scenario and the training config."""

    def __init__(self, scenario: Scenario, cfg: TrainConfig):
        self.scenario = scenario
        self.cfg = cfg
        self.generator = CaseGenerator(scenario)
        self._validation = self.generator.make_many(
            "random", cfg.agents, SPLITS["validation"][0] + 1000 * cfg.seed, cfg.validation_cases)

    def _kinds(self, rng: np.random.Generator, count: int) -> list[str]:
        if self.cfg.agents % 2:
            return ["random"] * count
        return ["swap" if u < 0.2 else "random" for u in rng.random(count)]

    def warmup_worlds(self) -> Iterator[BatchedWorld]:
        """Worlds of ``warmup_cases`` random cases, 100 a world, from the train seeds."""
        first = SPLITS["train"][0] + self.cfg.seed * 10_000
        for start in range(0, self.cfg.warmup_cases, WARMUP_BATCH):
            count = min(WARMUP_BATCH, self.cfg.warmup_cases - start)

            def draw(generator: CaseGenerator, seed: int = first + start, count: int = count):
                return generator.make_many("random", self.cfg.agents, seed, count)

            scenario, cases = self.deployment(first + start, draw)
            # a refit's flights go on through a disconnection: they measure the holes they find
            ends = self.cfg.variant != "cadrl" and not self.cfg.refit_sinr
            yield BatchedWorld(scenario, cases, disconnection_ends_flight=ends)

    def surveys(self) -> Iterator[Survey]:
        """Survey measurements of the scenario (``sinr_survey_points``) and of
        ``sinr_survey_members`` layout-family members sharing as many points, from train seeds."""
        points, members = self.cfg.sinr_survey_points, self.cfg.sinr_survey_members
        if points == 0:
            return
        first = SURVEY_FIRST_SEED + self.cfg.seed * 1000
        yield survey(self.scenario, points, first)
        for k in range(members):
            document = sample_deployment(self.scenario.source, first + 1 + k)
            member = scenario_from_mapping(document, f"{self.scenario.name} family member {first + 1 + k}")
            yield survey(member, max(1, points // members), first + 1 + k)

    def training_world(self, episode: int) -> BatchedWorld:
        n = self.cfg.cases_per_episode
        first = TRAIN_FIRST_EPISODE_SEED + (self.cfg.seed * 5000 + episode) * n
        if first + n > SPLITS["train"][1]:
            raise ValueError("training ran out of seeds in the train range")
        kinds = self._kinds(np.random.default_rng((self.cfg.seed, episode, 17)), n)
        scenario, cases = self.deployment(
            first, lambda generator: [generator.make(kind, self.cfg.agents, first + i)
                                      for i, kind in enumerate(kinds)])
        return BatchedWorld(scenario, cases,
                            disconnection_ends_flight=self.cfg.variant != "cadrl")

    def deployment(self, seed: int, draw: Callable[[CaseGenerator], list[Case]]
                   ) -> tuple[Scenario, list[Case]]:
        """The scenario an episode flies (the training one, or a family member drawn from
        ``seed``) and the cases ``draw`` makes in it."""
        if self.cfg.deployment_family == "none":
            return self.scenario, draw(self.generator)
        return family_cases(self.scenario, self.cfg, seed, draw)

    def validation_world(self) -> BatchedWorld:
        return BatchedWorld(self.scenario, self._validation,
                            disconnection_ends_flight=self.cfg.variant != "cadrl")


def family_cases(base: Scenario, cfg: TrainConfig, seed: int,
                 draw: Callable[[CaseGenerator], list[Case]]) -> tuple[Scenario, list[Case]]:
    """A deployment of the family ``cfg.deployment_family`` drawn from ``seed`` (a training seed)
    and the cases ``draw`` makes in it; a deployment in which they cannot all be placed is
    redrawn from the next seed."""
    for attempt in range(FAMILY_REDRAWS):
        document = sample_deployment(base.source, seed + attempt * FAMILY_SEED_STRIDE,
                                     radio=cfg.deployment_family == "full")
        scenario = scenario_from_mapping(document, f"{base.name} family member {seed}")
        try:
            return scenario, draw(CaseGenerator(scenario))
        except CaseError:
            continue
    raise CaseError(f"no flyable deployment in {FAMILY_REDRAWS} draws from seed {seed}")


def load_config(path: Path) -> TrainConfig:
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"{path}: cannot read config ({exc})") from exc
    if not isinstance(data, dict):
        raise ValueError(f"{path}: top level must be a mapping")
    return TrainConfig.from_dict(data, source=str(path))


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="uav-train", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", type=Path, required=True, help="training config YAML")
    p.add_argument("--out", type=Path, help="run directory (default: runs/<config stem>)")
    p.add_argument("--model", type=Path, help="where to write the trained model (default: <out>/model.pt)")
    p.add_argument("--episodes", type=int, help="override the config's episode count")
    p.add_argument("--fresh", action="store_true", help="ignore an existing checkpoint")
    p.add_argument("--evaluate", type=int, default=0, metavar="N",
                   help="after training, evaluate on N test cases and write a model card")
    p.add_argument("--no-progress", action="store_true")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if (args.episodes is not None and args.episodes < 0) or args.evaluate < 0:
        print("uav-train: error: --episodes and --evaluate must be >= 0", file=sys.stderr)
        return 2
    keep_freed_memory()
    try:
        cfg = load_config(args.config)
        if args.episodes is not None:
            cfg = dataclasses.replace(cfg, episodes=args.episodes)
        scenario = load_scenario(cfg.scenario)
        source = SimEpisodeSource(scenario, cfg)
        if cfg.init_model:  # a missing, corrupt or mismatched warm start fails here, in one line
            RltcwModel.load(cfg.init_model, expect=layout_for(scenario, cfg.variant))
    except (ValueError, ScenarioError, CaseError, TypeError) as exc:
        print(f"uav-train: error: {exc}", file=sys.stderr)
        return 2
    out = args.out or Path("runs") / args.config.stem
    trainer = Trainer(cfg, source, out)
    started = time.perf_counter()
    model = trainer.run(progress=not args.no_progress, resume=not args.fresh)
    model.training["command"] = "uav-train " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:]))
    model_path = model.save(args.model or out / "model.pt")
    print(f"uav-train: {trainer.episode} episodes in {trainer.elapsed:.0f} s "
          f"(this call {time.perf_counter() - started:.0f} s); model written to {model_path}")
    if args.evaluate:
        from uav_harness.model_card import evaluate_and_write_card

        card = evaluate_and_write_card(model_path, cfg, args.evaluate, log=out / "train_log.csv")
        print(f"uav-train: model card written to {card}")
    (out / "config.json").write_text(json.dumps(cfg.as_dict(), indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
