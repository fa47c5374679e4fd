"""A run's child processes: started in their own session, pinned to their CPUs, dying with the
launcher, restarted, stopped in stages; and how a test finds one of a run's processes."""

from __future__ import annotations

import ctypes
import os
import re
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

STOP_GRACE_S = 5.0
REFUSED = 2
"""A node's exit status when it refuses to start (a bad parameter or file, one line saying which):
not restarted, since it would refuse again."""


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


@dataclass
class Child:
    """One process of a run, its log, and its restarts."""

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

    def refusal(self) -> str:
        """``': <why>'`` from the last line of a child that refused to start, else ``''``."""
        if self.rc != REFUSED:
            return ""
        lines = [line.strip() for line in self.log.read_text(errors="replace").splitlines() if line.strip()]
        return f": {lines[-1]}" if lines else ""


def refusal_reason(why: str) -> str:
    """A refusal without the node's own prefix (``cellular_node: error: `` or ``policy_node:
    parameter scenario: ``): the same bad file refused by several nodes reads the same."""
    return re.sub(r"^: \S+: (error: |parameter \S+: )?", "", why)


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


def pid_in_run(run_dir: Path, needle: str) -> int | None:
    """The pid of this run's process whose command line contains ``needle`` (None: none).

    The launcher gives every process of a run the run directory's private ``ROS_LOG_DIR``, so a
    test or a benchmark can signal a node of its own run and never another's (no rclpy)."""
    marker = f"ROS_LOG_DIR={run_dir / 'ros_log'}".encode()
    for proc in Path("/proc").iterdir():
        try:
            if marker in (proc / "environ").read_bytes().split(b"\0") and \
                    needle.encode() in (proc / "cmdline").read_bytes():
                return int(proc.name)
        except (OSError, ValueError):
            continue
    return None
