"""A run's own ROS domain: a ROS_DOMAIN_ID claimed with a lock file, localhost-only discovery,
and the MAVLink ports that go with the domain, so concurrent runs and tests never meet."""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
from typing import IO

DOMAIN_RANGE = range(100, 230)
MAVLINK_PORT_BASE = 15000
"""Isolated runs' emulated vehicles: 15000 + 32 k for the k-th domain of DOMAIN_RANGE."""
MAVLINK_PORTS_PER_DOMAIN = 32


def lock_dir() -> Path:
    """Where the domain lock files live (``UAV_DOMAIN_LOCK_DIR``, default /tmp/uav_ros_domains)."""
    return Path(os.environ.get("UAV_DOMAIN_LOCK_DIR", "/tmp/uav_ros_domains"))


def claim_domain(preferred: int | None = None) -> tuple[int, IO]:
    """Claim a free ROS_DOMAIN_ID with an exclusive lock file; returns (domain_id, lock_file).

    The domain stays claimed while the returned file object is open (the lock dies with the
    process), so concurrent launches and tests never share a domain.
    """
    folder = lock_dir()
    folder.mkdir(parents=True, exist_ok=True)
    candidates = [preferred] if preferred is not None else list(DOMAIN_RANGE)
    start = os.getpid() % len(candidates)
    for k in range(len(candidates)):
        domain = candidates[(start + k) % len(candidates)]
        handle = open(folder / f"domain_{domain}.lock", "w")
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


def isolated_mavlink_port(domain: int) -> int:
    """The first emulated vehicle's UDP port of a run on ``domain`` (a range per domain)."""
    return MAVLINK_PORT_BASE + MAVLINK_PORTS_PER_DOMAIN * (domain - DOMAIN_RANGE.start)


def attach_line(env: dict) -> str:
    """The ``export`` line that puts another shell on this run's ROS domain and discovery."""
    names = ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS")
    return "export " + " ".join(f"{n}={env[n]!s}" if env[n] else f"{n}=''" for n in names if n in env)
