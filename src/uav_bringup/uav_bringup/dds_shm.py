"""Find and remove the shared-memory files Fast DDS processes leave behind when they die (no rclpy).

Fast DDS's shared-memory transport keeps each participant's segment and each listening port as
files in ``/dev/shm``, with a lock file (``_el``, or ``_sl`` for a port) that every live user
holds locked. A process killed with SIGKILL, or one that crashes, never removes its files, so a
fleet restarted often (``--respawn``, ``kill -9`` tests) fills the tmpfs. A file whose lock can be
taken has no live user left: the rule of eProsima's ``fastdds shm clean``, applied here only to
lock files older than ``min_age_s``, so that a process that has just created its lock file and
not yet locked it is never touched.
"""

from __future__ import annotations

import fcntl
import os
import re
import time
from pathlib import Path

SHM_DIR = Path("/dev/shm")
SEGMENT_LOCK = re.compile(r"^fastrtps_[0-9a-z]{16}_el$")
PORT_LOCK = re.compile(r"^fastrtps_port\d{1,5}_(el|sl)$")
MIN_AGE_S = 2.0


def _unused(lock: Path) -> bool:
    """Whether nobody holds ``lock``: taking it for an instant tells (opened without creating it;
    one gone meanwhile counts as in use, its owner is removing it)."""
    try:
        with open(lock, "rb") as f:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    return True


def stale_files(directory: Path = SHM_DIR, min_age_s: float = MIN_AGE_S) -> list[Path]:
    """The files of every Fast DDS segment and port in ``directory`` that no live process uses."""
    try:
        names = set(os.listdir(directory))
    except OSError:
        return []
    now = time.time()
    out: list[Path] = []
    for name in sorted(names):
        port = PORT_LOCK.match(name)
        if not (port or SEGMENT_LOCK.match(name)):
            continue
        lock = directory / name
        try:
            old = now - lock.stat().st_mtime >= min_age_s
        except OSError:
            continue
        if not old or not _unused(lock):
            continue
        base = name[:-3]
        related = [base, name] + ([f"sem.{base}_mutex"] if port else [])
        out += [directory / n for n in related if n in names]
    return out


def remove_stale_files(directory: Path = SHM_DIR, min_age_s: float = MIN_AGE_S) -> tuple[int, int]:
    """Remove ``stale_files``; returns (files removed, bytes freed). Files another user owns, or
    that went meanwhile, are skipped."""
    removed = freed = 0
    for path in stale_files(directory, min_age_s):
        try:
            size = path.stat().st_size
            path.unlink()
        except OSError:
            continue
        removed, freed = removed + 1, freed + size
    return removed, freed
