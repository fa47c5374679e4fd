#!/usr/bin/env python3
"""Launch the ROS 2 stack: one sim_world_node, one cellular_node and N policy nodes.

Run through ``scripts/launch_sim.sh`` (which sets up the environment):

    scripts/launch_sim.sh --uavs 3 --scenario paper --policy orca --lockstep

Each node starts as ``ros2 run <pkg> <exe> --ros-args ...`` when a ``ros2`` command exists,
otherwise as the same executable resolved the way ``ros2 run`` resolves it: through
``ament_index_python``, ``<get_package_prefix(pkg)>/lib/<pkg>/<exe>``. Unless told otherwise
(``--domain-id``, ``--no-isolate``) the run isolates itself: its own ``ROS_DOMAIN_ID`` (claimed
with a lock file so concurrent runs never share one) and localhost-only discovery. Every node
logs to ``<run-dir>/logs/<node>.log``; the simulator writes ``<run-dir>/record.json``.

Which processes run, with which parameters, is the launch plan of ``uav_bringup.plan`` (the same
plan ``ros2 launch uav_bringup sim.launch.py`` uses). The run ends when every UAV has finished
(the simulator exits), on Ctrl-C, or after ``--timeout``; every child is then stopped (SIGINT,
then SIGTERM, then SIGKILL). A policy or cellular node that dies is restarted (``--respawn``, on
by default, at most ``--max-restarts`` times per node); its UAV holds meanwhile through the
simulator's command timeout. After a run in which a node was killed or restarted, the
shared-memory files that Fast DDS processes left when they died are removed
(``uav_bringup.dds_shm``, the rule of ``fastdds shm clean``). The per-UAV outcome table with
SR, CR, DR and AMT is printed, with the restarts. Exit status: 0 on a completed run, 1 if a node
failed (exited early without a restart left, or non-zero when stopped, other than a node still
starting, which SIGINT ends), 124 on timeout, 130 on Ctrl-C, 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import ctypes
import fcntl
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from uav_bringup.cpu_latency import CpuLatencyError, hold_cpu_latency
from uav_msgs_py.command_gate import CONFLICT_MARK
from uav_bringup.dds_shm import SHM_DIR, remove_stale_files
from uav_bringup.plan import (BACKENDS, CPU_AFFINITIES, LaunchConfig, NodeSpec, PlanError, available_cpus,
                              parse_assignment, plan)

ROOT = Path(__file__).resolve().parents[1]
DOMAIN_RANGE = range(100, 230)
LOCK_DIR = Path(os.environ.get("UAV_DOMAIN_LOCK_DIR", "/tmp/uav_ros_domains"))
STOP_GRACE_S = 5.0
WORLD_NODES = ("sim_world_node", "referee_node")
"""The node whose exit ends the run (it writes the run record)."""
MAVLINK_PORT = 14540          # PX4 SITL's first offboard port
MAVLINK_PORT_BASE = 15000     # isolated runs: 15000 + 32 k for the k-th domain of DOMAIN_RANGE
INTERRUPTED = 130             # the exit status on Ctrl-C (SIGINT) or SIGTERM


# --- isolation ---------------------------------------------------------------------------------

def claim_domain(preferred: int | None = None):
    """Claim a free ROS_DOMAIN_ID with an exclusive lock file; returns (domain_id, lock_file).

    The domain stays claimed while the returned file object is open (the lock dies with the
    process), so concurrent launches and tests never share a domain.
    """
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    candidates = [preferred] if preferred is not None else list(DOMAIN_RANGE)
    start = os.getpid() % len(candidates)
    for k in range(len(candidates)):
        domain = candidates[(start + k) % len(candidates)]
        handle = open(LOCK_DIR / f"domain_{domain}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        return domain, handle
    raise RuntimeError(f"no free ROS_DOMAIN_ID in {candidates[0]}..{candidates[-1]}")


def isolated_env(domain: int, base: dict | None = None) -> dict:
    """Environment for nodes on their own domain with localhost-only discovery."""
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_STATIC_PEERS"] = ""
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; the range above replaces it
    return env


# --- executables -------------------------------------------------------------------------------

def resolve_executable(package: str, executable: str) -> str:
    """``<prefix>/lib/<package>/<executable>`` found the way ``ros2 run`` finds it.

    As ros2run.api.get_executable_path: prefix = ament_index_python's get_package_prefix(package),
    then the one executable file of that name found walking ``<prefix>/lib/<package>`` (folders
    starting with a dot skipped).
    """
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        raise FileNotFoundError(f"package {package!r} not found in the ament index "
                                f"(AMENT_PREFIX_PATH={os.environ.get('AMENT_PREFIX_PATH', '')})") from None
    base = Path(prefix) / "lib" / package
    matches = []
    for dirpath, dirnames, filenames in os.walk(base):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        matches += [Path(dirpath) / f for f in sorted(filenames)
                    if f == executable and os.access(Path(dirpath) / f, os.X_OK)]
    if not matches:
        raise FileNotFoundError(f"no executable {executable!r} under {base}")
    if len(matches) > 1:
        raise FileNotFoundError(f"several executables {executable!r} under {base}: {matches}")
    return str(matches[0])


def node_command(package: str, executable: str, ros_args: list[str], use_ros2: bool | None = None) -> list[str]:
    """The command line that starts one node (``ros2 run`` if available)."""
    if use_ros2 is None:
        use_ros2 = shutil.which("ros2") is not None
    head = ["ros2", "run", package, executable] if use_ros2 else [resolve_executable(package, executable)]
    return head + (["--ros-args", *ros_args] if ros_args else [])


def spec_command(spec: NodeSpec, use_ros2: bool | None = None) -> list[str]:
    """The command line of one planned process (``ros2 run`` for nodes if available)."""
    if use_ros2 is None:
        use_ros2 = shutil.which("ros2") is not None
    head = (["ros2", "run", spec.package, spec.executable] if use_ros2 and spec.ros
            else [resolve_executable(spec.package, spec.executable)])
    return head + spec.ros_args()


def _die_with_parent() -> None:
    """preexec_fn: SIGTERM the child if the launcher dies (Linux prctl PR_SET_PDEATHSIG)."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)
    except OSError:
        pass


def _child_setup(cpus: tuple[int, ...]):
    """preexec_fn of a child: dies with the launcher, and runs on ``cpus`` (all if empty; a CPU
    gone offline since the plan was made leaves it unpinned rather than unstarted)."""
    def setup() -> None:
        _die_with_parent()
        if cpus:
            try:
                os.sched_setaffinity(0, cpus)
            except OSError:
                pass
    return setup


# --- processes ---------------------------------------------------------------------------------

@dataclass
class Child:
    name: str
    cmd: list[str]
    log: Path
    respawn: bool = False
    proc: subprocess.Popen | None = None
    rc: int | None = None
    restarts: list[tuple[float, int]] = field(default_factory=list)  # (wall s into the run, exit)
    killed: bool = False  # it did not stop when asked and was SIGKILLed
    cpus: tuple[int, ...] = ()  # its CPU affinity (the plan's NodeSpec.cpus); () = any

    def start(self, env: dict, cwd: Path) -> None:
        self.log.parent.mkdir(parents=True, exist_ok=True)
        out = open(self.log, "a" if self.restarts else "w")
        out.write("$ " + " ".join(self.cmd) + "\n")
        out.flush()
        self.proc = subprocess.Popen(self.cmd, stdout=out, stderr=subprocess.STDOUT, env=env,
                                     cwd=str(cwd), start_new_session=True,
                                     preexec_fn=_child_setup(self.cpus))
        out.close()

    def restart(self, env: dict, cwd: Path, at_s: float) -> None:
        """Start again after an exit (kept in ``restarts`` for the outcome table)."""
        self.restarts.append((at_s, self.rc))
        self.rc = None
        self.start(env, cwd)

    def poll(self) -> int | None:
        if self.rc is None and self.proc is not None:
            self.rc = self.proc.poll()
        return self.rc

    def signal(self, sig: int) -> None:
        if self.proc is not None and self.poll() is None:
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                pass


def stop_all(children: list[Child], grace_s: float = STOP_GRACE_S) -> None:
    """SIGINT every running child, then SIGTERM, then SIGKILL the ones that do not exit."""
    for sig, wait in ((signal.SIGINT, grace_s), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
        running = [c for c in children if c.poll() is None]
        if not running:
            return
        if sig == signal.SIGKILL:  # ask for stack traces (node_main registers SIGUSR1) first
            for c in running:
                c.signal(signal.SIGUSR1)
                c.killed = True
            time.sleep(0.5)
        for c in running:
            c.signal(sig)
        end = time.monotonic() + wait
        while time.monotonic() < end and any(c.poll() is None for c in running):
            time.sleep(0.05)


# --- the stack ---------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="launch_sim.sh", description=__doc__.split("\n\n")[0])
    p.add_argument("--uavs", type=int, required=True, help="number of UAVs (uav0..uav<N-1>)")
    p.add_argument("--scenario", default="paper", help="scenario name or YAML path")
    p.add_argument("--policy", default="rltcw-sp", help="policy variant of every policy node")
    p.add_argument("--model", default="", help="model file for learned variants ('' = shipped)")
    p.add_argument("--seed", type=int, default=2_000_000, help="case seed (as uav-eval --seed)")
    p.add_argument("--case", default="random", help="case kind: random, swap or circle")
    p.add_argument("--lockstep", action="store_true", help="deterministic lockstep stepping")
    p.add_argument("--rate-hz", type=float, default=None,
                   help="realtime steps per second (default: the --params-file's, else 10)")
    p.add_argument("--cmd-timeout", type=float, default=None,
                   help="command timeout, sim s (default: the --params-file's, else 0.5)")
    p.add_argument("--online-sinr-learning", action="store_true", help="policy nodes learn SINR online")
    p.add_argument("--inference", default="",
                   help="what runs the policy nodes' networks: numpy, onnx (onnxruntime) or torch "
                        "(default: the --params-file's, else numpy)")
    p.add_argument("--container", type=int, default=0, metavar="K",
                   help="host K policy nodes per process (policy_container); 0: one process each")
    p.add_argument("--executor", choices=("single", "events"), default="events",
                   help="rclpy executor of every node process: events (rclpy's EventsExecutor, "
                        "about half the per-message cost, default) or single (SingleThreadedExecutor)")
    p.add_argument("--cpu-affinity", choices=CPU_AFFINITIES, default="auto",
                   help="pin processes to this launcher's CPUs in turn: all (every process, in start "
                        "order), policies (the policy processes; the rest float), none, or auto "
                        "(default: all with one process per policy node, policies with --container)")
    p.add_argument("--cpu-dma-latency", type=int, default=None, metavar="US",
                   help="hold the CPUs' wake-up latency at most US microseconds while the run lasts "
                        "(/dev/cpu_dma_latency, Linux PM QoS; 0: idle CPUs poll instead of halting; "
                        "costs power, needs write access: root or a udev rule)")
    p.add_argument("--params-file", default="", help="ROS parameters file passed to every node")
    p.add_argument("--sim-param", action="append", default=[], metavar="NAME:=VALUE",
                   help="extra sim_world_node parameter (repeatable)")
    p.add_argument("--policy-param", action="append", default=[], metavar="NAME:=VALUE",
                   help="extra policy node parameter (repeatable)")
    p.add_argument("--run-dir", default="", help="logs and record go here (default runs/<time>)")
    p.add_argument("--domain-id", type=int, default=None, help="use this ROS_DOMAIN_ID")
    p.add_argument("--no-isolate", action="store_true",
                   help="keep the caller's ROS_DOMAIN_ID and discovery settings")
    p.add_argument("--timeout", type=float, default=900.0, help="stop and fail after this many s")
    p.add_argument("--no-cellular", action="store_true", help="do not start the cellular node")
    p.add_argument("--backend", choices=BACKENDS, default="sim",
                   help="sim: the world simulator; mavlink: one MAVLink bridge per UAV (to emulated "
                        "vehicles, or real ones with --vehicle-url) and a referee judging outcomes")
    p.add_argument("--vehicle-url", action="append", default=[], metavar="URL",
                   help="mavlink backend: one vehicle's MAVLink URL per UAV, in order (default: "
                        "start an emulated vehicle per UAV on loopback UDP)")
    p.add_argument("--mavlink-port", type=int, default=0, metavar="PORT",
                   help="mavlink backend, emulated vehicles: UAV i talks on loopback UDP PORT + i "
                        "(default: a range of the run's own, from its ROS domain)")
    p.add_argument("--emulator-arg", action="append", default=[], metavar="OPTION",
                   help="mavlink backend: an option for every emulated vehicle, e.g. --emulator-arg=--tau=0.1")
    p.add_argument("--record", default="", metavar="DIR",
                   help="record every topic into a rosbag2 (MCAP) bag in DIR")
    p.add_argument("--record-topics", default="", metavar="REGEX", help="with --record: only these topics")
    p.add_argument("--respawn", action=argparse.BooleanOptionalAction, default=True,
                   help="restart a policy or cellular node that dies (default on)")
    p.add_argument("--max-restarts", type=int, default=3, help="restarts allowed per node")
    p.add_argument("--loop", action="store_true",
                   help="fly the next case (seed + 1) whenever every UAV has finished; stop after "
                        "--duration (a long run)")
    p.add_argument("--duration", type=float, default=0.0,
                   help="stop the run (exit 0) after this many s; 0: when the flight ends")
    p.add_argument("--quiet", action="store_true", help="print only the outcome table")
    return p


def launch_config(args: argparse.Namespace, run_dir: Path) -> LaunchConfig:
    """The launch plan's configuration from the command line; PlanError for a bad argument."""
    return LaunchConfig(
        uavs=args.uavs, scenario=args.scenario, policy=args.policy, model=args.model, seed=args.seed,
        case=args.case, lockstep=args.lockstep, rate_hz=args.rate_hz,
        cmd_timeout=args.cmd_timeout, online_sinr_learning=args.online_sinr_learning,
        inference=args.inference,
        container=args.container, executor=args.executor, cpu_affinity=args.cpu_affinity,
        cpus=available_cpus(), params_file=args.params_file,
        sim_params=dict(parse_assignment(a) for a in args.sim_param),
        policy_params=dict(parse_assignment(a) for a in args.policy_param),
        cellular=not args.no_cellular, record=args.record, record_topics=args.record_topics,
        backend=args.backend, vehicle_urls=tuple(args.vehicle_url), respawn=args.respawn,
        run_record=str(run_dir / "record.json"), loop=args.loop,
        mavlink_port=args.mavlink_port or MAVLINK_PORT, emulator_args=tuple(args.emulator_arg))


def stack(args: argparse.Namespace, run_dir: Path, use_ros2: bool | None = None) -> list[Child]:
    """The children of one run, in start order (the launch plan as command lines)."""
    specs = plan(launch_config(args, run_dir))
    return [Child(spec.name, spec_command(spec, use_ros2), run_dir / "logs" / f"{spec.name}.log",
                  spec.respawn, cpus=spec.cpus) for spec in specs]


def run(args: argparse.Namespace, on_started=None) -> int:
    """Start the stack, wait for the end, stop every child, print the table; the exit status."""
    run_dir = Path(args.run_dir or ROOT / "runs" / time.strftime("%Y%m%d-%H%M%S")).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    say = (lambda *a: None) if args.quiet else (lambda *a: print("launch_sim:", *a, flush=True))
    lock = None
    env = dict(os.environ)
    if not args.no_isolate:
        domain, lock = claim_domain(args.domain_id)
        env = isolated_env(domain, env)
        # emulated vehicles' UDP ports: a range per claimed domain, so concurrent runs never meet
        args.mavlink_port = args.mavlink_port or MAVLINK_PORT_BASE + 32 * (domain - DOMAIN_RANGE.start)
    elif args.domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(args.domain_id)
    env.setdefault("PYTHONUNBUFFERED", "1")
    env.setdefault("OMP_NUM_THREADS", "1")
    # Fast DDS: write samples in the publishing thread. Measured here (2 cores): a publish to one
    # subscriber costs p50 65 us / p90 90 us, against 160 us / 815 us handed to the asynchronous
    # writer thread (its wake-ups compete with the nodes for the cores).
    env.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "SYNCHRONOUS")
    env["ROS_LOG_DIR"] = str(run_dir / "ros_log")
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    try:
        children = stack(args, run_dir)
        latency_hold = None if args.cpu_dma_latency is None else hold_cpu_latency(args.cpu_dma_latency)
    except (FileNotFoundError, PlanError, CpuLatencyError) as exc:
        option = "--cpu-dma-latency: " if isinstance(exc, CpuLatencyError) else ""
        print(f"launch_sim: error: {option}{exc}", file=sys.stderr)
        if lock is not None:
            lock.close()  # the domain is free again for a caller that runs on (bench_ros.py)
        return 2
    say(f"run dir {run_dir}, {'ros2 run' if shutil.which('ros2') else 'ament index executables'}; "
        "to attach ros2 bag, RViz or Foxglove from another shell:")
    say("  " + attach_line(env))
    if latency_hold is not None:
        say(f"CPU wake-up latency held at {args.cpu_dma_latency} us ({latency_hold.name}) while the run lasts")

    interrupted = []

    def on_signal(signum, _frame):
        interrupted.append(signum)

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    status = 0
    world = next(c for c in children if c.name in WORLD_NODES)
    try:
        for c in children:
            c.start(env, run_dir)
        if on_started is not None:
            on_started(children)
        started = time.monotonic()
        deadline = started + args.timeout
        while True:
            if interrupted:
                say("interrupted: stopping every node")
                status = INTERRUPTED
                break
            if args.duration and time.monotonic() - started > args.duration:
                say(f"{args.duration:g} s flown: stopping every node")
                break
            if time.monotonic() > deadline:
                print(f"launch_sim: timeout after {args.timeout:g} s: stopping every node", file=sys.stderr)
                status = 124
                break
            if world.poll() is not None:
                if world.rc != 0:
                    print(f"launch_sim: {world.name} failed (exit {world.rc}){refusal(world)}; "
                          f"see {world.log}", file=sys.stderr)
                    status = 1
                break
            dead = [c for c in children if c is not world and c.poll() is not None]
            told = set()  # the same refusal from several nodes is said once
            for c in dead:
                if c.respawn and c.rc != REFUSED and len(c.restarts) < args.max_restarts:
                    at = time.monotonic() - started
                    print(f"launch_sim: {c.name} exited (exit {c.rc}) at {at:.1f} s; restarting it "
                          f"({len(c.restarts) + 1} of {args.max_restarts})", file=sys.stderr, flush=True)
                    c.restart(env, run_dir, at)
                else:
                    why = refusal(c)
                    if not why or refusal_reason(why) not in told:
                        print(f"launch_sim: {c.name} exited early (exit {c.rc}){why}; see {c.log}",
                              file=sys.stderr)
                    told.add(refusal_reason(why))
                    status = 1
            if status:
                break
            time.sleep(0.1)
    finally:
        # the recorder last, so the bag has everything the others sent until they stopped
        stop_all([c for c in children if c.name != "flight_recorder"])
        stop_all(children)
        for s, handler in old.items():
            signal.signal(s, handler)
        if latency_hold is not None:
            latency_hold.close()
    if any(c.rc == -signal.SIGKILL or c.restarts for c in children):
        # a node killed or crashed (restarted) left its Fast DDS shared-memory files behind
        removed, freed = remove_stale_files()
        if removed:
            say(f"removed {removed} shared-memory files ({freed / 2**20:.1f} MiB) that Fast DDS "
                f"processes which died left in {SHM_DIR}")
    for c in children:
        if c.killed and world.rc == 0 and status == 0:
            # The flight ended and its record is complete; the node hung in its teardown (seen
            # now and then inside rclpy's destroy_node, stack in its log): say so, do not fail.
            print(f"launch_sim: warning: {c.name} did not stop when asked and was killed after the "
                  f"flight; see the stacks in {c.log}", file=sys.stderr)
        elif c.rc == -signal.SIGINT and status == 0:
            # Python ends of an unhandled SIGINT by re-raising it: the node was still importing or
            # starting (a restart just before the flight ended), before rclpy handles the signal.
            print(f"launch_sim: {c.name} was stopped while it was still starting; see {c.log}",
                  file=sys.stderr)
        elif c.rc not in (0, None) and status == 0:
            print(f"launch_sim: {c.name} exited with {c.rc} when stopped; see {c.log}", file=sys.stderr)
            status = 1
    record_path = run_dir / "record.json"
    if record_path.is_file():
        from uav_sim_world.run_record import outcome_table, read_record, write_record

        record = read_record(record_path)
        if world.rc not in (0, None):
            print(f"launch_sim: {world.name} did not finish the flight: its last record "
                  f"(step {record['steps']}) follows", file=sys.stderr)
        record["policy"] = args.policy
        record["restarts"] = [{"node": c.name, "at_s": at, "exit": rc}
                              for c in children for at, rc in c.restarts]
        write_record(record_path, record)
        print(outcome_table(record), flush=True)
        for topic, by in record.get("command_refusals", {}).items():
            refused = ", ".join(f"{n} from {name}" for name, n in sorted(by.items()))
            print(f"launch_sim: {topic}: refused {refused} (not the plan's commander)", file=sys.stderr)
    elif status == 0:
        print("launch_sim: the simulator wrote no record", file=sys.stderr)
        status = 1
    for conflict in command_conflicts(children):
        print(f"launch_sim: error: {conflict}", file=sys.stderr)
        status = status or 1
    if lock is not None:
        lock.close()
    return status


def command_conflicts(children: list[Child]) -> list[str]:
    """The conflicts the nodes logged: a second publisher claiming to be a UAV's commander."""
    found = []
    for c in children:
        if c.log.is_file():
            found += [f"{c.name}: {line.split(CONFLICT_MARK, 1)[1].strip()}"
                      for line in c.log.read_text(errors="replace").splitlines() if CONFLICT_MARK in line]
    return found


REFUSED = 2
"""A node's exit status when it refuses to start (a bad parameter or file, one line saying which):
not restarted, since it would refuse again."""


def refusal(child: Child) -> str:
    """``': <why>'`` from the last line of a child that refused to start, else ``''``."""
    if child.rc != REFUSED:
        return ""
    lines = [line.strip() for line in child.log.read_text(errors="replace").splitlines() if line.strip()]
    return f": {lines[-1]}" if lines else ""


def refusal_reason(why: str) -> str:
    """A refusal without the node's own prefix (``cellular_node: error: `` or ``policy_node:
    parameter scenario: ``): the same bad file refused by several nodes reads the same."""
    return re.sub(r"^: \S+: (error: |parameter \S+: )?", "", why)


def attach_line(env: dict) -> str:
    """The ``export`` line that puts another shell on this run's ROS domain and discovery."""
    names = ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS")
    return "export " + " ".join(f"{n}={env[n]!s}" if env[n] else f"{n}=''" for n in names if n in env)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.max_restarts < 0 or args.duration < 0:
        print("launch_sim: error: --max-restarts and --duration must be >= 0", file=sys.stderr)
        return 2
    if args.loop and not args.duration:
        print("launch_sim: error: --loop needs --duration (it never ends by itself)", file=sys.stderr)
        return 2
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
