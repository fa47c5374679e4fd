#!/usr/bin/env bash
# Train every shipped model from its config and write its model card (the command each card names).
#
#   bash scripts/train_models.sh [NAME ...]   NAME in: rltcw_sp_2uav rltcw_sp_multi rltcw_2uav cadrl_2uav
#
# Runs resume from runs/<NAME>/checkpoint.pt. The multi-UAV model warm-starts from the 2-UAV one,
# so train rltcw_sp_2uav first.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/bootstrap.sh
# shellcheck disable=SC1091
source scripts/env.sh
MODELS=src/uav_nav_policy/uav_nav_policy/models
NAMES=("$@")
[ ${#NAMES[@]} -gt 0 ] || NAMES=(rltcw_sp_2uav rltcw_sp_multi rltcw_2uav cadrl_2uav)
for name in "${NAMES[@]}"; do
    [ -f "config/$name.yaml" ] || { echo "train_models: no config/$name.yaml" >&2; exit 2; }
    uav-train --config "config/$name.yaml" --out "runs/$name" --model "$MODELS/$name.pt" --evaluate 500
    cp "runs/$name/train_log.csv" "$MODELS/$name.train_log.csv"
done
