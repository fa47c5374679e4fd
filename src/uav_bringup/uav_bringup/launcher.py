"""One run of the stack: the launch plan's processes started, supervised, restarted and stopped,
and the run's outcome table (what ``uav-launch`` does; no rclpy).

Unless told otherwise (``domain_id``, ``isolate=False``) the run isolates itself: its own
``ROS_DOMAIN_ID`` (claimed with a lock file, so concurrent runs never share one) and
localhost-only discovery. Every node logs to ``<run-dir>/logs/<node>.log``; the simulator writes
``<run-dir>/record.json``. The run ends when every UAV has finished (the simulator exits), on
Ctrl-C, or after ``timeout``; every child is then stopped (SIGINT, then SIGTERM, then SIGKILL).
A policy or cellular node that dies is restarted (``respawn``, at most ``max_restarts`` times per
node), on a Fast DDS participant ID of its own (``dds_participants``); its UAV holds meanwhile
through the simulator's command timeout. After a run in which a
node was killed or restarted, the shared-memory files that Fast DDS processes left when they died
are removed (``uav_bringup.dds_shm``). The per-UAV outcome table with SR, CR, DR and AMT is
printed, with the restarts.
"""

from __future__ import annotations

import os
import signal
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

from uav_bringup.cpu_latency import CpuLatencyError, hold_cpu_latency
from uav_bringup.dds_participants import ParticipantIds, respawn_environment
from uav_bringup.dds_shm import SHM_DIR, remove_stale_files
from uav_bringup.executables import has_ros2_command, spec_command
from uav_bringup.isolation import attach_line, claim_domain, isolated_env, isolated_mavlink_port
from uav_bringup.options import OptionError, option
from uav_bringup.plan import LaunchConfig, available_cpus, plan
from uav_bringup.processes import REFUSED, Child, refusal_reason, stop_all
from uav_msgs_py.command_gate import CONFLICT_MARK

FASTDDS_PROFILES = Path(__file__).with_name("fastdds_profiles.xml")
"""Fast DDS defaults of the children: quick discovery and heartbeats, so a restarted node commands
its UAV sooner (the file says what and why)."""
WORLD_NODES = ("sim_world_node", "referee_node")
"""The node whose exit ends the run (it writes the run record)."""
RECORDER = "flight_recorder"
INTERRUPTED = 130
"""The exit status on Ctrl-C (SIGINT) or SIGTERM."""
TIMED_OUT = 124


@dataclass(frozen=True)
class LauncherOptions:
    """How the launcher runs the plan (not part of the plan itself)."""

    run_dir: str = option("", "logs and record go here (default ./runs/<time>)", metavar="DIR")
    domain_id: int | None = option(None, "use this ROS_DOMAIN_ID", kind="int", metavar="ID")
    isolate: bool = option(True, "a ROS domain of the run's own with localhost-only discovery "
                           "(--no-isolate: keep the caller's domain and discovery settings)")
    timeout: float = option(900.0, "stop and fail after this many s", metavar="S")
    max_restarts: int = option(3, "restarts allowed per node", metavar="N")
    duration: float = option(0.0, "stop the run (exit 0) after this many s; 0: when the flight ends "
                             "(needed with --loop)", metavar="S")
    cpu_dma_latency: int | None = option(None, "hold the CPUs' wake-up latency at most US "
                                         "microseconds while the run lasts (/dev/cpu_dma_latency, "
                                         "Linux PM QoS; 0: idle CPUs poll instead of halting; needs "
                                         "write access: root or a udev rule)", kind="int", metavar="US")
    quiet: bool = option(False, "print only the outcome table")

    def check(self, config: LaunchConfig) -> None:
        """Raise OptionError naming the first option out of range."""
        if self.max_restarts < 0 or self.duration < 0:
            raise OptionError("--max-restarts and --duration must be >= 0")
        if config.loop and not self.duration:
            raise OptionError("--loop needs --duration (it never ends by itself)")


def children(config: LaunchConfig, run_dir: Path, use_ros2: bool | None = None) -> list[Child]:
    """The children of one run, in start order (the launch plan as command lines)."""
    return [Child(spec.name, spec_command(spec, use_ros2), run_dir / "logs" / f"{spec.name}.log",
                  spec.respawn, cpus=spec.cpus) for spec in plan(config)]


def run_environment(run_dir: Path, domain: int | None, isolate: bool) -> dict:
    """The children's environment: the run's domain, its own ROS log folder, one BLAS thread."""
    env = isolated_env(domain) if isolate else dict(os.environ)
    if not isolate and domain is not None:
        env["ROS_DOMAIN_ID"] = str(domain)
    env.setdefault("PYTHONUNBUFFERED", "1")
    env.setdefault("OMP_NUM_THREADS", "1")
    # Fast DDS: write samples in the publishing thread. Measured here (2 cores): a publish to one
    # subscriber costs p50 65 us / p90 90 us, against 160 us / 815 us handed to the asynchronous
    # writer thread (its wake-ups compete with the nodes for the cores).
    env.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "SYNCHRONOUS")
    env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILES))  # quick rediscovery
    env["ROS_LOG_DIR"] = str(run_dir / "ros_log")
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    return env


def _error(text: str) -> None:
    print(f"uav-launch: {text}", file=sys.stderr, flush=True)


def run(config: LaunchConfig, options: LauncherOptions = LauncherOptions(),
        on_started: Callable[[list[Child]], None] | None = None) -> int:
    """Start the stack, wait for the end, stop every child, print the table; the exit status
    (0 completed, 1 a node failed, 2 bad options, 124 timeout, 130 interrupted)."""
    run_dir = Path(options.run_dir or Path.cwd() / "runs" / time.strftime("%Y%m%d-%H%M%S")).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    say = (lambda *a: None) if options.quiet else (lambda *a: print("uav-launch:", *a, flush=True))
    lock, domain = None, options.domain_id
    try:
        options.check(config)
        if options.isolate:
            domain, lock = claim_domain(options.domain_id)
            if config.backend == "mavlink" and not config.mavlink_port:
                # emulated vehicles' UDP ports: a range per claimed domain, so concurrent runs never meet
                config = replace(config, mavlink_port=isolated_mavlink_port(domain))
        config = replace(config, cpus=config.cpus or available_cpus(),
                         run_record=config.run_record or str(run_dir / "record.json"))
        env = run_environment(run_dir, domain, options.isolate)
        kids = children(config, run_dir)
        latency_hold = None if options.cpu_dma_latency is None else hold_cpu_latency(options.cpu_dma_latency)
    except (FileNotFoundError, OptionError, CpuLatencyError) as exc:
        _error(f"error: {'--cpu-dma-latency: ' if isinstance(exc, CpuLatencyError) else ''}{exc}")
        if lock is not None:
            lock.close()  # the domain is free again for a caller that runs on (bench_ros.py)
        return 2
    say(f"run dir {run_dir}, {'ros2 run' if has_ros2_command() else 'ament index executables'}; "
        "to attach ros2 bag, RViz or Foxglove from another shell:")
    say("  " + attach_line(env))
    if latency_hold is not None:
        say(f"CPU wake-up latency held at {options.cpu_dma_latency} us ({latency_hold.name}) while the run lasts")
    try:
        status = supervise(kids, env, run_dir, options, say, on_started)
    finally:
        if latency_hold is not None:
            latency_hold.close()
    status = report(kids, config, run_dir, status, say)
    if lock is not None:
        lock.close()
    return status


def supervise(kids: list[Child], env: dict, run_dir: Path, options: LauncherOptions, say,
              on_started=None) -> int:
    """Start the children, restart the ones that die, until the world node exits, Ctrl-C, the
    duration or the timeout; then stop them all (the recorder last). The status so far."""
    interrupted = []

    def on_signal(signum, _frame):
        interrupted.append(signum)

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    status = 0
    world = next(c for c in kids if c.name in WORLD_NODES)
    ids = ParticipantIds(first_start=len(kids))
    try:
        for c in kids:
            c.start(env, run_dir)
        if on_started is not None:
            on_started(kids)
        started = time.monotonic()
        deadline = started + options.timeout
        while True:
            if interrupted:
                say("interrupted: stopping every node")
                status = INTERRUPTED
                break
            if options.duration and time.monotonic() - started > options.duration:
                say(f"{options.duration:g} s flown: stopping every node")
                break
            if time.monotonic() > deadline:
                _error(f"timeout after {options.timeout:g} s: stopping every node")
                status = TIMED_OUT
                break
            if world.poll() is not None:
                if world.rc != 0:
                    _error(f"{world.name} failed (exit {world.rc}){world.refusal()}; see {world.log}")
                    status = 1
                break
            status = _respawn_or_fail([c for c in kids if c is not world and c.poll() is not None],
                                      env, run_dir, options.max_restarts, time.monotonic() - started, ids)
            if status:
                break
            time.sleep(0.1)
    finally:
        # the recorder last, so the bag has everything the others sent until they stopped
        stop_all([c for c in kids if c.name != RECORDER])
        stop_all(kids)
        for s, handler in old.items():
            signal.signal(s, handler)
    return status


def _respawn_or_fail(dead: list[Child], env: dict, run_dir: Path, max_restarts: int, at: float,
                     ids: ParticipantIds) -> int:
    """Restart each dead child that may be, on a participant ID of its own (``dds_participants``);
    1 if one may not (its refusal said once), else 0."""
    status, told = 0, set()  # the same refusal from several nodes is said once
    for c in dead:
        if c.respawn and c.rc != REFUSED and len(c.restarts) < max_restarts:
            _error(f"{c.name} exited (exit {c.rc}) at {at:.1f} s; restarting it "
                   f"({len(c.restarts) + 1} of {max_restarts})")
            c.restart(respawn_environment(env, FASTDDS_PROFILES, ids, run_dir / "fastdds", c.name),
                      run_dir, at)
            continue
        why = c.refusal()
        if not why or refusal_reason(why) not in told:
            _error(f"{c.name} exited early (exit {c.rc}){why}; see {c.log}")
        told.add(refusal_reason(why))
        status = 1
    return status


def report(kids: list[Child], config: LaunchConfig, run_dir: Path, status: int, say) -> int:
    """Clean up after dead processes, say how each child ended, print the outcome table from the
    run record (with the restarts); the final status."""
    world = next(c for c in kids if c.name in WORLD_NODES)
    if any(c.rc == -signal.SIGKILL or c.restarts for c in kids):
        # a node killed or crashed (restarted) left its Fast DDS shared-memory files behind
        removed, freed = remove_stale_files()
        if removed:
            say(f"removed {removed} shared-memory files ({freed / 2**20:.1f} MiB) that Fast DDS "
                f"processes which died left in {SHM_DIR}")
    for c in kids:
        if c.killed and world.rc == 0 and status == 0:
            # The flight ended and its record is complete; the node hung in its teardown (seen
            # now and then inside rclpy's destroy_node, stack in its log): say so, do not fail.
            _error(f"warning: {c.name} did not stop when asked and was killed after the flight; "
                   f"see the stacks in {c.log}")
        elif c.rc == -signal.SIGINT and status == 0:
            # Python ends of an unhandled SIGINT by re-raising it: the node was still importing or
            # starting (a restart just before the flight ended), before rclpy handles the signal.
            _error(f"{c.name} was stopped while it was still starting; see {c.log}")
        elif c.rc not in (0, None) and status == 0:
            _error(f"{c.name} exited with {c.rc} when stopped; see {c.log}")
            status = 1
    record_path = Path(config.run_record)
    if record_path.is_file():
        from uav_sim_world.run_record import outcome_table, read_record, write_record

        record = read_record(record_path)
        if world.rc not in (0, None):
            _error(f"{world.name} did not finish the flight: its last record (step {record['steps']}) follows")
        record["policy"] = config.policy
        record["restarts"] = [{"node": c.name, "at_s": at, "exit": rc} for c in kids for at, rc in c.restarts]
        write_record(record_path, record)
        print(outcome_table(record), flush=True)
        for topic, by in record.get("command_refusals", {}).items():
            refused = ", ".join(f"{n} from {name}" for name, n in sorted(by.items()))
            _error(f"{topic}: refused {refused} (not the plan's commander)")
    elif status == 0:
        _error("the simulator wrote no record")
        status = 1
    for conflict in command_conflicts(kids):
        _error(f"error: {conflict}")
        status = status or 1
    return status


def command_conflicts(kids: list[Child]) -> list[str]:
    """The conflicts the nodes logged: a second publisher claiming to be a UAV's commander."""
    found = []
    for c in kids:
        if c.log.is_file():
            found += [f"{c.name}: {line.split(CONFLICT_MARK, 1)[1].strip()}"
                      for line in c.log.read_text(errors="replace").splitlines() if CONFLICT_MARK in line]
    return found
