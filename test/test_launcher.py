"""The launch plan (shared by uav-launch and sim.launch.py), its one source of options, and the
launcher's respawn.

- the plan: which processes, in which order, with which parameters, for the launcher's options;
  ``sim.launch.py`` declares the plan's arguments and builds its actions from the plan alone
  (launch_ros cannot be installed here, so the file is checked by reading it);
- ``kill -9`` of one policy node mid-flight (realtime): the launcher restarts it, exits 0, and
  the table shows every UAV's outcome and the restart;
- ``--cpu-dma-latency``: the PM QoS request is held on the real device while open and released on
  close; one that cannot be held ends the launch with one line, before any node starts;
- Fast DDS shared-memory files of dead processes are found by their free locks and removed (the
  files of a live or just-created segment, and what is not Fast DDS's, are kept); the killed
  node's are removed at the end of the kill -9 run.
"""

from __future__ import annotations

import ast
import fcntl
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import fields, replace
from pathlib import Path

import pytest

from ros_support import LAUNCH, ROOT

from uav_bringup import cli, launcher
from uav_bringup.cpu_latency import DEVICE, CpuLatencyError, current_limit_us, hold_cpu_latency
from uav_bringup.dds_shm import remove_stale_files, stale_files
from uav_bringup.options import OptionError, options_of
from uav_bringup.plan import (LAUNCH_ARGUMENTS, LaunchConfig, PlanError, config_from_launch_arguments,
                              launch_node_kwargs, parse_assignment, plan, render)
from uav_bringup.processes import Child, pid_in_run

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


def test_a_child_runs_on_the_cpus_its_spec_names(tmp_path):
    cpu = max(os.sched_getaffinity(0))
    probe = "import os; print('affinity', sorted(os.sched_getaffinity(0)))"
    child = Child("probe", [sys.executable, "-c", probe], tmp_path / "probe.log", cpus=(cpu,))
    child.start(dict(os.environ), tmp_path)
    assert child.proc.wait(30) == 0
    assert f"affinity [{cpu}]" in (tmp_path / "probe.log").read_text()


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


def test_uav_launch_outside_the_checkout_flies_and_without_ros_says_what_to_source(tmp_path):
    exe = Path(sys.executable).parent / "uav-launch"
    bare = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/tmp")}
    out = subprocess.run([str(exe), "--uavs", "2", "--lockstep", "--policy", "orca", "--quiet",
                          "--run-dir", str(tmp_path / "run"), "--timeout", "120"],
                         capture_output=True, text=True, timeout=150, cwd=tmp_path, env=bare)
    assert out.returncode == 0, out.stderr
    assert re.search(r"^SR \d\.\d{3}  CR 0\.000", out.stdout, re.M), out.stdout
    # an environment that points at no install: one line saying what to source, no traceback
    wrong = subprocess.run([str(exe), "--uavs", "2", "--run-dir", str(tmp_path / "wrong")],
                           capture_output=True, text=True, timeout=60, cwd=tmp_path,
                           env={**bare, "AMENT_PREFIX_PATH": str(tmp_path / "no_install")})
    assert wrong.returncode == 2 and len(wrong.stderr.strip().splitlines()) == 1, wrong.stderr
    assert "source" in wrong.stderr and "Traceback" not in wrong.stderr


def test_launcher_and_plan_give_the_same_command_lines(tmp_path):
    config, _ = cli.parse(["--uavs", "2", "--lockstep", "--container", "2"])
    children = launcher.children(config, tmp_path, use_ros2=True)
    specs = plan(config)
    assert [c.cmd for c in children] == [["ros2", "run", s.package, s.executable, *s.ros_args()]
                                         for s in specs]


def _launch_and_kill(run_dir: Path, args: list[str], started, needle: str, timeout_s: float = 170):
    """Run launch_sim.sh, SIGKILL this run's process whose command line has ``needle`` once
    ``started()`` holds; the launcher's exit status and output."""
    cmd = ["bash", str(LAUNCH), *args, "--run-dir", str(run_dir)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and not started():
            time.sleep(0.2)
        time.sleep(2.0)
        pid = pid_in_run(run_dir, needle)
        assert pid is not None, f"no process with {needle!r}"
        os.kill(pid, signal.SIGKILL)
        out, _ = proc.communicate(timeout=timeout_s)
    finally:
        if proc.poll() is None:
            proc.kill()
    return proc.returncode, out


@pytest.mark.skipif(not os.access(DEVICE, os.W_OK), reason=f"{DEVICE} not writable here")
def test_a_cpu_latency_limit_holds_while_open_and_is_released_on_close():
    before = current_limit_us()
    held = hold_cpu_latency(0)
    try:
        assert current_limit_us() == 0
    finally:
        held.close()
    assert current_limit_us() == before


def test_a_cpu_latency_limit_that_cannot_be_held_says_why(tmp_path):
    with pytest.raises(CpuLatencyError, match=r"cannot open .*missing.*write access"):
        hold_cpu_latency(0, tmp_path / "missing" / "cpu_dma_latency")
    with pytest.raises(CpuLatencyError, match=">= 0 us, got -5"):
        hold_cpu_latency(-5, tmp_path / "cpu_dma_latency")
    run_dir = tmp_path / "run"
    out = subprocess.run(["bash", str(LAUNCH), "--uavs", "2", "--cpu-dma-latency", "-5", "--run-dir",
                          str(run_dir)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out
    assert out.stderr.strip() == "uav-launch: error: --cpu-dma-latency: a CPU wake-up latency limit is >= 0 us, got -5"
    assert not (run_dir / "logs").exists() or not any((run_dir / "logs").iterdir())  # no node started


def test_shared_memory_files_of_dead_fast_dds_processes_are_removed_and_live_ones_kept(tmp_path):
    def make(*names: str, age_s: float = 60.0) -> None:
        for name in names:
            (tmp_path / name).write_bytes(b"x" * 100)
            then = time.time() - age_s
            os.utime(tmp_path / name, (then, then))

    make("fastrtps_0123456789abcdef", "fastrtps_0123456789abcdef_el")          # its owner died
    make("fastrtps_port7411", "fastrtps_port7411_el", "sem.fastrtps_port7411_mutex")  # a dead port
    make("fastrtps_fedcba9876543210", "fastrtps_fedcba9876543210_el")          # in use (locked below)
    make("fastrtps_aaaaaaaaaaaaaaaa", "fastrtps_aaaaaaaaaaaaaaaa_el", age_s=0.0)  # just created
    make("fastrtps_port7413", "other_el", "fastrtps_port7415_el.bak")          # not a lock file it knows
    with open(tmp_path / "fastrtps_fedcba9876543210_el", "ab") as live:
        fcntl.flock(live, fcntl.LOCK_EX)
        assert {p.name for p in stale_files(tmp_path)} == {
            "fastrtps_0123456789abcdef", "fastrtps_0123456789abcdef_el",
            "fastrtps_port7411", "fastrtps_port7411_el", "sem.fastrtps_port7411_mutex"}
        assert remove_stale_files(tmp_path) == (5, 500)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fastrtps_aaaaaaaaaaaaaaaa", "fastrtps_aaaaaaaaaaaaaaaa_el", "fastrtps_fedcba9876543210",
        "fastrtps_fedcba9876543210_el", "fastrtps_port7413", "fastrtps_port7415_el.bak", "other_el"]
    assert remove_stale_files(tmp_path / "missing") == (0, 0)


def test_a_killed_policy_node_is_restarted_and_the_run_completes(tmp_path):
    run_dir = tmp_path / "run"
    sim_log = run_dir / "logs" / "sim_world_node.log"
    rc, out = _launch_and_kill(
        run_dir, ["--uavs", "3", "--policy", "rltcw-sp", "--case", "circle", "--rate-hz", "10", "--timeout", "150"],
        lambda: sim_log.is_file() and "starting the flight" in sim_log.read_text(), "__ns:=/uav1")
    assert rc == 0, out
    assert re.search(r"policy_uav1 exited \(exit -9\) at [\d.]+ s; restarting it \(1 of 3\)", out), out
    assert re.search(r"^restarted policy_uav1 at [\d.]+ s wall \(it exited with -9\)$", out, re.M), out
    for j in range(3):
        assert re.search(rf"^uav{j} +(success|collision|disconnection|stuck) ", out, re.M), out
    record = launch_sim_record(run_dir)
    assert [r["node"] for r in record["restarts"]] == ["policy_uav1"]
    assert record["held_steps"][1] > 0   # it held while its node was down
    log = (run_dir / "logs" / "policy_uav1.log").read_text()
    assert log.count("variant rltcw-sp") == 2  # the restarted node started again
    # the killed process's Fast DDS segment is gone with it
    assert re.search(r"^uav-launch: removed [1-9]\d* shared-memory files \([\d.]+ MiB\) that Fast DDS "
                     r"processes which died left in /dev/shm$", out, re.M), out


def launch_sim_record(run_dir: Path) -> dict:
    from uav_sim_world.run_record import read_record

    return read_record(run_dir / "record.json")


def test_the_shipped_parameters_file_names_declared_parameters_with_their_defaults(tmp_path):
    """Every parameter the file sets is one its node declares, at the node's default value; and
    rcl applies the file (it is a valid parameters file for these node names)."""
    rclpy = pytest.importorskip("rclpy")
    import yaml

    from uav_cellular_model.cellular_node import CellularNode
    from uav_nav_policy.node.policy_node import PolicyNode
    from uav_sim_world.sim_world_node import SimWorldNode

    path = ROOT / "src" / "uav_bringup" / "config" / "stack.params.yaml"
    blob = yaml.safe_load(path.read_text())
    shared = blob["/**"]["ros__parameters"]
    sections = {"/sim_world_node": SimWorldNode, "/cellular_node": CellularNode,
                "/**/policy_node": lambda **kw: PolicyNode(namespace="/uav0", **kw)}
    assert set(blob) == {"/**", *sections}
    # a copy with every number moved shows that rcl applies the file to these node names
    moved = {k: {"ros__parameters": {n: (v + 1 if isinstance(v, (int, float)) and not isinstance(v, bool) else v)
                                     for n, v in section["ros__parameters"].items()}}
             for k, section in blob.items()}
    moved_path = tmp_path / "moved.params.yaml"
    moved_path.write_text(yaml.safe_dump(moved))
    for key, make in sections.items():
        wanted = {**shared, **blob[key]["ros__parameters"]}
        context = rclpy.Context()
        rclpy.init(context=context, args=["--ros-args", "--params-file", str(moved_path)], domain_id=229)
        try:
            defaults = make(context=context, cli_args=[], use_global_arguments=False)
            applied = make(context=context)
            for name, value in wanted.items():
                assert defaults.has_parameter(name), (key, name)
                assert defaults.get_parameter(name).value == value, (key, name, value)
                expected = moved[key]["ros__parameters"].get(name, value)
                assert applied.get_parameter(name).value == expected, (key, name)
            defaults.destroy_node()
            applied.destroy_node()
        finally:
            rclpy.try_shutdown(context=context)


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


def test_a_loop_run_flies_case_after_case_until_its_duration(tmp_path):
    from ros_support import launch

    proc = launch(tmp_path, "--uavs", "2", "--policy", "orca", "--lockstep", "--loop",
                  "--duration", "20", "--seed", "2000000", timeout_s=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    record = launch_sim_record(tmp_path)
    seeds = [e["seed"] for e in record["episodes"]]
    assert len(seeds) >= 2 and seeds == list(range(2_000_000, 2_000_000 + len(seeds)))
    assert record["seed"] == seeds[-1] + 1        # the case in flight when it stopped
    assert re.search(rf"^loop: {len(seeds)} finished cases, {2 * len(seeds)} flights: SR ", proc.stdout, re.M)
    log = (tmp_path / "logs" / "policy_uav0.log").read_text()
    # every case after the first is a new mission; the stop may come before the last one's goal
    assert log.count("a new mission") in (len(seeds) - 1, len(seeds))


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


def test_a_dead_simulator_fails_the_run_with_the_table_of_what_was_known(tmp_path):
    run_dir = tmp_path / "run"
    rc, out = _launch_and_kill(    # the record is written at the start, so there is one to show
        run_dir, ["--uavs", "2", "--policy", "orca", "--case", "circle", "--rate-hz", "10", "--timeout", "120"],
        lambda: (run_dir / "record.json").is_file(), "sim_world_node", timeout_s=60)
    assert rc == 1, out
    assert "sim_world_node failed (exit -9)" in out and "did not finish the flight: its last record" in out, out
    for j in range(2):
        assert re.search(rf"^uav{j} +(flying|success|collision|disconnection|stuck) ", out, re.M), out
