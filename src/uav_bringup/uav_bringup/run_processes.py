"""Find one launch run's processes from outside it (no rclpy): ``launch_sim.sh`` gives every
process of a run the run directory's private ``ROS_LOG_DIR``, so a test or a benchmark can
signal a node of its own run and never another's."""

from __future__ import annotations

from pathlib import Path


def pid_in_run(run_dir: Path, needle: str) -> int | None:
    """The pid of this run's process whose command line contains ``needle`` (None: none)."""
    marker = f"ROS_LOG_DIR={run_dir / 'ros_log'}".encode()
    for proc in Path("/proc").iterdir():
        try:
            if marker in (proc / "environ").read_bytes().split(b"\0") and \
                    needle.encode() in (proc / "cmdline").read_bytes():
                return int(proc.name)
        except (OSError, ValueError):
            continue
    return None
