"""The policy node's parameters, declared in one place (ROS adapter: ``--ros-args -p`` and
``--params-file`` override each; a bad value ends the node with one line naming it)."""

from __future__ import annotations

from dataclasses import dataclass, replace

from rclpy.node import Node

from uav_msgs_py import params, topics
from uav_msgs_py.fleets import for_fleet
from uav_msgs_py.node_main import ScanBackoff, declare_executor, declare_scan_backoff, declare_stamp_window
from uav_msgs_py.scenario import Scenario, ScenarioError, load_scenario
from uav_nav_policy.networks.inference import INFERENCE
from uav_nav_policy.node.decider import node_variants

DEFAULT_VARIANT = "rltcw-sp"


@dataclass(frozen=True)
class PolicyParams:
    """What one policy node was told (the scenario with the node's sensing range)."""

    scenario: Scenario
    variant: str
    model: str
    fleet_size: int
    fallback: str
    sensing_range_m: float
    online_learning: bool
    neighbour_timeout: float
    peer_timeout: float
    sinr_timeout: float
    sync_timeout: float
    wait_for_sinr: bool
    max_future: float
    max_age: float
    scans: ScanBackoff
    diagnostics_period: float
    odom_timeout: float
    torch_threads: int
    inference: str


def declare_policy_params(node: Node) -> PolicyParams:
    """Declare every parameter of a policy node and read them."""
    declare_executor(node)
    scenario_name = params.declare(node, "scenario", "paper", "scenario name or YAML path "
                                   "(static data: limits, obstacles, GBSs until /gbs arrives)", fatal=True)
    try:
        scenario = load_scenario(scenario_name)
    except ScenarioError as exc:
        raise SystemExit(f"policy_node: parameter scenario: {exc}") from None
    variant = params.declare(node, "variant", DEFAULT_VARIANT, f"policy: {', '.join(node_variants())}",
                             fatal=True)
    model = params.declare(node, "model", "", "model file ('' = the shipped weights)", fatal=True)
    fleet_size = params.declare(node, "fleet_size", 2, "fleet size the shipped weights are chosen for "
                                "(as uav-eval --agents; ignored with model set); beyond 8 UAVs, the "
                                "dense-fleet setting (uav_msgs_py.fleets)", params.at_least(1))
    fallback = params.declare(node, "fallback_variant", "", "used (with an error in the log) if variant "
                              "or model is unavailable; 'hold' = zero velocity; '' = refuse to start",
                              fatal=True)
    sensing = params.declare(node, "sensing_range_m", float(scenario.uav.sensing_range_m),
                             "neighbours farther than this are not observed", params.positive)
    online_learning = params.declare(node, "online_sinr_learning", False,
                                     "learn the SINR network from own measurements")
    neighbour_timeout = params.declare(node, "neighbour_timeout", 0.25,
                                       "s: peer odometry older than this is not observed", params.positive)
    peer_timeout = params.declare(node, "peer_timeout", 1.0, "s: a peer silent this long is not waited for",
                                  params.positive)
    sinr_timeout = params.declare(node, "sinr_timeout", 1.0, "s: an older SINR counts as missing",
                                  params.positive)
    sync_timeout = params.declare(node, "sync_timeout", 0.05, "wall s a decision waits for peers and SINR",
                                  params.positive)
    # No policy decides on the measured SINR (they predict it); only online learning labels
    # its data with it, so by default only a learning node waits for the measurement.
    wait_for_sinr = params.declare(node, "wait_for_sinr", online_learning,
                                   "a decision waits for the SINR measured at its stamp "
                                   "(default: online_sinr_learning; false: the latest)")
    max_future, max_age = declare_stamp_window(node, "odometry or SINR")
    scans = declare_scan_backoff(node, 0.5, "peers")
    diagnostics_period = params.declare(node, "diagnostics_period", 1.0,
                                        f"wall s between {topics.DIAGNOSTICS} reports", params.positive)
    odom_timeout = params.declare(node, "odom_timeout", 2.0, "wall s without own odometry while flying "
                                  "after which the node reports its source gone", params.positive)
    torch_threads = params.declare(node, "torch_threads", 1, "torch intra-op threads (small networks, "
                                   "many nodes: 1)", params.at_least(1))
    inference = params.declare(node, "inference", "numpy",
                               f"backend that runs the networks: {' | '.join(INFERENCE)}",
                               params.one_of(*INFERENCE), fatal=True)
    if sensing != scenario.uav.sensing_range_m:
        scenario = replace(scenario, uav=replace(scenario.uav, sensing_range_m=sensing))
    scenario = for_fleet(scenario, fleet_size)  # a dense fleet's UAV observes more neighbours
    return PolicyParams(scenario, variant, model, fleet_size, fallback, sensing, online_learning,
                        neighbour_timeout, peer_timeout, sinr_timeout, sync_timeout, wait_for_sinr,
                        max_future, max_age, scans, diagnostics_period, odom_timeout, torch_threads,
                        inference)
