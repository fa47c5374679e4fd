#!/usr/bin/env bash
# Bootstrap, then produce the demo outputs under out/.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash "$ROOT/scripts/bootstrap.sh"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
export MPLBACKEND=Agg
mkdir -p out

"$ROOT/.venv/bin/uav-eval" --scenario paper --agents 2 --episodes 100 --seed 2000000 \
    --policy orca --plot out/demo_orca.png --json out/demo_orca.json
"$ROOT/.venv/bin/uav-coverage" --scenario paper --png out/coverage_paper.png

echo "demo: outputs in out/ (demo_orca.png, demo_orca.json, coverage_paper.png)"
