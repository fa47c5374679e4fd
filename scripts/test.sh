#!/usr/bin/env bash
# Bootstrap the venv (no-op when up to date), then run the test suite.
#   bash scripts/test.sh [--fast] [pytest args...]
# --fast: the unit tier only (test/unit: no processes, about a minute); without it both tiers,
# unit and integration (real DDS between real processes), as CI runs them.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

TESTS=(test/)
if [ "${1:-}" = "--fast" ]; then
    TESTS=(test/unit)
    shift
fi

bash "$ROOT/scripts/bootstrap.sh"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
export MPLBACKEND=Agg

exec "$ROOT/.venv/bin/python" -m pytest -q "${TESTS[@]}" "$@"
