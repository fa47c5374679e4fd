#!/usr/bin/env python3
"""Write docs/results.md from the JSON files of scripts/reproduce_paper.sh and the training logs.

Every number in the tables comes from a file a real run wrote; the paper's numbers are quoted
beside them. Hand-written analysis lives in docs/results_notes.md and is included verbatim.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

from matplotlib.figure import Figure

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "src/uav_nav_policy/uav_nav_policy/models"

PAPER_T2 = {  # Table II, rates in %: (SR, CR, DR)
    ("rltcw-aw", "paper"): (94.8, 2.8, 0), ("rltcw-aw", "de1"): (95, 5, 0),
    ("rltcw-aw", "de2"): (87.6, 6.2, 0.6), ("rltcw-aw", "de3"): (92.2, 6.8, 0),
    ("rltcw-sp", "paper"): (94.02, 4, 0.06), ("rltcw-sp", "de1"): (93.4, 5.8, 0.07),
    ("rltcw-sp", "de2"): (86.1, 7.4, 0.7), ("rltcw-sp", "de3"): (91.8, 6.2, 0.1),
    ("rltcw", "paper"): (70.4, 3.4, 23.4), ("rltcw", "de1"): (77.95, 3.3, 18.2),
    ("rltcw", "de2"): (59.3, 4.8, 28.4), ("rltcw", "de3"): (70.6, 4.2, 22.9),
}
PAPER_T3 = {2: (93.02, 4, 0.06, 0.712), 5: (91.12, 6.32, 0.8, 1.001), 8: (90.075, 7.25, 0.25, 1.28)}
PAPER_T1 = {0: 2.45, 100: 1.723, 200: 0.972, 300: 0.8707, 400: 0.8007, 500: 0.772, 600: 0.766, 700: 0.712}
PAPER_AMT = {"cadrl": 0.578, "single": 0.354}


def load(results: Path, name: str) -> dict | None:
    path = results / f"{name}.json"
    return json.loads(path.read_text()) if path.is_file() else None


def pct(x: float | None) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.1f}"


def sec(x: float | None) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.2f}"


def table2(results: Path) -> list[str]:
    lines = ["| variant | environment | SR ours | SR paper | CR ours | CR paper | DR ours | DR paper "
             "| stuck ours | SR `slv-sp` | SR `oracle` |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (policy, scenario), (sr, cr, dr) in PAPER_T2.items():
        r = load(results, f"t2_{policy}_{scenario}") or {}
        slv = load(results, f"t2_slv-sp_{scenario}") or {}
        oracle = load(results, f"t2_oracle_{scenario}") or {}
        lines.append(f"| {policy} | {scenario} | {pct(r.get('success_rate'))} | {sr} | "
                     f"{pct(r.get('collision_rate'))} | {cr} | {pct(r.get('disconnection_rate'))} | {dr} | "
                     f"{pct(r.get('stuck_rate'))} | {pct(slv.get('success_rate'))} | "
                     f"{pct(oracle.get('success_rate'))} |")
    return lines


def table3(results: Path) -> list[str]:
    lines = ["| UAVs | SR ours | SR paper | CR ours | CR paper | DR ours | DR paper | AMT ours (s) | AMT paper (s) "
             "| SR `slv-sp` | SR `oracle` |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for agents, (sr, cr, dr, amt) in PAPER_T3.items():
        r = load(results, f"t3_rltcw-sp_{agents}") or {}
        slv = load(results, f"t3_slv-sp_{agents}") or {}
        oracle = load(results, f"t3_oracle_{agents}") or {}
        lines.append(f"| {agents} | {pct(r.get('success_rate'))} | {sr} | {pct(r.get('collision_rate'))} | {cr} | "
                     f"{pct(r.get('disconnection_rate'))} | {dr} | {sec(r.get('amt_s'))} | {amt} | "
                     f"{pct(slv.get('success_rate'))} | {pct(oracle.get('success_rate'))} |")
    return lines


def other_rows(results: Path) -> list[str]:
    rows = [("amt_cadrl_2", "cadrl, 2 UAVs, connectivity not enforced", PAPER_AMT["cadrl"]),
            ("amt_slv-cadrl_2", "slv-cadrl (no learned value), 2 UAVs, connectivity not enforced", None),
            ("amt_rltcw-sp_1", "rltcw-sp, one UAV alone", PAPER_AMT["single"]),
            ("t3_rltcw-sp_2", "rltcw-sp, 2 UAVs", PAPER_T3[2][3]),
            ("base_orca_2", "orca (RVO2), 2 UAVs", None),
            ("base_orca_2_noconn", "orca (RVO2), 2 UAVs, connectivity not enforced", None),
            ("base_straight_2", "straight, 2 UAVs", None),
            ("set_rltcw-sp_h100", "rltcw-sp on h100 (H_V = 100 m), 2 UAVs", None),
            ("set_oracle_h100", "oracle (privileged) on h100, 2 UAVs", None),
            ("set_rltcw-sp_tilt15", "rltcw-sp on tilt15 (tilt 15°, 3 dB 35°), 2 UAVs", None),
            ("set_oracle_tilt15", "oracle (privileged) on tilt15, 2 UAVs", None),
            ("set_rltcw-sp_obstacles", "rltcw-sp on obstacles, one UAV", None),
            ("set_oracle_obstacles", "oracle (privileged) on obstacles, one UAV", None),
            ("swap_rltcw-sp_de", "rltcw-sp on de2, swap cases, 2 UAVs", None),
            ("circle_rltcw-sp_8", "rltcw-sp, 8 UAVs on circle cases", None),
            ("lag_rltcw-sp_2", "rltcw-sp on autopilot (velocity lag τ = 0.3 s), 2 UAVs", None),
            ("lag_rltcw-sp_5", "rltcw-sp on autopilot (velocity lag τ = 0.3 s), 5 UAVs", None)]
    lines = ["| run | SR | CR | DR | stuck | AMT (s) | AMT paper (s) | min separation (m) |",
             "|---|---|---|---|---|---|---|---|"]
    for name, label, paper in rows:
        r = load(results, name) or {}
        lines.append(f"| {label} | {pct(r.get('success_rate'))} | {pct(r.get('collision_rate'))} | "
                     f"{pct(r.get('disconnection_rate'))} | {pct(r.get('stuck_rate'))} | {sec(r.get('amt_s'))} | "
                     f"{'—' if paper is None else paper} | {sec(r.get('min_separation_m'))} |")
    return lines


GENERALISATION_ROWS = [  # (row, label, paper's SR in % where it has one)
    ("de1", "de1 (shipped, never trained on)", PAPER_T2[("rltcw-sp", "de1")][0]),
    ("de2", "de2 (shipped, never trained on)", PAPER_T2[("rltcw-sp", "de2")][0]),
    ("de3", "de3 (shipped, never trained on)", PAPER_T2[("rltcw-sp", "de3")][0]),
    ("layout", "a family layout not in the repo (seed 2,000,101)", None),
    ("outages", "a jittered grid with 3 GBSs off, not in the repo (seed 2,000,102)", None),
    ("cells", "imported from the example cell list (`uav-scenario from-cells`)", None),
    ("h100", "h100 (UAVs at 100 m, T_s -4 dB)", None),
    ("tilt15", "tilt15 (tilt 15°, 3 dB beam 35°)", None),
    ("radio", "a family radio not in the repo (seed 2,000,103)", None),
    ("autopilot", "autopilot (velocity lag τ = 0.3 s)", None),
    ("autopilot5", "autopilot, 5 UAVs", None),
    ("city", "a 2000 x 1500 m city with 108 GBSs, 64 UAVs, not in the repo (seed 2,000,104)", None),
]


def picked_decision(adapted_dir: Path) -> str:
    """How the model ``uav-adapt --scenario`` wrote to ``adapted_dir`` decides (its numpy form's
    ``decision``), in the model card's words; a dash where there is none."""
    from uav_nav_policy.networks.inference import FrozenModel
    from uav_harness.model_card import decision_name

    frozen = adapted_dir / "model.npz"
    if not frozen.is_file():
        return "—"
    decision = FrozenModel.load(frozen).decision
    return decision_name(decision) if "planner" in decision else "—"


def generalisation_table(results: Path, adapted: Path) -> list[str]:
    """The generalisation rows; ``adapted`` holds each row's ``adapt_ROW`` model directory."""
    lines = ["| deployment | UAVs | cases | SR out of the box | stuck | CR | SR after `uav-adapt --scenario` "
             "| decision it picked | SR after `uav-adapt --bags` (8 flights) | SR `oracle` | SR paper |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for row, label, paper in GENERALISATION_ROWS:
        sp = load(results, f"gen_{row}_rltcw-sp")
        if sp is None:
            continue
        adapt = load(results, f"gen_{row}_adapt") or {}
        bags = load(results, f"gen_{row}_bags") or {}
        oracle = load(results, f"gen_{row}_oracle") or {}
        picked = picked_decision(adapted / f"adapt_{row}") if adapt else "—"
        lines.append(f"| {label} | {sp['agents']} | {sp['episodes']} | {pct(sp['success_rate'])} | "
                     f"{pct(sp['stuck_rate'])} | {pct(sp['collision_rate'])} | "
                     f"{pct(adapt.get('success_rate'))} | {picked} | {pct(bags.get('success_rate'))} | "
                     f"{pct(oracle.get('success_rate'))} | {'—' if paper is None else paper} |")
    return lines


def training_section(log: Path, image: Path) -> list[str]:
    if not log.is_file():
        return [f"(no training log at `{log.relative_to(ROOT)}`)"]
    rows = [r for r in csv.DictReader(log.open()) if int(r["episode"]) >= 1]
    ep = [int(r["episode"]) for r in rows]
    fig = Figure(figsize=(10, 3.2), dpi=90)
    ax1, ax2, ax3 = (fig.add_subplot(1, 3, k) for k in (1, 2, 3))
    ax1.plot(ep, [float(r["mean_value"]) for r in rows])
    ax1.set(xlabel="episode", ylabel="mean V(s_0)", title="value (Fig. 4a)")
    ax2.plot(ep, [float(r["sinr_accuracy"]) for r in rows])
    ax2.set(xlabel="episode", ylabel="accuracy on new measurements", title="SINR levels (Fig. 4b)")
    val = [r for r in rows if r["val_sr"]]
    ax3.plot([int(r["episode"]) for r in val], [float(r["val_sr"]) for r in val], label="SR")
    ax3.plot([int(r["episode"]) for r in val], [float(r["val_dr"]) for r in val], label="DR")
    ax3.set(xlabel="episode", title="validation")
    ax3.legend()
    fig.tight_layout()
    fig.savefig(image)
    lines = [f"![training curves]({image.relative_to(ROOT / 'docs')})", "",
             "| episode | validation AMT ours (s) | validation SR ours | AMT paper (s, Table I) |",
             "|---|---|---|---|"]
    for r in val:
        e = int(r["episode"])
        lines.append(f"| {e} | {sec(float(r['val_amt'])) if r['val_amt'] else '—'} | {pct(float(r['val_sr']))} | "
                     f"{PAPER_T1.get(e, '—')} |")
    return lines


# The block scripts/dense_fleets.py writes (its runs are not cells of reproduce_paper.sh) is kept;
# its markers are dense_fleets.py's own (this folder is on the import path of a script run here).
from dense_fleets import BEGIN as DENSE_BEGIN, END as DENSE_END  # noqa: E402


def dense_fleets_block(previous: Path) -> list[str]:
    """The dense-fleet block of the results file being replaced, or a line saying how to make it."""
    text = previous.read_text() if previous.is_file() else ""
    if DENSE_BEGIN in text and DENSE_END in text:
        start, end = text.index(DENSE_BEGIN), text.index(DENSE_END) + len(DENSE_END)
        return text[start:end].splitlines()
    return [DENSE_BEGIN, "", "Not measured yet: `python scripts/dense_fleets.py`.", "", DENSE_END]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--results", type=Path, default=ROOT / "out/results")
    p.add_argument("--generalisation", type=Path, default=ROOT / "out/generalisation",
                   help="where scripts/generalisation.sh wrote its adapted models")
    p.add_argument("--episodes", type=int, default=500)
    p.add_argument("--command", default="bash scripts/reproduce_paper.sh")
    p.add_argument("--out", type=Path, default=ROOT / "docs/results.md")
    args = p.parse_args()
    notes = ROOT / "docs/results_notes.md"
    lines = ["# Results", "",
             f"Generated by `scripts/make_results.py` from real runs: `{args.command}` "
             f"({args.episodes} test cases per cell, case seeds from 2,000,000, disjoint from training). "
             "Rates in %. Every cell is a `uav-eval ... --json` file under `out/results/`. "
             "`slv-sp` is the same lookahead with the straight-line value and no learned value network "
             "(what learning adds is the gap to it); `oracle` is ORCA along coverage-aware routes that "
             "read the whole coverage map (privileged: the world's ceiling, not a UAV policy).", "",
             "## Table II: connectivity-aware variants in four environments (2 UAVs)", "", *table2(args.results), "",
             "## Table III: more UAVs (rltcw-sp)", "", *table3(args.results), "",
             "## AMT comparisons (Section VI-B), baselines and other settings (VI-D, VI-E)", "",
             *other_rows(args.results), "",
             "## Generalisation: deployments the navigator never trained on (`scripts/generalisation.sh`)", "",
             "The shipped `rltcw-sp` networks (trained on `paper`, their SINR memory started with "
             "surveys of `paper` and of 60 layout-family members with the paper's radio) out of the "
             "box, after `uav-adapt --scenario` (a few minutes here: the SINR network refitted on "
             "warm-up flights in the deployment, 10 episodes of Algorithm 1, then how it decides "
             "picked on validation cases: scoring its action set with the routes' gap cost at 20, 10, 6 "
             "or 3, or flying ORCA along routes over its predicted coverage with the holes drawn from "
             "P(disconnected) 0.05-0.5 on), and after `uav-adapt --bags` on 8 recorded 3-UAV lockstep "
             "flights of the out-of-the-box navigator there, flown on through disconnections (the SINR "
             "network refitted, the routes' gap cost set to the 10 chosen on validation draws), "
             "beside the privileged oracle on the same test cases. Deployments not in the repository are "
             "drawn from the deployment family (`uav-scenario sample`) with test-range seeds.", "",
             *generalisation_table(args.results, args.generalisation), "",
             "## Dense fleets (`scripts/dense_fleets.py`)", "", *dense_fleets_block(args.out), "",
             "## Training of the shipped 2-UAV model (Fig. 4, Table I)", "",
             *training_section(MODELS / "rltcw_sp_2uav.train_log.csv", ROOT / "docs/img/training_rltcw_sp_2uav.png"), ""]
    for image in sorted((ROOT / "docs/img").glob("traj_rltcw-sp_*.png")):
        lines += [f"![{image.stem}](img/{image.name})", ""]
    if notes.is_file():
        lines += [notes.read_text().strip(), ""]
    args.out.write_text("\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
