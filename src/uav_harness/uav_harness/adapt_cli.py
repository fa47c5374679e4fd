"""``uav-adapt``: fit a shipped (or given) navigator to one deployment.

    uav-adapt --scenario FILE --out DIR [--model M] [--agents J] [--episodes N] [--evaluate N]
    uav-adapt --bags BAG [BAG ...] --out DIR [--model M] [--agents J] [--scenario FILE]

``--scenario``: warm-start from the model, fly the warm-up cases in the deployment (on through
disconnections, so they measure its holes), optionally survey it (``--survey-points``
measurements spread over its area), refit the SINR network on what they measured, then
fine-tune the value network for N episodes of Algorithm 1 there (the trainer's own loop,
validation cases and model selection, which here keeps the selected round's SINR network too),
and last pick how the adapted navigator decides (``DECISIONS``) on the same validation cases: the
price its routes put on a predicted coverage gap (where the deployment's coverage is islands,
the detours a gap-averse route takes run out of time), and whether it scores its action set
(``planner: lookahead``) or flies ORCA along routes over coverage it draws with wider holes
(``planner: routes``; where a ring of fringe coverage fails one check in three, that wins).
``--bags``: refit only the SINR network on the SINR
measured along recorded flights (the recorder's bags, from the simulator or a real vehicle
through the MAVLink backend), as the paper learns it; the value network is kept, and the
routes price a predicted gap at ``BAG_ROUTE_GAP_COST``. Both write
``DIR/model.pt`` and its model card ``DIR/model.md``; ``--evaluate N`` (with a scenario) also
measures the result on N test cases for the card.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shlex
import sys
import time
from pathlib import Path

import numpy as np

from uav_msgs_py.cli import fail, parse_args
from uav_msgs_py.heap import keep_freed_memory
from uav_msgs_py.scenario import ScenarioError, load_scenario
from uav_nav_policy.networks.nets import ModelFileError, RltcwModel
from uav_nav_policy.policies.registry import shipped_model
from uav_nav_policy.policies.rltcw import RltcwPolicy, layout_for
from uav_nav_policy.policies.routing import GAP_COST
from uav_nav_policy.training.trainer import TrainConfig, Trainer, selection_score
from uav_sim_world.cases import CaseError
from uav_harness.model_card import decision_name, evaluate_and_write_card
from uav_harness.train_cli import SimEpisodeSource

PROG = "uav-adapt"
ADAPT_EPISODES = 10
ADAPT_VALIDATION_CASES = 100
BAG_EPOCHS = 40
ROUTE_GAP_COSTS = (20.0, 10.0, 6.0, 3.0)
"""Prices a metre of predicted gap may take in an adapted model's routes (``routing``): the
shipped 20 first, so it is kept unless a lower price flies the validation cases better."""
ROUTE_PLANNER_GAP_PROBABILITIES = (0.5, 0.3, 0.2, 0.15, 0.1, 0.05)
"""Where ``planner: routes`` may start its predicted gaps (P(disconnected) from this on); it
prices a gap metre at the oracle's ``routing.GAP_COST``."""
DECISIONS = ([{"planner": "lookahead", "route_gap_cost": cost} for cost in ROUTE_GAP_COSTS]
             + [{"planner": "routes", "route_gap_cost": GAP_COST, "route_gap_probability": p}
                for p in ROUTE_PLANNER_GAP_PROBABILITIES])
"""The decisions ``uav-adapt --scenario`` flies its validation cases with, the shipped one first
(so it is kept unless another flies them better)."""
BAG_ROUTE_GAP_COST = 10.0
"""The price a model refitted on bags puts on a predicted gap: with no simulator to sweep
``ROUTE_GAP_COSTS`` on, the one that flew the validation draws best (each draw refitted on 8
bags; best or within 0.025 of the best on every draw: the table in docs/results_notes.md)."""


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    src = p.add_mutually_exclusive_group(required=False)
    src.add_argument("--bags", type=Path, nargs="+", metavar="BAG",
                     help="recorded flights whose measured SINR the SINR network is refitted on")
    p.add_argument("--scenario", metavar="FILE",
                   help="the deployment (a scenario file or name); required without --bags")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="where model.pt and its card go")
    p.add_argument("--model", type=Path, help="model to adapt (default: the shipped rltcw-sp one)")
    p.add_argument("--agents", type=int, default=2, help="fleet size (picks the shipped model; default 2)")
    p.add_argument("--episodes", type=int, default=ADAPT_EPISODES,
                   help=f"fine-tuning episodes with --scenario (default {ADAPT_EPISODES})")
    p.add_argument("--warmup-cases", type=int, default=None, metavar="N",
                   help="cases flown to measure the deployment before the refit (default: the "
                        "model's warm-up count)")
    p.add_argument("--survey-points", type=int, default=0, metavar="N",
                   help="survey measurements spread over the deployment, added to the refit "
                        "(default 0: the warm-up flights alone; 30,000 flew held-out validation cases no better)")
    p.add_argument("--validation-cases", type=int, default=ADAPT_VALIDATION_CASES, metavar="N",
                   help=f"validation cases for model selection (default {ADAPT_VALIDATION_CASES})")
    p.add_argument("--evaluate", type=int, default=0, metavar="N",
                   help="measure the adapted model on N test cases of the scenario")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return p


def adapt_config(base: RltcwModel, base_path: Path, scenario: str, args: argparse.Namespace) -> TrainConfig:
    """The base model's own training config, pointed at the deployment and warm-started from it."""
    known = {f.name for f in dataclasses.fields(TrainConfig)}
    saved = {k: v for k, v in (base.training.get("config") or {}).items() if k in known}
    cfg = TrainConfig.from_dict(saved, source=str(base_path))
    return dataclasses.replace(
        cfg, scenario=scenario, init_model=str(base_path), refit_sinr=True, deployment_family="none",
        agents=args.agents, episodes=args.episodes, seed=args.seed,
        sinr_survey_points=args.survey_points, sinr_survey_members=0,
        validation_cases=args.validation_cases,
        warmup_cases=cfg.warmup_cases if args.warmup_cases is None else args.warmup_cases)


def adapt_to_scenario(args: argparse.Namespace, base_path: Path) -> int:
    try:
        base = RltcwModel.load(base_path)
        cfg = adapt_config(base, base_path, args.scenario, args)
        scenario = load_scenario(cfg.scenario)
        RltcwModel.load(base_path, expect=layout_for(scenario, cfg.variant))
        source = SimEpisodeSource(scenario, cfg)
    except (ValueError, ScenarioError, CaseError, ModelFileError, TypeError) as exc:
        return fail(PROG, str(exc))
    started = time.perf_counter()
    trainer = Trainer(cfg, source, args.out)
    model = trainer.run(progress=not args.no_progress, resume=False, selected_sinr=True)
    decision, sweep = choose_decision(trainer)
    model.decision = {**model.decision, **decision}
    model.training["command"] = f"{PROG} " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    model.training["adapted_from"] = str(base_path)
    model.training["refit"] = trainer.warmup
    model.training["decision_validation"] = sweep
    path = model.save(args.out / "model.pt")
    (args.out / "config.json").write_text(json.dumps(cfg.as_dict(), indent=2) + "\n")
    print(f"{PROG}: {cfg.episodes} episodes, SINR accuracy on the warm-up flights "
          f"{trainer.warmup['sinr_accuracy_before']:.3f} -> {trainer.warmup['sinr_accuracy_after']:.3f}, "
          f"decision {decision_name(decision)} (validation SR "
          + ", ".join(f"{decision_name(r['decision'])}: {r['sr']:.3f}" for r in sweep)
          + f"), {time.perf_counter() - started:.0f} s; model written to {path}")
    card = evaluate_and_write_card(path, cfg, args.evaluate, log=args.out / "train_log.csv")
    print(f"{PROG}: model card written to {card}")
    return 0


def choose_decision(trainer: Trainer) -> tuple[dict, list[dict]]:
    """The decision of ``DECISIONS`` the trained model flies best (``selection_score``) on the
    deployment's validation cases, as a node flies it (ORCA shield on), and every decision's
    validation results."""
    sweep = [{"decision": decision,
              **trainer.validate(RltcwPolicy(trainer.model, trainer.cfg.variant, shield=True, **decision))}
             for decision in DECISIONS]
    best = max(sweep, key=selection_score)   # the first of equals: the shipped decision
    return best["decision"], sweep


def adapt_to_bags(args: argparse.Namespace, base_path: Path) -> int:
    from uav_flight_data.flight import BagError, read_flight
    from uav_nav_policy.training.sinr_pairs import measured_pairs
    from uav_nav_policy.training.sinr_refit import refit_sinr_network

    try:
        model = RltcwModel.load(base_path)
        flights = [read_flight(bag) for bag in args.bags]
        relevel(model, flights)
    except (ModelFileError, BagError, ValueError) as exc:
        return fail(PROG, str(exc))
    xs, ys = [], []
    for bag, flight in zip(args.bags, flights):
        if len(flight.gbs) < model.layout.gbs:
            return fail(PROG, f"{bag}: the bag holds {len(flight.gbs)} GBS positions (/gbs); the model "
                        f"observes {model.layout.gbs}")
        for track in flight.tracks.values():
            keep = np.isfinite(track.sinr_db)
            if len(track.t) < 2 or not keep.any():
                continue
            at = track.sinr_t[keep]
            xy = np.stack([np.interp(at, track.t, track.xy[:, k]) for k in (0, 1)], axis=-1)
            x, y = measured_pairs(model, xy, flight.gbs, track.sinr_db[keep])
            xs.append(x)
            ys.append(y)
    if not xs:
        return fail(PROG, "the bags hold no SINR measurements with odometry (/uav<i>/sinr, /uav<i>/odom)")
    report = refit_sinr_network(model, np.concatenate(xs), np.concatenate(ys), epochs=BAG_EPOCHS,
                                seed=args.seed)
    model.decision = {**model.decision, "planner": "lookahead", "route_gap_cost": BAG_ROUTE_GAP_COST}
    model.training = {**model.training, "adapted_from": str(base_path),
                      "command": f"{PROG} " + " ".join(shlex.quote(a) for a in sys.argv[1:]),
                      "bags": [str(b) for b in args.bags], "sinr_refit": dataclasses.asdict(report)}
    path = model.save(args.out / "model.pt")
    write_bag_card(path, base_path, args, report, len(flights))
    print(f"{PROG}: {report.pairs} measurements from {len(flights)} bag(s); SINR accuracy on "
          f"{report.held_out} held-out ones {report.accuracy_before:.3f} -> {report.accuracy_after:.3f}; "
          f"route gap cost {BAG_ROUTE_GAP_COST:g}; model written to {path}")
    return 0


def relevel(model: RltcwModel, flights: list) -> None:
    """Give the model the SINR levels of the flights' threshold T_s (their SINR messages carry
    it): the deployment's connectivity requirement, not an antenna parameter. Raises ValueError
    where the flights disagree or the levels would not fit the network's outputs."""
    from uav_cellular_model.levels import SinrLevels

    thresholds = {round(t.threshold_db, 6) for f in flights for t in f.tracks.values()
                  if np.isfinite(t.threshold_db)}
    if not thresholds:
        return
    if len(thresholds) > 1:
        raise ValueError(f"the bags' SINR messages give different thresholds {sorted(thresholds)} dB")
    current = SinrLevels(tuple(model.level_edges_linear))
    levels = SinrLevels.for_threshold(thresholds.pop(), current.margin_linear)
    if levels.count != current.count:
        raise ValueError(f"threshold {levels.edges_db[0]:g} dB gives {levels.count} SINR levels; "
                         f"the model's network predicts {current.count}")
    model.level_edges_linear = levels.edges_linear


def write_bag_card(path: Path, base_path: Path, args: argparse.Namespace, report, flights: int) -> Path:
    """The card of a model whose SINR network was refitted on recorded flights."""
    card = path.with_suffix(".md")
    lines = [
        f"# Model card: `{path.name}`",
        "",
        f"`{base_path}` with its SINR-prediction network refitted on the SINR measured in "
        f"{flights} recorded flight(s); the value network is the base model's, unchanged.",
        "",
        f"- command: `{PROG} " + " ".join(shlex.quote(a) for a in sys.argv[1:]) + "`",
        f"- measurements: {report.pairs} (position, measured SINR) pairs; {report.held_out} held out",
        f"- SINR level accuracy on the held-out pairs: {report.accuracy_before:.3f} before, "
        f"{report.accuracy_after:.3f} after ({report.updates} minibatch updates, seed {args.seed})",
        f"- route gap cost: {BAG_ROUTE_GAP_COST:g} a metre of predicted gap (`BAG_ROUTE_GAP_COST`, "
        "chosen on validation draws; the base model's routes price it at its own)",
        f"- bags: {', '.join(f'`{b}`' for b in args.bags)}",
    ]
    card.write_text("\n".join(lines) + "\n")
    return card


def main(argv: list[str] | None = None) -> int:
    args = parse_args(build_parser(), argv)
    if isinstance(args, int):
        return args
    if args.bags is None and args.scenario is None:
        return fail(PROG, "give --scenario FILE or --bags BAG ...")
    if (args.agents < 1 or args.episodes < 0 or args.evaluate < 0 or args.validation_cases < 1
            or args.survey_points < 0
            or (args.warmup_cases is not None and args.warmup_cases < 1)):
        return fail(PROG, "--agents, --warmup-cases and --validation-cases must be >= 1, "
                    "--episodes, --evaluate and --survey-points >= 0")
    keep_freed_memory()
    base_path = args.model or shipped_model("rltcw-sp", args.agents)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.bags is not None:
        return adapt_to_bags(args, base_path)
    return adapt_to_scenario(args, base_path)


if __name__ == "__main__":
    sys.exit(main())
