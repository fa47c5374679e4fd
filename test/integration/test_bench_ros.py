"""``scripts/bench_ros.py`` over the real stack: Ctrl-C stops the benchmark, not only the episode
in flight, and the summary covers the episodes flown to their end (exit status 130)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from ros_support import ROOT


def test_ctrl_c_stops_the_benchmark_and_summarises_the_episodes_flown(tmp_path):
    cmd = [sys.executable, str(ROOT / "scripts" / "bench_ros.py"), "--uavs", "2", "--policy", "straight",
           "--case", "swap", "--episodes", "3", "--run-dir", str(tmp_path)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT,
                            start_new_session=True)
    try:
        second = tmp_path / "n2-c0-e1" / "logs" / "sim_world_node.log"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (second.is_file() and "waiting" in second.read_text()):
            time.sleep(0.2)
        assert second.is_file(), "the second episode never started"
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal sends: the whole group
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, out
    assert "bench_ros: interrupted in episode 1; the summary covers the 1 episode(s) before it" in out, out
    assert "episode 0: exit 0" in out and "episode 1: exit" not in out, out
    assert "1 episode(s) of paper/swap" in out, out
    assert not (tmp_path / "n2-c0-e2").exists()
