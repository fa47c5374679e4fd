"""Helpers for the tests that run real ROS 2 processes (real DDS between processes).

Every test claims its own ROS_DOMAIN_ID through the same lock-file allocator uav-launch uses,
with localhost-only discovery, so concurrent tests and runs never hear each other. Every process
is started with a hard timeout.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

from uav_bringup.executables import node_command
from uav_bringup.isolation import claim_domain, isolated_env

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / "scripts" / "launch_sim.sh"
LEARNED = "rltcw-sp"


def learned_variant(agents: int) -> str | None:
    """``rltcw-sp`` if the registry has it and its shipped model for ``agents`` UAVs loads."""
    from uav_nav_policy.policies.registry import make_policy, policy_names

    if LEARNED not in policy_names():
        return None
    try:
        make_policy(LEARNED, agents=agents)
    except Exception:  # noqa: BLE001 - not trained / not shipped yet
        return None
    return LEARNED


def learned_fleet(preferred: int = 3) -> int | None:
    """The largest fleet size <= ``preferred`` (at least 2) the shipped rltcw-sp weights serve."""
    for agents in range(preferred, 1, -1):
        if learned_variant(agents):
            return agents
    return None


def launch(run_dir: Path, *args: str, timeout_s: float = 150.0) -> subprocess.CompletedProcess:
    """Run scripts/launch_sim.sh with a hard timeout; output captured."""
    cmd = ["bash", str(LAUNCH), "--run-dir", str(run_dir), "--timeout", str(timeout_s - 20), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, cwd=ROOT)


class Domain:
    """A claimed ROS_DOMAIN_ID and the environment for processes on it."""

    def __init__(self):
        self.id, self._lock = claim_domain()
        self.env = isolated_env(self.id)
        self.env["PYTHONUNBUFFERED"] = "1"
        self.env["RCUTILS_COLORIZED_OUTPUT"] = "0"

    def node(self, package: str, executable: str, ros_args: list[str], log: Path) -> subprocess.Popen:
        cmd = node_command(package, executable, ros_args)
        out = open(log, "w")
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=self.env,
                                start_new_session=True)
        out.close()
        return proc

    def close(self):
        self._lock.close()


def stop(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    """SIGINT a node and return its exit status (SIGKILL if it does not stop in time)."""
    if proc.poll() is None:
        os.killpg(proc.pid, 2)
        try:
            return proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, 9)
            proc.wait()
            return -9
    return proc.returncode
