#!/usr/bin/env bash
# The main job: bootstrap, then fly 5 UAVs on the `paper` scenario through the ROS 2 stack
# (scripts/launch_sim.sh: one sim_world_node, one cellular_node, one policy_node per UAV, real
# DDS between them, realtime at 10 Hz) and draw their trajectories over the coverage map.
#
#   scripts/demo.sh                       # the default policy (rltcw-sp)
#   POLICY=orca UAVS=8 scripts/demo.sh    # other policy / fleet size; SEED, CASE likewise
#
# Outputs in out/: demo_ros.png (trajectories), demo_ros.json (the run record), demo_ros/ (the
# run directory with one log per node), coverage_paper.png, demo_bag/ (the flight recorded as a
# rosbag2 MCAP bag) and its analysis by uav-analyze: demo_analysis.json, demo_analysis/*.png.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash "$ROOT/scripts/bootstrap.sh"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
export MPLBACKEND=Agg
mkdir -p out

POLICY="${POLICY:-rltcw-sp}"
UAVS="${UAVS:-5}"
SEED="${SEED:-2000000}"   # the first case of the test range: not picked for its outcome
CASE="${CASE:-circle}"
RUN="$ROOT/out/demo_ros"
BAG="$ROOT/out/demo_bag"
rm -rf "$RUN" "$BAG"

status=0
bash "$ROOT/scripts/launch_sim.sh" --uavs "$UAVS" --scenario paper --policy "$POLICY" \
    --seed "$SEED" --case "$CASE" --run-dir "$RUN" --record "$BAG" --timeout 300 || status=$?

if [ -f "$RUN/record.json" ]; then
    cp "$RUN/record.json" out/demo_ros.json
    "$ROOT/.venv/bin/python" -c 'import sys; from uav_sim_world.run_record import read_record, save_record_png
save_record_png(read_record(sys.argv[1]), sys.argv[2])' out/demo_ros.json out/demo_ros.png
fi
"$ROOT/.venv/bin/uav-coverage" --scenario paper --png out/coverage_paper.png >/dev/null

if [ -f "$BAG/metadata.yaml" ]; then
    "$ROOT/.venv/bin/uav-analyze" "$BAG" --json out/demo_analysis.json --png out/demo_analysis || status=$?
fi

echo "demo: outputs in out/ (demo_ros.png, demo_ros.json, demo_ros/logs/, coverage_paper.png, demo_bag/, demo_analysis.json, demo_analysis/)"
exit "$status"
