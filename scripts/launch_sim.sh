#!/usr/bin/env bash
# Launch the ROS 2 stack from this checkout: sets up the environment, then runs uav-launch.
#
#   scripts/launch_sim.sh --uavs 3 --scenario paper --policy orca --lockstep
#
# With a sourced ROS 2 / colcon install it runs as is; otherwise it activates the project venv
# (scripts/env.sh). All options: scripts/launch_sim.sh --help (uav_bringup.cli).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

if ! python3 -c 'import rclpy, ament_index_python, uav_bringup' >/dev/null 2>&1; then
    if [ -f "$ROOT/.venv/bin/activate" ]; then
        # shellcheck disable=SC1091
        source "$ROOT/scripts/env.sh"
    else
        echo "launch_sim: no ROS 2 environment: source your ROS 2 / colcon install, or run scripts/bootstrap.sh" >&2
        exit 2
    fi
fi
# uav-launch itself, as a module: a colcon install keeps console scripts under lib/<pkg>, off PATH
exec python3 -m uav_bringup.cli "$@"
