"""The launch plan and its one source of options (no processes): which processes, in which order,
with which parameters; ``uav-launch``'s command line and ``sim.launch.py``'s arguments generated
from LaunchConfig; the launch file built from the plan alone (launch_ros cannot be installed
here, so the file is checked by reading it); the RViz configuration against the contract.
"""

from __future__ import annotations

import ast
import os
from dataclasses import fields, replace
from pathlib import Path

import pytest

from uav_bringup import cli, launcher
from uav_bringup.options import OptionError, options_of
from uav_bringup.plan import (LAUNCH_ARGUMENTS, LaunchConfig, PlanError, config_from_launch_arguments,
                              launch_node_kwargs, parse_assignment, plan, render)

ROOT = Path(__file__).resolve().parents[2]
LAUNCH_FILE = ROOT / "src" / "uav_bringup" / "launch" / "sim.launch.py"


def _params(specs, name):
    return next(s for s in specs if s.name == name).parameters


def test_plan_starts_the_world_then_cellular_then_one_policy_node_per_uav():
    specs = plan(LaunchConfig(uavs=3, lockstep=True, seed=7, run_record="/tmp/r.json"))
    assert [s.name for s in specs] == ["sim_world_node", "cellular_node", "policy_uav0", "policy_uav1",
                                       "policy_uav2"]
    sim = _params(specs, "sim_world_node")
    assert sim["step_mode"] == "lockstep" and sim["expect_subscribers"] == 4 and sim["seed"] == 7
    assert [s.namespace for s in specs[2:]] == ["uav0", "uav1", "uav2"]
    assert all(s.respawn for s in specs[1:]) and not specs[0].respawn
    assert specs[2].ros_args()[:3] == ["--ros-args", "-r", "__ns:=/uav0"]
    assert "use_sim_time:=true" in specs[2].ros_args() and "sync_timeout:=2.0" in specs[2].ros_args()


def test_plan_with_containers_recorder_and_extra_parameters():
    specs = plan(LaunchConfig(uavs=5, container=2, record="bag", cellular=False,
                              sim_params=dict([parse_assignment("odom_frame:=odom")]),
                              policy_params=dict([parse_assignment("sensing_range_m:=40")])))
    assert [s.name for s in specs] == ["flight_recorder", "sim_world_node", "policy_container_0",
                                       "policy_container_2", "policy_container_4"]
    # 3 policy processes and the recorder listen to every odometry topic
    assert _params(specs, "sim_world_node")["expect_subscribers"] == 4
    assert _params(specs, "sim_world_node")["odom_frame"] == "odom"
    assert _params(specs, "policy_container_2")["uavs"] == [2, 3]
    assert _params(specs, "policy_container_4")["sensing_range_m"] == 40
    assert _params(specs, "flight_recorder")["output"] == str(Path("bag").resolve())


def _cpus(specs):
    return {s.name: s.cpus for s in specs}


def test_processes_are_pinned_to_the_cpus_in_turn():
    # auto, one process per policy node: every process, in start order (sim, cellular, 5 policies)
    cpus = _cpus(plan(LaunchConfig(uavs=5, cpus=(0, 2, 3))))
    assert list(cpus.values()) == [(0,), (2,), (3,), (0,), (2,), (3,), (0,)]
    # auto with containers: the containers only; the recorder, simulator and cellular node float
    containers = _cpus(plan(LaunchConfig(uavs=5, container=2, record="bag", cpus=(0, 1))))
    assert list(containers) == ["flight_recorder", "sim_world_node", "cellular_node", "policy_container_0",
                                "policy_container_2", "policy_container_4"]
    assert list(containers.values()) == [(), (), (), (0,), (1,), (0,)]
    assert list(_cpus(plan(LaunchConfig(uavs=2, cpus=(0, 1), cpu_affinity="policies"))).values()) == [
        (), (), (0,), (1,)]
    assert list(_cpus(plan(LaunchConfig(uavs=3, container=2, cpus=(0, 1), cpu_affinity="all"))).values()) == [
        (0,), (1,), (0,), (1,)]
    # nothing to deal over one CPU; "none" leaves every process to the OS
    for config in (LaunchConfig(uavs=3, cpus=(1,)), LaunchConfig(uavs=3, cpus=(0, 1), cpu_affinity="none")):
        assert set(_cpus(plan(config)).values()) == {()}
    # sim.launch.py pins a node through launch_ros's prefix
    assert launch_node_kwargs(plan(LaunchConfig(uavs=2, cpus=(0, 1)))[-1])["prefix"] == "taskset -c 1"
    assert "prefix" not in launch_node_kwargs(plan(LaunchConfig(uavs=2, cpu_affinity="none"))[-1])


def test_parameter_values_render_as_rcl_reads_them():
    assert [render(v) for v in (True, False, 2, 2.0, "paper", [0, 1])] == [
        "true", "false", "2", "2.0", "paper", "[0, 1]"]
    # strings YAML would read as something else stay strings
    assert [render(v) for v in ("[ab]c", "/uav[0-9]+/odom", "true", "", "it's")] == [
        "'[ab]c'", "/uav[0-9]+/odom", "'true'", "''", "it's"]
    assert parse_assignment("rate_hz:=4") == ("rate_hz", 4)
    assert parse_assignment("case:=swap") == ("case", "swap")
    with pytest.raises(OptionError, match="NAME:=VALUE"):
        parse_assignment("rate_hz=4")


@pytest.mark.parametrize("config,message", [
    (LaunchConfig(uavs=0), "uavs"), (LaunchConfig(uavs=2, container=-1), "container"),
    (LaunchConfig(uavs=2, rate_hz=0.0), "rate_hz"), (LaunchConfig(uavs=2, backend="gazebo"), "backend"),
    (LaunchConfig(uavs=2, backend="mavlink", lockstep=True), "lockstep"),
    (LaunchConfig(uavs=2, vehicle_urls=("udp:1",)), "vehicle_urls"),
    (LaunchConfig(uavs=2, cpu_affinity="spread"), "cpu_affinity")])
def test_bad_configurations_name_the_argument(config, message):
    with pytest.raises(PlanError, match=message):
        plan(config)


def test_launch_arguments_map_onto_the_plan_configuration():
    assert set(LAUNCH_ARGUMENTS) <= {f.name for f in fields(LaunchConfig)}
    defaults = config_from_launch_arguments({})
    assert defaults.uavs == 3 and defaults.respawn and not defaults.lockstep
    assert defaults.cpu_affinity == "auto" and defaults.cpus == tuple(sorted(os.sched_getaffinity(0)))
    config = config_from_launch_arguments({"uavs": "4", "lockstep": "true", "container": "2",
                                           "vehicle_urls": "udp:a, udp:b,udp:c,udp:d"})
    assert (config.uavs, config.lockstep, config.container) == (4, True, 2)
    assert config.vehicle_urls == ("udp:a", "udp:b", "udp:c", "udp:d")
    with pytest.raises(PlanError, match="lockstep"):
        config_from_launch_arguments({"lockstep": "maybe"})
    node = launch_node_kwargs(plan(config)[-1])
    assert node["package"] == "uav_nav_policy" and node["executable"] == "policy_container"
    assert node["parameters"][0]["uavs"] == [2, 3] and node["respawn"] is True


def test_the_launch_file_builds_its_actions_from_the_plan_only():
    tree = ast.parse(LAUNCH_FILE.read_text())
    imported = {alias.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                for alias in node.names if node.module == "uav_bringup.plan"}
    assert imported == {"LAUNCH_ARGUMENTS", "config_from_launch_arguments", "launch_node_kwargs", "plan"}
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in functions
    # installed where ros2 launch finds it (share/<pkg>/launch)
    assert "('share/' + package_name + '/launch', glob('launch/*.launch.py'))" in (
        ROOT / "src" / "uav_bringup" / "setup.py").read_text()


def test_the_command_line_and_the_launch_arguments_come_from_the_configuration_alone():
    """Every option of LaunchConfig is a command-line option and (unless marked otherwise) a
    launch argument, with the field's default: nothing is defined twice."""
    given = vars(cli.build_parser().parse_args([]))
    for f, o in options_of(LaunchConfig):
        if not o.cli:  # set by the launcher (the run record goes into the run directory)
            assert f.name not in given and o.launch, f.name
            continue
        default = f.default_factory() if callable(f.default_factory) else f.default
        assert given[f.name] == ([] if o.kind in ("list", "assignments") else default), f.name
    assert set(LAUNCH_ARGUMENTS) == {f.name for f, o in options_of(LaunchConfig) if o.launch}
    assert LAUNCH_ARGUMENTS["executor"][0] == "events" and LAUNCH_ARGUMENTS["uavs"][0] == "3"
    config, options = cli.parse(["--uavs", "2", "--no-cellular", "--sim-param", "rate_hz:=4",
                                 "--vehicle-url", "udp:a", "--vehicle-url", "udp:b", "--no-isolate"])
    assert (config.uavs, config.cellular, config.sim_params, config.vehicle_urls) == (
        2, False, {"rate_hz": 4}, ("udp:a", "udp:b"))
    assert not options.isolate and options.timeout == 900.0
    assert cli.parse([])[0] == replace(config_from_launch_arguments({}), cpus=())  # the same defaults


def test_a_bare_node_and_the_launcher_default_to_the_same_executor():
    from uav_msgs_py.executors import DEFAULT_EXECUTOR

    assert LaunchConfig().executor == DEFAULT_EXECUTOR
    node_main = (ROOT / "src" / "uav_msgs_py" / "uav_msgs_py" / "node_main.py").read_text()
    assert 'params.declare(node, "executor", DEFAULT_EXECUTOR' in node_main


def test_launcher_and_plan_give_the_same_command_lines(tmp_path):
    config, _ = cli.parse(["--uavs", "2", "--lockstep", "--container", "2"])
    children = launcher.children(config, tmp_path, use_ros2=True)
    specs = plan(config)
    assert [c.cmd for c in children] == [["ros2", "run", s.package, s.executable, *s.ros_args()]
                                         for s in specs]


def test_the_rviz_configuration_shows_contract_topics_with_matching_qos():
    import yaml

    from uav_msgs_py import topics

    config = yaml.safe_load((ROOT / "src" / "uav_bringup" / "rviz" / "uav_stack.rviz").read_text())
    manager = config["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "map"
    shown = {d["Topic"]["Value"]: d["Topic"] for d in manager["Displays"] if "Topic" in d}
    latched = {topics.COVERAGE, topics.GBS_MARKERS} | {topics.uav_topic(i, topics.GOAL) for i in range(8)}
    odometry = {topics.uav_topic(i, topics.ODOM) for i in range(8)}
    assert set(shown) == latched | odometry
    for name, qos in shown.items():
        assert (qos["Durability Policy"] == "Transient Local") == (name in latched), name
        if name in odometry:   # best effort also hears best-effort sources (MAVROS, PX4 bridges)
            assert qos["Reliability Policy"] == "Best Effort"


def test_the_mavlink_backend_replaces_the_simulator_and_leaves_the_policy_nodes_as_they_are():
    sim = plan(LaunchConfig(uavs=2, seed=2_000_003))
    mav = plan(LaunchConfig(uavs=2, seed=2_000_003, backend="mavlink", mavlink_port=15100))
    policies = lambda specs: [s for s in specs if s.package == "uav_nav_policy"]
    assert [s.ros_args() for s in policies(mav)] == [s.ros_args() for s in policies(sim)]
    names = [s.name for s in mav]
    assert names == ["referee_node", "vehicle_uav0", "bridge_uav0", "vehicle_uav1", "bridge_uav1",
                     "cellular_node", "policy_uav0", "policy_uav1"]
    vehicle, bridge = mav[1], mav[2]
    assert not vehicle.ros and vehicle.arguments[:2] == ("--url", "udpout:127.0.0.1:15100")
    assert bridge.namespace == "uav0" and bridge.parameters["connection_url"] == "udpin:127.0.0.1:15100"
    assert bridge.parameters["target_system"] == 1 and bridge.parameters["arm_and_takeoff"] is True
    starts = _params(sim, "sim_world_node")  # the vehicles boot where the simulator's UAVs start
    from uav_msgs_py.scenario import load_scenario
    from uav_sim_world.cases import CaseGenerator

    case = CaseGenerator(load_scenario("paper")).make("random", 2, starts["seed"])
    assert bridge.parameters["origin"] == [float(case.starts[0][0]), float(case.starts[0][1]), 0.0]
    real = plan(LaunchConfig(uavs=2, backend="mavlink", vehicle_urls=("udpin:0.0.0.0:14540", "udpin:0.0.0.0:14541")))
    assert [s.name for s in real if not s.ros] == []   # real vehicles: no emulators
    assert _params(real, "bridge_uav1")["connection_url"] == "udpin:0.0.0.0:14541"



def test_a_recording_waits_for_the_cellular_nodes_topics_before_the_flight_starts():
    """The recorder holds back its odometry subscriptions (which the simulator waits for) until it
    records the cellular node's topics, so a short flight cannot end before they are found."""
    recorder = _params(plan(LaunchConfig(uavs=2, record="bag")), "flight_recorder")
    assert recorder["odometry_after_commands"] is True
    assert recorder["odometry_after_topics"] == ["/gbs", "/coverage", "/uav0/sinr", "/uav1/sinr"]
    alone = _params(plan(LaunchConfig(uavs=2, record="bag", cellular=False)), "flight_recorder")
    assert "odometry_after_topics" not in alone


def test_the_launchers_children_get_the_fast_dds_profile_unless_the_caller_chose_one(tmp_path, monkeypatch):
    """A restarted node rediscovers quickly with the shipped Fast DDS profile (docs/reliability.md);
    a profile the caller set is kept."""
    import xml.etree.ElementTree as ElementTree

    from uav_bringup.launcher import FASTDDS_PROFILES, run_environment

    ElementTree.parse(FASTDDS_PROFILES)  # well-formed, and installed beside the module
    monkeypatch.delenv("FASTRTPS_DEFAULT_PROFILES_FILE", raising=False)
    env = run_environment(tmp_path, 0, isolate=True)
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(FASTDDS_PROFILES)
    monkeypatch.setenv("FASTRTPS_DEFAULT_PROFILES_FILE", "/etc/mine.xml")
    assert run_environment(tmp_path, 0, isolate=True)["FASTRTPS_DEFAULT_PROFILES_FILE"] == "/etc/mine.xml"
