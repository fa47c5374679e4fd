#!/usr/bin/env bash
# Bootstrap the venv (no-op when up to date), then run the test suite.
#   bash scripts/test.sh [pytest args...]
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash "$ROOT/scripts/bootstrap.sh"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
export MPLBACKEND=Agg

exec "$ROOT/.venv/bin/python" -m pytest -q test/ "$@"
