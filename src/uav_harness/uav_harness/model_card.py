"""Model cards: how a shipped model was trained and what it measured on held-out test cases."""

from __future__ import annotations

import csv
import json
import platform
from pathlib import Path

from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.training.trainer import TrainConfig
from uav_nav_policy.networks.nets import RltcwModel
from uav_nav_policy.policies.registry import make_policy, straight_value_name
from uav_sim_world.cases import SPLITS, CaseGenerator
from uav_harness.evaluate import run_policy

PROG_HINT = "uav-eval --scenario FILE --policy rltcw-sp --model MODEL"
"""How a card with no test table says its model is measured."""


def decision_name(decision: dict) -> str:
    """A decision of ``uav-adapt``'s ``DECISIONS`` in a few words, for the log and the model card."""
    if decision["planner"] == "routes":
        return f"routes (gaps from P {decision['route_gap_probability']:g})"
    return f"lookahead (gap cost {decision['route_gap_cost']:g})"


def evaluate_model(model_path: Path, variant: str, scenario_name: str, agents: int, episodes: int,
                   seed: int = SPLITS["test"][0], connectivity: bool = True,
                   learned_value: bool = True) -> dict:
    """Metrics of a model file on ``episodes`` test cases (the uav-eval measurement: the policy as
    the registry builds it, ORCA shield on); ``learned_value=False`` flies the same networks with
    the straight-line value (``slv-*``)."""
    scenario = load_scenario(scenario_name)
    cases = CaseGenerator(scenario).make_many("random", agents, seed, episodes)
    name = variant if learned_value else straight_value_name(variant)
    policy = make_policy(name, model=model_path, agents=agents)
    result = run_policy(scenario, policy, cases, disconnection_ends_flight=connectivity)
    return {"scenario": scenario_name, "agents": agents, "episodes": episodes, "seed": seed,
            "variant": name, **result.metrics.as_dict()}


def evaluate_and_write_card(model_path: Path, cfg: TrainConfig, episodes: int, log: Path) -> Path:
    """Evaluate the model on ``episodes`` cases of the test split (none: 0) and write
    ``<model>.md`` beside it."""
    model = RltcwModel.load(model_path)
    rows = [evaluate_model(model_path, cfg.variant, cfg.scenario, cfg.agents, episodes,
                           connectivity=cfg.variant != "cadrl", learned_value=learned)
            for learned in (True, False)] if episodes else []
    history = list(csv.DictReader(log.open())) if log.is_file() else []
    validations = [r for r in history if r.get("val_sr")]
    card = model_path.with_suffix(".md")
    training = model.training
    lines = [
        f"# Model card: `{model_path.name}`",
        "",
        f"RLTCW networks (variant `{cfg.variant}`) for {cfg.agents} UAV(s), trained by this project's "
        "own `uav-train` (Algorithm 1 of the paper) on the batched world. The value network learns "
        "a non-positive correction to the straight-line value (`uav_nav_policy/policies/value.py`); the "
        "second row of the table flies the same SINR network with the straight-line value alone, "
        "so the gain from learning is the difference.",
        "",
        "## How it was made",
        "",
        f"- command: `{training.get('command', 'uav-train --config ...')}`",
        f"- seed: {cfg.seed}; training scenario: `{cfg.scenario}`; deployment family: "
        f"`{cfg.deployment_family}`" + (f"; warm start: `{cfg.init_model}`" if cfg.init_model else "")
        + ("; SINR network refitted on the warm-up flights" if cfg.refit_sinr else ""),
        f"- episodes: {training.get('episodes')} x {cfg.cases_per_episode} cases; "
        f"wall time on this machine: {training.get('wall_time_s')} s "
        f"({platform.processor() or platform.machine()}, torch threads {cfg.torch_threads})",
        f"- value network {list(model.value_net.hidden)}, SINR network {list(model.sinr_net.hidden)}, "
        f"Adam lr {cfg.learning_rate}, batch {cfg.batch_size}, L2 {cfg.weight_decay}, "
        f"epsilon {cfg.epsilon_start} -> {cfg.epsilon_end} over {cfg.epsilon_decay_episodes} episodes, "
        f"replay {cfg.replay_capacity}, gamma {cfg.reward.gamma_per_s}/s, TD(lambda {cfg.td_lambda}), "
        f"{cfg.value_updates} value updates per episode, target network every "
        f"{cfg.target_update_every} episode(s)",
        f"- feature layout: {json.dumps(model.layout.as_dict())}",
        f"- scenario assumptions: {json.dumps(model.assumptions)}",
        "",
    ]
    sweep = training.get("decision_validation")
    if sweep:
        lines.append(f"- decision {decision_name(model.decision)}, picked on the validation cases (SR "
                     + ", ".join(f"{decision_name(r['decision'])}: {r['sr']:.3f}" for r in sweep)
                     + "; `uav-adapt`)")
    lines += ["", "## Measured on held-out test cases", ""]
    if not rows:
        lines.append(f"Not measured: `{PROG_HINT}` measures it.")
    else:
        lines += ["| policy | scenario | UAVs | episodes | seed | SR | CR | DR | stuck | AMT (s) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| `{r['variant']}` | {r['scenario']} | {r['agents']} | {r['episodes']} | {r['seed']} | "
                     f"{r['success_rate']:.3f} | {r['collision_rate']:.3f} | {r['disconnection_rate']:.3f} | "
                     f"{r['stuck_rate']:.3f} | {r['amt_s']:.2f} |")
    if cfg.variant == "cadrl":
        lines += ["", "Connectivity is ignored by this variant: flights are measured with disconnection "
                      "not ending them (the paper's CADRL comparison)."]
    selected = training.get("selected_validation")
    if selected is not None:
        lines += ["", f"Model selection: the value network of episode {training.get('selected_episode')} "
                      f"(0 = the straight-line value, before any value update), the best of {len(validations)} validation rounds on "
                      f"{cfg.validation_cases} validation cases (SR {selected['sr']:.3f}, CR {selected['cr']:.3f}, "
                      f"DR {selected['dr']:.3f}), with the SINR network trained through the last episode; "
                      f"the training log is `{model_path.stem}.train_log.csv`."]
    lines += ["", "More results, each beside the paper's number: `docs/results.md` "
                  "(made by `scripts/reproduce_paper.sh`)."]
    card.write_text("\n".join(lines) + "\n")
    card.with_suffix(".json").write_text(json.dumps(rows, indent=2) + "\n")
    return card
