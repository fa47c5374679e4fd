"""The launcher running real processes (the plan itself: test/unit/test_launch_plan.py).

- a child runs on the CPUs its spec names; ``uav-launch`` flies from outside the checkout, and
  an environment that points at no install gives one line saying what to source;
- ``kill -9`` of one policy node mid-flight (realtime): the launcher restarts it, exits 0, and
  the table shows every UAV's outcome and the restart; a killed simulator fails the run;
- ``--cpu-dma-latency``: the PM QoS request is held on the real device while open and released on
  close; one that cannot be held ends the launch with one line, before any node starts;
- Fast DDS shared-memory files of dead processes are found by their free locks and removed (the
  files of a live or just-created segment, and what is not Fast DDS's, are kept); the killed
  node's are removed at the end of the kill -9 run;
- the shipped parameters file names declared parameters at their defaults, and rcl applies it.
"""

from __future__ import annotations

import fcntl
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ros_support import LAUNCH, ROOT

from uav_bringup.cpu_latency import DEVICE, CpuLatencyError, current_limit_us, hold_cpu_latency
from uav_bringup.dds_shm import remove_stale_files, stale_files
from uav_bringup.processes import Child, pid_in_run


def test_a_child_runs_on_the_cpus_its_spec_names(tmp_path):
    cpu = max(os.sched_getaffinity(0))
    probe = "import os; print('affinity', sorted(os.sched_getaffinity(0)))"
    child = Child("probe", [sys.executable, "-c", probe], tmp_path / "probe.log", cpus=(cpu,))
    child.start(dict(os.environ), tmp_path)
    assert child.proc.wait(30) == 0
    assert f"affinity [{cpu}]" in (tmp_path / "probe.log").read_text()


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
    record = read_run_record(run_dir)
    assert [r["node"] for r in record["restarts"]] == ["policy_uav1"]
    assert record["held_steps"][1] > 0   # it held while its node was down
    log = (run_dir / "logs" / "policy_uav1.log").read_text()
    assert log.count("variant rltcw-sp") == 2  # the restarted node started again
    # on a Fast DDS participant ID of its own: one past the run's first start (a log per child)
    first_start = len(list((run_dir / "logs").glob("*.log")))
    assert [f.name for f in (run_dir / "fastdds").iterdir()] == [f"policy_uav1_participant_{first_start}.xml"]
    # the killed process's Fast DDS segment is gone with it
    assert re.search(r"^uav-launch: removed [1-9]\d* shared-memory files \([\d.]+ MiB\) that Fast DDS "
                     r"processes which died left in /dev/shm$", out, re.M), out


def read_run_record(run_dir: Path) -> dict:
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


def test_a_loop_run_flies_case_after_case_until_its_duration(tmp_path):
    from ros_support import launch

    proc = launch(tmp_path, "--uavs", "2", "--policy", "orca", "--lockstep", "--loop",
                  "--duration", "20", "--seed", "2000000", timeout_s=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    record = read_run_record(tmp_path)
    seeds = [e["seed"] for e in record["episodes"]]
    assert len(seeds) >= 2 and seeds == list(range(2_000_000, 2_000_000 + len(seeds)))
    assert record["seed"] == seeds[-1] + 1        # the case in flight when it stopped
    assert re.search(rf"^loop: {len(seeds)} finished cases, {2 * len(seeds)} flights: SR ", proc.stdout, re.M)
    log = (tmp_path / "logs" / "policy_uav0.log").read_text()
    # every case after the first is a new mission; the stop may come before the last one's goal
    assert log.count("a new mission") in (len(seeds) - 1, len(seeds))


def test_a_dead_simulator_fails_the_run_with_the_table_of_what_was_known(tmp_path):
    run_dir = tmp_path / "run"
    rc, out = _launch_and_kill(    # the record is written at the start, so there is one to show
        run_dir, ["--uavs", "2", "--policy", "orca", "--case", "circle", "--rate-hz", "10", "--timeout", "120"],
        lambda: (run_dir / "record.json").is_file(), "sim_world_node", timeout_s=60)
    assert rc == 1, out
    assert "sim_world_node failed (exit -9)" in out and "did not finish the flight: its last record" in out, out
    for j in range(2):
        assert re.search(rf"^uav{j} +(flying|success|collision|disconnection|stuck) ", out, re.M), out
