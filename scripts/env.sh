# shellcheck shell=bash
# Source me (bash):  source scripts/env.sh
# Activates .venv and points ament_index at the develop prefix built by
# scripts/ament_prefix.sh (plus the venv itself, where the ROS wheels keep
# their share/ament_index), so `ament_index_python.get_package_prefix(pkg)`
# and lib/<pkg>/<exe> lookups work without colcon.
UAV_REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
export UAV_REPO_ROOT

if [ ! -f "$UAV_REPO_ROOT/.venv/bin/activate" ]; then
    echo "env.sh: $UAV_REPO_ROOT/.venv is missing; run: bash scripts/bootstrap.sh" >&2
    return 1 2>/dev/null || exit 1
fi

# shellcheck disable=SC1091
source "$UAV_REPO_ROOT/.venv/bin/activate"

case ":${AMENT_PREFIX_PATH:-}:" in
    *":$UAV_REPO_ROOT/.venv/ament_prefix:"*) ;;
    *) export AMENT_PREFIX_PATH="$UAV_REPO_ROOT/.venv/ament_prefix:$UAV_REPO_ROOT/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
esac

export PYTHONUNBUFFERED=1
# Keep DDS discovery on this host unless the caller chose otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
