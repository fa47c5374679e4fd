# Sourced by reproduce_paper.sh and generalisation.sh: `ray_cluster_up N [ADDRESS]` makes the
# cells' `uav-eval --workers N` share one Ray cluster. With ADDRESS (or RAY_ADDRESS already
# set) it joins that cluster; otherwise, for N > 1, it starts a local head of N CPUs, exports
# RAY_ADDRESS for every cell and stops the head when the script exits (docs/scaling.md).
ray_cluster_up() {
    local workers="$1" address="${2:-}"
    if [ -n "$address" ]; then export RAY_ADDRESS="$address"; fi
    if [ "$workers" -le 1 ] || [ -n "${RAY_ADDRESS:-}" ]; then return 0; fi
    RAY_USAGE_STATS_ENABLED=0 ray start --head --num-cpus="$workers" --include-dashboard=false \
        --disable-usage-stats >/dev/null
    export RAY_ADDRESS=auto
    trap 'ray stop --force >/dev/null 2>&1 || true' EXIT
}
