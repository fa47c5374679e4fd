#!/usr/bin/env bash
# Build src/uav_interfaces (rosidl: the C, C++ and Python code of the stack's own messages) and
# install it into .venv, from the ROS 2 PyPI wheels' rosidl and ament_cmake, as colcon does on a
# full ROS install. scripts/bootstrap.sh runs it; by hand:
#
#   bash scripts/build_interfaces.sh      # then: python -c "from uav_interfaces.msg import SinrMeasurement"
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${UAV_VENV:-$ROOT/.venv}"
BUILD="$VENV/build/uav_interfaces"
LOG="$BUILD.log"
[ -x "$VENV/bin/python" ] || { echo "build_interfaces: $VENV/bin/python not found; run scripts/bootstrap.sh" >&2; exit 1; }
command -v cmake >/dev/null 2>&1 || { echo "build_interfaces: cmake not found (apt install cmake g++)" >&2; exit 1; }

# rosidl finds its type supports through the ament index of the wheels' prefix
export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export PATH="$VENV/bin:$PATH"
mkdir -p "$BUILD"
if ! { cmake -S "$ROOT/src/uav_interfaces" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
           -DCMAKE_PREFIX_PATH="$VENV" -DCMAKE_INSTALL_PREFIX="$VENV" -DCMAKE_INSTALL_RPATH="$VENV/lib" \
           -DPython3_EXECUTABLE="$VENV/bin/python" \
       && cmake --build "$BUILD" -j "$(nproc)" && cmake --install "$BUILD"; } >"$LOG" 2>&1; then
    tail -25 "$LOG" >&2
    echo "build_interfaces: building src/uav_interfaces failed; the whole log: $LOG" >&2
    exit 1
fi
