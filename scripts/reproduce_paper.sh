#!/usr/bin/env bash
# Reproduce the paper's tables with the shipped models and regenerate docs/results.md.
#
#   bash scripts/reproduce_paper.sh [--episodes N] [--no-generalisation] [--workers N] [--ray-address ADDR]
#       (default 500 test cases per cell; --no-generalisation keeps the gen_*.json cells that
#       scripts/generalisation.sh wrote, so the two can run side by side on two cores)
#
# Every cell is one `uav-eval ... --json` run on test-range seeds (disjoint from training);
# scripts/make_results.py then writes docs/results.md from those JSON files, the training logs
# of the shipped models and the trajectory figures drawn here.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
EPISODES=500
GENERALISATION=1
WORKERS=1
RAY_ADDR=""
while [ $# -gt 0 ]; do
    case "$1" in
        --episodes) EPISODES="$2"; shift 2 ;;
        --no-generalisation) GENERALISATION=0; shift ;;
        --workers) WORKERS="$2"; shift 2 ;;
        --ray-address) RAY_ADDR="$2"; shift 2 ;;
        *) echo "usage: $0 [--episodes N] [--no-generalisation] [--workers N] [--ray-address ADDR]" >&2; exit 2 ;;
    esac
done
bash scripts/bootstrap.sh
# shellcheck disable=SC1091
source scripts/env.sh
# shellcheck disable=SC1091
source scripts/ray_cluster.sh
ray_cluster_up "$WORKERS" "$RAY_ADDR"
export MPLBACKEND=Agg
OUT="$ROOT/out/results"
IMG="$ROOT/docs/img"
mkdir -p "$OUT" "$IMG"
SEED=2000000

cell() {  # cell NAME uav-eval-args...
    local name="$1"; shift
    echo "== $name: uav-eval $*"
    uav-eval --workers "$WORKERS" --episodes "$EPISODES" --seed "$SEED" --no-progress --json "$OUT/$name.json" "$@"
}

# Deployments never trained on, and adaptation to them (issue 21).
[ "$GENERALISATION" = 1 ] && bash scripts/generalisation.sh --episodes "$EPISODES" --workers "$WORKERS"

# Table II: three variants x four environments, 2 UAVs, beside the straight-line-value baseline
# (no learned value) and the privileged oracle (the world's ceiling).
for scenario in paper de1 de2 de3; do
    for policy in rltcw-aw rltcw-sp rltcw slv-sp oracle; do
        cell "t2_${policy}_${scenario}" --policy "$policy" --scenario "$scenario" --agents 2
    done
done
# Table III: RLTCW-SP with 2, 5 and 8 UAVs, with the same two references.
for agents in 2 5 8; do
    cell "t3_rltcw-sp_${agents}" --policy rltcw-sp --scenario paper --agents "$agents" \
        --plot "$IMG/traj_rltcw-sp_${agents}uav.png" --plot-episodes 3
    for policy in slv-sp oracle; do
        cell "t3_${policy}_${agents}" --policy "$policy" --scenario paper --agents "$agents"
    done
done
# Section VI-B AMT comparisons and baselines.
cell "amt_cadrl_2" --policy cadrl --scenario paper --agents 2 --ignore-connectivity
cell "amt_slv-cadrl_2" --policy slv-cadrl --scenario paper --agents 2 --ignore-connectivity
cell "amt_rltcw-sp_1" --policy rltcw-sp --scenario paper --agents 1
for policy in orca straight; do
    cell "base_${policy}_2" --policy "$policy" --scenario paper --agents 2
done
cell "base_orca_2_noconn" --policy orca --scenario paper --agents 2 --ignore-connectivity
# Sections VI-D and VI-E: other settings and obstacles, with trajectory figures.
for scenario in h100 tilt15; do
    cell "set_rltcw-sp_${scenario}" --policy rltcw-sp --scenario "$scenario" --agents 2 \
        --plot "$IMG/traj_rltcw-sp_${scenario}.png" --plot-episodes 3
    cell "set_oracle_${scenario}" --policy oracle --scenario "$scenario" --agents 2
done
cell "set_rltcw-sp_obstacles" --policy rltcw-sp --scenario obstacles --agents 1 \
    --plot "$IMG/traj_rltcw-sp_obstacles.png" --plot-episodes 3
cell "set_oracle_obstacles" --policy oracle --scenario obstacles --agents 1
cell "swap_rltcw-sp_de" --policy rltcw-sp --scenario de2 --agents 2 --cases swap \
    --plot "$IMG/traj_rltcw-sp_de2_swap.png" --plot-episodes 3
# Dense circles (the ROS runs of issue 9 met them), and vehicles with a velocity lag (issue 8).
cell "circle_rltcw-sp_8" --policy rltcw-sp --scenario paper --agents 8 --cases circle
for agents in 2 5; do
    cell "lag_rltcw-sp_${agents}" --policy rltcw-sp --scenario autopilot --agents "$agents"
done

python scripts/make_results.py --results "$OUT" --episodes "$EPISODES" \
    --command "bash scripts/reproduce_paper.sh --episodes $EPISODES"
