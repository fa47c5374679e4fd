#!/usr/bin/env bash
# The generalisation table of docs/results.md: the shipped navigator on deployments it never
# trained on, out of the box, after `uav-adapt --scenario`, after `uav-adapt --bags` on 8
# recorded 3-UAV lockstep flights (the radio rows), beside the privileged oracle.
#
#   bash scripts/generalisation.sh [--episodes N] [--city-episodes N] [--workers N] [--ray-address ADDR]
#       (default 300 and 10 episodes; --workers N flies each cell as N Ray tasks, docs/scaling.md)
#
# Deployments not in the repository are drawn here from the deployment family with test-range
# seeds (`uav-scenario sample`), and one is imported from the example cell list; every cell is a
# `uav-eval ... --json` file under out/results/gen_*.json that scripts/make_results.py reads.
# reproduce_paper.sh runs this too.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
EPISODES=300
CITY_EPISODES=10
WORKERS=1
RAY_ADDR=""
while [ $# -gt 0 ]; do
    case "$1" in
        --episodes) EPISODES="$2"; shift 2 ;;
        --city-episodes) CITY_EPISODES="$2"; shift 2 ;;
        --workers) WORKERS="$2"; shift 2 ;;
        --ray-address) RAY_ADDR="$2"; shift 2 ;;
        *) echo "usage: $0 [--episodes N] [--city-episodes N] [--workers N] [--ray-address ADDR]" >&2; exit 2 ;;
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
GEN="$ROOT/out/generalisation"
mkdir -p "$OUT" "$GEN/deploy"
SEED=2000000
BAG_SEED=1000000   # recorded flights fly validation-range cases, never test ones
BAG_FLIGHTS=8

# The deployments not in the repository.
uav-scenario sample --seed 2000101 --out "$GEN/deploy/layout.yaml" >/dev/null
uav-scenario sample --seed 2000102 --outages 3 --layout grid --no-lag --out "$GEN/deploy/outages.yaml" >/dev/null
uav-scenario sample --seed 2000103 --radio --no-lag --out "$GEN/deploy/radio.yaml" >/dev/null
uav-scenario sample --seed 2000104 --size 2000x1500 --gbs 100 --no-lag --out "$GEN/deploy/city.yaml" >/dev/null
uav-scenario from-cells examples/cells/example_opencellid.csv --center 48.1374,11.5755 \
    --size 1000x800 --radio LTE,NR --out "$GEN/deploy/cells.yaml" >/dev/null

evaluate() {  # evaluate ROW SCENARIO AGENTS EPISODES [uav-eval args...]
    local row="$1" scenario="$2" agents="$3" episodes="$4"; shift 4
    for policy in rltcw-sp oracle; do
        echo "== gen_${row}_${policy}: uav-eval --scenario $scenario --agents $agents --policy $policy"
        uav-eval --workers "$WORKERS" --scenario "$scenario" --agents "$agents" --episodes "$episodes" --seed "$SEED" \
            --policy "$policy" --no-progress --json "$OUT/gen_${row}_${policy}.json" "$@"
    done
}

adapt() {  # adapt ROW SCENARIO: uav-adapt --scenario, then the adapted model on the test cases
    local row="$1" scenario="$2"
    echo "== gen_${row}_adapt: uav-adapt --scenario $scenario"
    uav-adapt --scenario "$scenario" --out "$GEN/adapt_$row" --no-progress
    uav-eval --workers "$WORKERS" --scenario "$scenario" --agents 2 --episodes "$EPISODES" --seed "$SEED" --policy rltcw-sp \
        --model "$GEN/adapt_$row/model.pt" --no-progress --json "$OUT/gen_${row}_adapt.json"
}

from_bags() {  # from_bags ROW SCENARIO: 8 recorded 3-UAV lockstep flights, uav-adapt --bags
    # Measurement flights fly on through disconnections, as uav-adapt --scenario's warm-up does
    # (a real vehicle does not stop at one either): they measure the holes the navigator meets.
    local row="$1" scenario="$2" bags=()
    for k in $(seq 0 $((BAG_FLIGHTS - 1))); do
        local bag="$GEN/bags_$row/flight$k"
        rm -rf "$bag" "$GEN/bags_$row/run$k"
        scripts/launch_sim.sh --uavs 3 --lockstep --scenario "$scenario" --policy rltcw-sp \
            --seed $((BAG_SEED + k)) --case random --record "$bag" --run-dir "$GEN/bags_$row/run$k" \
            --sim-param disconnection_ends_flight:=false --quiet >/dev/null
        bags+=("$bag")
    done
    echo "== gen_${row}_bags: uav-adapt --bags (${#bags[@]} flights)"
    uav-adapt --bags "${bags[@]}" --out "$GEN/bags_adapt_$row"
    uav-eval --workers "$WORKERS" --scenario "$scenario" --agents 2 --episodes "$EPISODES" --seed "$SEED" --policy rltcw-sp \
        --model "$GEN/bags_adapt_$row/model.pt" --no-progress --json "$OUT/gen_${row}_bags.json"
}

for row in de1 de2 de3; do
    evaluate "$row" "$row" 2 "$EPISODES"
    adapt "$row" "$row"
done
for row in layout outages cells; do
    evaluate "$row" "$GEN/deploy/$row.yaml" 2 "$EPISODES"
    adapt "$row" "$GEN/deploy/$row.yaml"
done
for row in h100 tilt15 radio; do
    scenario="$row"
    [ "$row" = radio ] && scenario="$GEN/deploy/radio.yaml"
    evaluate "$row" "$scenario" 2 "$EPISODES"
    adapt "$row" "$scenario"
    from_bags "$row" "$scenario"
done
evaluate autopilot autopilot 2 "$EPISODES"
adapt autopilot autopilot
evaluate autopilot5 autopilot 5 "$EPISODES"
evaluate city "$GEN/deploy/city.yaml" 64 "$CITY_EPISODES"
