#!/usr/bin/env bash
# Launch the ROS 2 stack: one sim_world_node, one cellular_node and N policy nodes.
#
#   scripts/launch_sim.sh --uavs N --scenario NAME [--policy VARIANT] [--seed S] [--case K] [--lockstep]
#                         [--rate-hz HZ] [--container K] [--run-dir DIR] [--domain-id ID] [--no-isolate]
#                         [--record BAG_DIR] ...
#
# Uses `ros2 run` when a ros2 command exists, otherwise the same executables resolved through
# the ament index. With a sourced ROS 2 / colcon install it runs as is; otherwise it activates the
# project venv (scripts/env.sh). All options: scripts/launch_sim.sh --help (scripts/launch_sim.py).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

if ! python3 -c 'import rclpy, ament_index_python, uav_sim_world' >/dev/null 2>&1; then
    if [ -f "$ROOT/.venv/bin/activate" ]; then
        # shellcheck disable=SC1091
        source "$ROOT/scripts/env.sh"
    else
        echo "launch_sim: no ROS 2 environment: source your ROS 2 / colcon install, or run scripts/bootstrap.sh" >&2
        exit 2
    fi
fi
exec python3 "$ROOT/scripts/launch_sim.py" "$@"
