"""The ROS 2 node stack as real processes over real DDS (each test on its own ROS_DOMAIN_ID).

- 3 UAVs launched by ``launch_sim.sh --lockstep`` reach their goals;
- parity: a lockstep ROS run and the core run ``uav-eval`` makes (``run_policy`` with the
  registry's policy) give the same positions at every step to within 1e-6 m, also with the
  odometry posed in each UAV's local ``<ns>/odom`` frame and a bare ``base_link`` child frame;
- executables resolve the way ``ros2 run`` resolves them, and launch_sim uses ``ros2 run`` when
  a ``ros2`` command exists (a stand-in ``ros2`` here, in realtime mode);
- a failing node makes launch_sim exit non-zero;
- a policy node (and the simulator) survive a stream of bad messages and keep publishing;
- a stray ``cmd_vel`` publisher leaves a lockstep flight as it was (its commands refused and
  logged), and a second publisher claiming to be a UAV's policy node fails the run.

ORCA is always flown; ``rltcw-sp`` too when its shipped weights load: in the goal test with 3
UAVs (skipped, saying why, if the core run of the shipped model wins none of the candidate
cases), in the parity tests with the largest fleet its weights serve (2 UAVs for the 2-UAV
networks).
"""

from __future__ import annotations

import functools
import math
import os
import re
import stat
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from ros_support import LEARNED, ROOT, Domain, launch, learned_fleet, learned_variant, stop  # noqa: E402

from uav_bringup.executables import node_command, resolve_executable  # noqa: E402

from uav_msgs_py.outcomes import OUTCOME_NAMES  # noqa: E402
from uav_msgs_py.scenario import load_scenario  # noqa: E402
from uav_nav_policy.policies.registry import make_policy  # noqa: E402
from uav_sim_world.cases import CaseGenerator  # noqa: E402
from uav_harness.evaluate import run_policy  # noqa: E402
from uav_sim_world.run_record import read_record  # noqa: E402

AGENTS = 3
SCENARIO = "paper"
FIRST_SEED = 2_000_000
CANDIDATES = 60
LEARNED_CANDIDATES = 16
CONTAINER = ("--container", "2", "--executor", "events")  # policy nodes in two processes
SINGLE = ("--executor", "single")                          # one process per node, rclpy's default
# odometry posed in each UAV's own <ns>/odom (origin at its start, announced on /<ns>/odom_origin)
# with MAVROS's bare base_link child frame, as an autopilot bridge would send it
LOCAL_FRAMES = ("--sim-param", "odom_frame:=odom", "--sim-param", "child_frame:=base_link")
LEARNED_AGENTS = learned_fleet(AGENTS)
LEARNED_SEED = 2_000_005   # a random case where the shipped 2-UAV rltcw-sp UAVs pass within 14 m
GOAL_POLICIES = ["orca"] + ([LEARNED] if learned_variant(AGENTS) else [])


def parity_runs() -> list[tuple[str, int, str, tuple]]:
    """(policy, UAVs, seed kind, extra launch arguments) of every parity check."""
    runs = [("orca", AGENTS, "easy", SINGLE), ("orca", AGENTS, "easy", CONTAINER)]
    if LEARNED_AGENTS:
        runs += [(LEARNED, LEARNED_AGENTS, "fixed", ("--executor", "events", *LOCAL_FRAMES)),
                 (LEARNED, LEARNED_AGENTS, "fixed", CONTAINER)]
    return runs


def core_run(policy: str, seed: int, agents: int = AGENTS):
    """The run ``uav-eval`` makes of this case: run_policy with the registry's policy."""
    scenario = load_scenario(SCENARIO)
    case = CaseGenerator(scenario).make("random", agents, seed)
    return run_policy(scenario, make_policy(policy, agents=agents), [case], record=1)


@functools.cache
def easy_seed(policy: str, agents: int = AGENTS) -> int | None:
    """The first test-range case the core run of ``policy`` wins with every UAV (None: none)."""
    scenario = load_scenario(SCENARIO)
    # the learned policies decide far slower in the batched core than ORCA: fewer candidates
    count = CANDIDATES if policy == "orca" else LEARNED_CANDIDATES
    cases = CaseGenerator(scenario).make_many("random", agents, FIRST_SEED, count)
    result = run_policy(scenario, make_policy(policy, agents=agents), cases)
    wins = np.flatnonzero((result.outcome == 1).all(axis=1))
    return FIRST_SEED + int(wins[0]) if wins.size else None


@pytest.fixture(scope="module")
def lockstep_run(tmp_path_factory):
    """``launch_sim.sh --lockstep`` runs, cached per (policy, seed, extra arguments)."""
    cache: dict[tuple, tuple] = {}

    def get(policy: str, seed: int, extra: tuple[str, ...] = (), agents: int = AGENTS):
        key = (policy, seed, extra, agents)
        if key not in cache:
            run_dir = tmp_path_factory.mktemp(f"lockstep-{policy}")
            proc = launch(run_dir, "--uavs", str(agents), "--scenario", SCENARIO, "--policy", policy,
                          "--seed", str(seed), "--case", "random", "--lockstep", *extra)
            record = read_record(run_dir / "record.json") if (run_dir / "record.json").is_file() else None
            cache[key] = (proc, record, run_dir)
        return cache[key]

    return get


def _explain(proc, run_dir: Path) -> str:
    logs = "".join(f"\n--- {p.name}\n" + p.read_text()[-2000:] for p in sorted((run_dir / "logs").glob("*.log")))
    return f"rc={proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}{logs}"


@pytest.mark.parametrize("policy", GOAL_POLICIES)
def test_three_uavs_launched_in_lockstep_reach_their_goals(policy, lockstep_run):
    seed = easy_seed(policy)
    if seed is None:
        assert policy != "orca", f"ORCA wins none of the first {CANDIDATES} cases"
        pytest.skip(f"the core run of the shipped {policy} wins none of the first {LEARNED_CANDIDATES} "
                    f"{AGENTS}-UAV cases either: nothing for the ROS run to reproduce")
    proc, record, run_dir = lockstep_run(policy, seed, SINGLE)  # the orca one is parity's run too
    assert proc.returncode == 0, _explain(proc, run_dir)
    assert record["outcomes"] == ["success"] * AGENTS, proc.stdout
    assert record["policy"] == policy and record["step_mode"] == "lockstep"
    assert record["held_steps"] == [0] * AGENTS  # every step had every UAV's command
    assert re.search(r"SR 1\.000 +CR 0\.000 +DR 0\.000", proc.stdout), proc.stdout
    for j in range(AGENTS):
        assert re.search(rf"^uav{j} +success", proc.stdout, re.M)
    log = (run_dir / "logs" / "policy_uav0.log").read_text()
    assert f"variant {policy}" in log


@pytest.mark.parametrize("policy,agents,seed_kind,extra", parity_runs(),
                         ids=[f"{p}-{n}uav-{'container' if '--container' in e else 'processes'}"
                              + ("-local-frames" if LOCAL_FRAMES[1] in e else "")
                              for p, n, _, e in parity_runs()])
def test_lockstep_ros_run_equals_the_core_run(policy, agents, seed_kind, extra, lockstep_run):
    seed = easy_seed(policy) if seed_kind == "easy" else LEARNED_SEED
    proc, record, run_dir = lockstep_run(policy, seed, extra, agents)
    assert proc.returncode == 0, _explain(proc, run_dir)
    assert f"variant {policy}" in next((run_dir / "logs").glob("policy_*.log")).read_text()
    core = core_run(policy, seed, agents)
    ros_xy = np.array(record["positions"])
    core_xy = core.trajectories[0]
    assert ros_xy.shape == core_xy.shape, (ros_xy.shape, core_xy.shape)
    gap = np.abs(ros_xy - core_xy).max(axis=(1, 2))
    assert gap.max() <= 1e-6, f"first step apart by > 1e-6 m: {int(np.argmax(gap > 1e-6))}"
    assert record["outcomes"] == [OUTCOME_NAMES[o] for o in core.outcome[0]]
    np.testing.assert_allclose(record["end_time_s"], core.end_time[0], atol=1e-9)


@pytest.mark.skipif(not LEARNED_AGENTS, reason="no shipped learned model for a lockstep fleet")
def test_a_model_that_plans_by_routes_flies_over_ros_as_in_the_core(tmp_path):
    """A model whose decision ``uav-adapt`` set to ``planner: routes`` (ORCA along its predicted
    routes) flies a lockstep ROS run step for step as the batched core does."""
    from uav_nav_policy.networks.nets import RltcwModel
    from uav_nav_policy.policies.registry import shipped_model

    model = RltcwModel.load(shipped_model(LEARNED, LEARNED_AGENTS))
    model.decision = {**model.decision, "planner": "routes", "route_gap_cost": 6.0, "route_gap_probability": 0.2}
    path = model.save(tmp_path / "routes" / "model.pt")
    run_dir = tmp_path / "run"
    proc = launch(run_dir, "--uavs", str(LEARNED_AGENTS), "--scenario", SCENARIO, "--policy", LEARNED,
                  "--model", str(path), "--seed", str(LEARNED_SEED), "--case", "random", "--lockstep", *CONTAINER)
    assert proc.returncode == 0, _explain(proc, run_dir)
    record = read_record(run_dir / "record.json")
    scenario = load_scenario(SCENARIO)
    case = CaseGenerator(scenario).make("random", LEARNED_AGENTS, LEARNED_SEED)
    core = run_policy(scenario, make_policy(LEARNED, model=path, agents=LEARNED_AGENTS), [case], record=1)
    ros_xy = np.array(record["positions"])
    assert ros_xy.shape == core.trajectories[0].shape
    assert np.abs(ros_xy - core.trajectories[0]).max() <= 1e-6
    assert record["outcomes"] == [OUTCOME_NAMES[o] for o in core.outcome[0]]


@pytest.mark.skipif(not LEARNED_AGENTS, reason="no shipped learned model for a lockstep fleet")
def test_onnx_inference_flies_the_default_flight(lockstep_run):
    default = lockstep_run(LEARNED, LEARNED_SEED, CONTAINER, LEARNED_AGENTS)
    proc, record, run_dir = lockstep_run(LEARNED, LEARNED_SEED, (*CONTAINER, "--inference", "onnx"),
                                         LEARNED_AGENTS)
    assert proc.returncode == 0, _explain(proc, run_dir)
    assert "inference onnx" in next((run_dir / "logs").glob("policy_*.log")).read_text()
    table = [line for line in proc.stdout.splitlines() if re.match(r"^uav\d+ ", line)]
    assert table and table == [line for line in default[0].stdout.splitlines() if re.match(r"^uav\d+ ", line)]
    assert record["outcomes"] == default[1]["outcomes"]


STRAY_PUBLISHER = """
import random, sys, time
import rclpy
from rclpy.parameter import Parameter
from geometry_msgs.msg import TwistStamped
from uav_msgs_py import incoming, outgoing, qos
rclpy.init()
node = rclpy.create_node(sys.argv[1], namespace=sys.argv[2],
                         parameter_overrides=[Parameter("use_sim_time", value=True)])
pub = node.create_publisher(TwistStamped, "/uav0/cmd_vel", qos.COMMAND)
rng = random.Random(0)
while True:  # random commands at 50 Hz, stamped on the sim clock as a policy's would be
    rclpy.spin_once(node, timeout_sec=0.0)
    now = node.get_clock().now().nanoseconds * 1e-9
    pub.publish(outgoing.to_msg(outgoing.command(now, (rng.uniform(-5, 5), rng.uniform(-5, 5)), "map")))
    time.sleep(0.02)
"""


def launch_beside(run_dir: Path, args: tuple[str, ...], node_name: str, namespace: str = "/",
                  timeout_s: float = 150.0) -> tuple[int, str, str]:
    """``launch_sim.sh`` with a process outside the plan, on the run's ROS domain, publishing
    random ``/uav0/cmd_vel`` at 50 Hz as node ``namespace/node_name``: (status, stdout, stderr)."""
    import subprocess
    import sys

    cmd = ["bash", str(ROOT / "scripts" / "launch_sim.sh"), "--run-dir", str(run_dir),
           "--timeout", str(timeout_s - 20), *args]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    stray = None
    try:
        head = []
        for line in proc.stdout:
            head.append(line)
            found = re.search(r"export (.*)$", line)
            if found:
                env = dict(os.environ)
                env.update(kv.split("=", 1) for kv in found.group(1).split())
                env = {k: v.strip("'") for k, v in env.items()}
                stray = subprocess.Popen([sys.executable, "-c", STRAY_PUBLISHER, node_name, namespace],
                                         env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
                break
        out, err = proc.communicate(timeout=timeout_s)
        return proc.returncode, "".join(head) + out, err
    finally:
        for p in (stray, proc):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()


def outcome_rows(stdout: str) -> list[str]:
    return [line for line in stdout.splitlines() if re.match(r"^uav\d+ ", line)]


def test_a_stray_cmd_vel_publisher_changes_nothing_and_is_refused(lockstep_run, tmp_path):
    seed = easy_seed("orca")
    clean = lockstep_run("orca", seed, SINGLE)
    args = ("--uavs", str(AGENTS), "--scenario", SCENARIO, "--policy", "orca", "--seed", str(seed),
            "--case", "random", "--lockstep", *SINGLE)
    rc, out, err = launch_beside(tmp_path, args, "teleop")
    assert rc == 0, (out, err)
    assert outcome_rows(out) and outcome_rows(out) == outcome_rows(clean[0].stdout), (out, clean[0].stdout)
    assert read_record(tmp_path / "record.json")["positions"] == clean[1]["positions"]
    refused = re.search(r"^uav-launch: /uav0/cmd_vel: refused (\d+) from /teleop", err, re.M)
    assert refused and int(refused.group(1)) > 10, err
    sim_log = (tmp_path / "logs" / "sim_world_node.log").read_text()
    assert "/uav0/cmd_vel: refused a command from /teleop: this UAV follows /uav0/policy_node only" in sim_log
    assert sim_log.count("refused a command") <= 20  # throttled


def test_a_second_publisher_claiming_to_be_the_policy_node_is_an_error(tmp_path):
    args = ("--uavs", "2", "--scenario", SCENARIO, "--policy", "orca", "--seed", str(FIRST_SEED),
            "--duration", "10", *SINGLE)
    rc, out, err = launch_beside(tmp_path, args, "policy_node", "/uav0")
    assert rc == 1, (out, err)
    assert re.search(r"^uav-launch: error: sim_world_node: /uav0/cmd_vel: two publishers named "
                     r"/uav0/policy_node command at once", err, re.M), err


def test_executables_resolve_like_ros2_run():
    from ament_index_python.packages import get_package_prefix

    expected = {}
    for setup in sorted(ROOT.glob("src/*/setup.py")):
        pkg = setup.parent.name
        expected[pkg] = re.findall(r"'([\w.-]+)\s*=\s*[\w.]+:[\w.]+'", setup.read_text())
    assert "sim_world_node" in expected["uav_sim_world"]
    assert {"uav-eval", "uav-train"} <= set(expected["uav_harness"])
    assert "cellular_node" in expected["uav_cellular_model"]
    assert "policy_node" in expected["uav_nav_policy"]
    for pkg, exes in expected.items():
        lib = Path(get_package_prefix(pkg)) / "lib" / pkg
        for exe in exes:
            path = Path(resolve_executable(pkg, exe))
            assert path.parent == lib and path.name == exe
            assert path.is_file() and os.access(path, os.X_OK)
            assert node_command(pkg, exe, ["-p", "a:=1"], use_ros2=False) == \
                [str(path), "--ros-args", "-p", "a:=1"]
            assert node_command(pkg, exe, [], use_ros2=True) == ["ros2", "run", pkg, exe]
    with pytest.raises(FileNotFoundError):
        resolve_executable("uav_sim_world", "no_such_node")
    with pytest.raises(FileNotFoundError):
        resolve_executable("no_such_package", "x")


FAKE_ROS2 = """#!/usr/bin/env python3
# Stand-in for the ros2 CLI: `ros2 run <pkg> <exe> [args]`, resolved as ros2run does; logs each call.
import os, sys
from uav_bringup.executables import resolve_executable
with open({calls!r}, "a") as f:
    f.write(" ".join(sys.argv[1:4]) + "\\n")
assert sys.argv[1] == "run", sys.argv
path = resolve_executable(sys.argv[2], sys.argv[3])
os.execv(path, [path] + sys.argv[4:])
"""


def test_launch_uses_ros2_run_when_available_in_realtime(tmp_path):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    calls = tmp_path / "calls.txt"
    fake = bin_dir / "ros2"
    fake.write_text(FAKE_ROS2.format(calls=str(calls)))
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    env_path = f"{bin_dir}{os.pathsep}{os.environ['PATH']}"
    run_dir = tmp_path / "run"
    params_file = tmp_path / "params.yaml"   # and --params-file reaches every node
    params_file.write_text("sim_world_node:\n  ros__parameters:\n    cmd_timeout: 0.75\n"
                           "/**:\n  ros__parameters:\n    sensing_range_m: 90.0\n")
    old = os.environ["PATH"]
    os.environ["PATH"] = env_path
    try:
        proc = launch(run_dir, "--uavs", "2", "--scenario", SCENARIO, "--policy", "orca",
                      "--seed", str(FIRST_SEED), "--rate-hz", "20", "--params-file", str(params_file))
    finally:
        os.environ["PATH"] = old
    assert proc.returncode == 0, _explain(proc, run_dir)
    assert "ros2 run" in proc.stdout
    assert sorted(calls.read_text().split("\n")[:-1]) == sorted(
        ["run uav_sim_world sim_world_node", "run uav_cellular_model cellular_node",
         "run uav_nav_policy policy_node", "run uav_nav_policy policy_node"])
    record = read_record(run_dir / "record.json")
    assert record["step_mode"] == "realtime" and record["steps"] > 5
    assert record["parameters"]["cmd_timeout"] == 0.75 and record["parameters"]["rate_hz"] == 20.0
    assert "sensing range 90 m" in (run_dir / "logs" / "policy_uav1.log").read_text()
    assert all(o != "flying" for o in record["outcomes"])
    # Realtime at 20 Hz: nearly every command arrived in its period.
    assert 0.8 * sum(record["cycles"]) <= sum(record["on_time_cycles"]) <= sum(record["cycles"]), (
        record["on_time_cycles"], record["cycles"])


def test_launch_fails_when_a_node_fails(tmp_path):
    proc = launch(tmp_path, "--uavs", "1", "--scenario", str(tmp_path / "missing.yaml"),
                  "--policy", "straight", timeout_s=90)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "failed" in proc.stderr or "exited early" in proc.stderr


# --- bad input ---------------------------------------------------------------------------------

def _bad_odometry(rng, now_s):
    from uav_msgs_py import outgoing

    def fresh():
        return outgoing.to_msg(outgoing.odometry("uav0", max(now_s(), 0.0), (100.0, 100.0), 50.0, 0.3, (1.0, 0.0)))

    spoilers = [
        lambda m: setattr(m.pose.pose.position, "x", math.nan),
        lambda m: setattr(m.pose.pose.position, "y", math.inf),
        lambda m: setattr(m.twist.twist.linear, "x", -math.inf),
        lambda m: setattr(m.pose.pose.orientation, "w", math.nan),
        lambda m: (setattr(m.pose.pose.orientation, "z", 0.0), setattr(m.pose.pose.orientation, "w", 0.0)),
        lambda m: setattr(m.header, "frame_id", "odom"),
        lambda m: setattr(m.header, "frame_id", ""),
        lambda m: setattr(m, "child_frame_id", "uav7/base_link"),
        lambda m: setattr(m, "child_frame_id", "camera"),
        lambda m: setattr(m.header.stamp, "sec", m.header.stamp.sec + 10_000),   # future
        lambda m: setattr(m.header.stamp, "sec", 2_000_000_000),                 # far future
        lambda m: (setattr(m.header.stamp, "sec", 0), setattr(m.header.stamp, "nanosec", 0))
        if now_s() > 5 else setattr(m.pose.pose.position, "x", math.nan),        # far past
    ]

    def make():
        msg = fresh()
        spoilers[rng.integers(len(spoilers))](msg)
        return msg

    return make


def test_policy_node_survives_bad_messages_and_keeps_publishing(tmp_path):
    import rclpy
    from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock
    from uav_interfaces.msg import FleetOutcomes, SinrMeasurement, UavOutcome

    from uav_msgs_py import incoming, outgoing, qos

    domain = Domain()
    procs = {}
    try:
        procs["sim"] = domain.node("uav_sim_world", "sim_world_node", [
            "-p", "uavs:=2", "-p", "rate_hz:=3.0", "-p", "step_mode:=realtime", "-p", "case:=swap",
            "-p", "seed:=2000001", "-p", "expect_subscribers:=2", "-p", "cmd_timeout:=fast",
            # a long flight that outlasts the fuzzing, and a simulator that stays up after it
            "-p", "disconnection_ends_flight:=false", "-p", "exit_when_done:=false",
            # '': the simulator follows any publisher, so the fuzzer's bad commands reach its parser
            "-p", "cmd_vel_commander:=''"],
            tmp_path / "sim.log")
        bad_params = ["-p", "use_sim_time:=true", "-p", "variant:=orca", "-p", "sync_timeout:=not-a-number",
                      "-p", "sensing_range_m:=-5.0", "-p", "online_sinr_learning:=maybe"]
        procs["uav0"] = domain.node("uav_nav_policy", "policy_node", ["-r", "__ns:=/uav0", *bad_params],
                                    tmp_path / "uav0.log")
        # uav1 in a container: its odometry (fuzzed too) goes through the shared subscription
        procs["uav1"] = domain.node("uav_nav_policy", "policy_container",
                                    ["-p", "uavs:=[1]", "-p", "executor:=events", *bad_params],
                                    tmp_path / "uav1.log")
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain.id)
        node = rclpy.create_node("fuzzer", context=context)
        good: list[float] = []

        def on_cmd(msg: TwistStamped):
            t = incoming.from_stamp(msg.header.stamp)
            v = msg.twist.linear
            if msg.header.frame_id == "map" and math.isfinite(v.x) and math.isfinite(v.y) and t < 1e6:
                good.append(t)

        node.create_subscription(TwistStamped, "/uav0/cmd_vel", on_cmd, qos.COMMAND)
        sim_clock = [0.0]
        node.create_subscription(Clock, "/clock",
                                 lambda m: sim_clock.__setitem__(0, incoming.from_stamp(m.clock)),
                                 qos.SENSOR_SUB)
        pubs = {name: node.create_publisher(t, topic, q) for name, t, topic, q in [
            ("odom0", Odometry, "/uav0/odom", qos.SENSOR_PUB),
            ("odom1", Odometry, "/uav1/odom", qos.SENSOR_PUB),
            ("cmd0", TwistStamped, "/uav0/cmd_vel", qos.COMMAND),
            ("sinr0", SinrMeasurement, "/uav0/sinr", qos.SENSOR_PUB),
            ("gbs", PoseArray, "/gbs", qos.LATCHED),
            ("goal0", PoseStamped, "/uav0/goal", qos.LATCHED),
            ("outcomes", FleetOutcomes, "/world/outcomes", qos.LATCHED)]}
        rng = np.random.default_rng(0)
        bad_odom = _bad_odometry(rng, lambda: sim_clock[0])

        def spin(seconds):
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.01, executor=executor)

        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + 60
        while sim_clock[0] <= 0 and time.monotonic() < deadline:   # the flight has started
            spin(0.2)
        assert sim_clock[0] > 0, "the simulator never started"
        first_good, first_clock = len(good), sim_clock[0]
        sent = 0
        fuzz_end = time.monotonic() + 5.0
        while time.monotonic() < fuzz_end:
            pubs["odom0"].publish(bad_odom())
            odom1 = bad_odom()
            odom1.child_frame_id = "uav1/base_link" if rng.random() < 0.5 else odom1.child_frame_id
            pubs["odom1"].publish(odom1)
            bad_cmd = outgoing.to_msg(outgoing.command(max(sim_clock[0], 0.0), (1.0, 0.0), "map"))
            choice = rng.integers(4)
            if choice == 0:
                bad_cmd.twist.linear.x = math.nan
            elif choice == 1:
                bad_cmd.header.frame_id = ["", "odom", "uav1/base_link", "base_link"][rng.integers(4)]
            elif choice == 2:
                bad_cmd.header.stamp.sec = 100_000_000
            else:
                bad_cmd.twist.linear.y = math.inf
            pubs["cmd0"].publish(bad_cmd)
            sinr = outgoing.to_msg(outgoing.sinr("uav0", sim_clock[0], 1.0, 0, (0, 0), -3, -2, 1, 0))
            sinr.sinr_db = [math.nan, math.inf, -math.inf, 1e300][rng.integers(4)]
            pubs["sinr0"].publish(sinr)
            bad_goal = outgoing.goal_msg(0.0, (math.nan, 1.0), 50.0)
            pubs["goal0"].publish(bad_goal)
            bad_gbs = outgoing.gbs_msg(0.0, np.array([[math.nan, 0.0]]), 32.0)
            pubs["gbs"].publish(bad_gbs)
            garbage = FleetOutcomes(uavs=[UavOutcome(ns="uav0", outcome=200)])
            pubs["outcomes"].publish(garbage)
            sent += 7
            spin(0.01)
        fuzz_clock = sim_clock[0] - first_clock
        spin(1.0)
        for name, p in procs.items():
            assert p.poll() is None, f"{name} died under bad input: {(tmp_path / f'{name}.log').read_text()[-3000:]}"
        answered = len(good) - first_good
        assert sent > 1000
        assert answered >= 10, f"only {answered} valid commands during the fuzzing"
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    finally:
        codes = {name: stop(p) for name, p in procs.items()}
        domain.close()
    logs = {name: (tmp_path / f"{name}.log").read_text() for name in procs}
    assert "ignored" in logs["uav0"] and "ignored" in logs["uav1"] and "ignored" in logs["sim"]
    assert "parameter sync_timeout" in logs["uav0"] and "parameter cmd_timeout" in logs["sim"]
    assert "falling back to the SINR prediction" in logs["uav0"]  # no cellular node here
    assert fuzz_clock >= 5 * 0.5, "the simulator stopped stepping under bad commands"
    assert all(code == 0 for code in codes.values()), codes


@pytest.mark.skipif(not LEARNED_AGENTS, reason="no shipped rltcw-sp weights")
def test_policy_nodes_learn_sinr_online(tmp_path):
    proc = launch(tmp_path, "--uavs", str(LEARNED_AGENTS), "--scenario", SCENARIO, "--policy", LEARNED,
                  "--seed", str(LEARNED_SEED), "--lockstep", "--online-sinr-learning", *CONTAINER)
    assert proc.returncode == 0, _explain(proc, tmp_path)
    log = "".join(p.read_text() for p in (tmp_path / "logs").glob("policy_*.log"))
    assert "online SINR learning" in log
    pairs = [int(n) for n in re.findall(r"online SINR learning: (\d+) pairs in D_w", log)]
    # every step's own measurement went into D_w (the refits themselves: test_online_sinr.py)
    assert pairs and max(pairs) >= 50, log[-3000:]
