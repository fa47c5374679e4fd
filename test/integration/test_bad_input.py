"""Bad parameters and files end every executable with one clear line and a non-zero exit.

For each node executable (``sim_world_node``, ``cellular_node``, ``policy_node``,
``policy_container``), ``scripts/launch_sim.sh``, ``uav-eval`` and ``uav-train``: an unknown
variant, a missing or corrupt model file, a scenario file with a bad field, a namespace that is
not ``uav<i>``, an unknown case kind, a negative rate or count. Each run must exit non-zero
without a traceback, its last stderr line must name the parameter or file, and (argparse's usage
lines aside) that line must be all it writes to stderr.
"""

from __future__ import annotations

import subprocess
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from ros_support import LAUNCH, Domain  # noqa: E402

from uav_bringup.executables import node_command, resolve_executable  # noqa: E402

BAD_FIELD = "extends: paper\nuav:\n  max_speed_mps: fast\n"
CORRUPT = b"not a model\x00\x01garbage"


@dataclass(frozen=True)
class Case:
    name: str
    argv: tuple[str, ...]     # {tmp} is the test's directory
    needle: str               # what the one line must name
    argparse: bool = False    # argparse's own error: usage lines come first


def _node(pkg: str, exe: str, *ros_args: str) -> tuple[str, ...]:
    return tuple(node_command(pkg, exe, list(ros_args), use_ros2=False))


POLICY = ("uav_nav_policy", "policy_node", "-r", "__ns:=/uav0")
CASES = [
    Case("policy: unknown variant", _node(*POLICY, "-p", "variant:=nope"), "parameter variant"),
    Case("policy: missing model", _node(*POLICY, "-p", "model:={tmp}/missing.pt"), "{tmp}/missing.pt"),
    Case("policy: corrupt model", _node(*POLICY, "-p", "model:={tmp}/corrupt.pt"), "{tmp}/corrupt.pt"),
    Case("policy: scenario with a bad field", _node(*POLICY, "-p", "scenario:={tmp}/bad.yaml"),
         "'uav.max_speed_mps'"),
    Case("policy: not a uav<i> namespace", _node("uav_nav_policy", "policy_node", "-r", "__ns:=/robot"),
         "'/robot'"),
    Case("container: negative UAV index", _node("uav_nav_policy", "policy_container", "-p", "uavs:=[-1]"),
         "parameter uavs"),
    Case("sim: scenario with a bad field", _node("uav_sim_world", "sim_world_node", "-p", "scenario:={tmp}/bad.yaml"),
         "{tmp}/bad.yaml: field 'uav.max_speed_mps'"),
    Case("sim: unknown case kind", _node("uav_sim_world", "sim_world_node", "-p", "case:=zigzag"), "parameter case"),
    Case("sim: negative rate", _node("uav_sim_world", "sim_world_node", "-p", "rate_hz:=-1.0"), "parameter rate_hz"),
    Case("sim: no UAVs", _node("uav_sim_world", "sim_world_node", "-p", "uavs:=0"), "parameter uavs"),
    Case("cellular: missing scenario file", _node("uav_cellular_model", "cellular_node",
                                                   "-p", "scenario:={tmp}/missing.yaml"), "{tmp}/missing.yaml"),
    Case("cellular: negative seed", _node("uav_cellular_model", "cellular_node", "-p", "seed:=-1"), "parameter seed"),
    Case("launch: unknown variant", ("bash", str(LAUNCH), "--uavs", "2", "--policy", "nope"), "parameter variant"),
    Case("launch: corrupt model", ("bash", str(LAUNCH), "--uavs", "2", "--model", "{tmp}/corrupt.pt"),
         "{tmp}/corrupt.pt"),
    Case("launch: scenario with a bad field", ("bash", str(LAUNCH), "--uavs", "2", "--scenario", "{tmp}/bad.yaml"),
         "{tmp}/bad.yaml: field 'uav.max_speed_mps'"),
    Case("launch: unknown case kind", ("bash", str(LAUNCH), "--uavs", "2", "--case", "zigzag"), "parameter case"),
    Case("launch: negative rate", ("bash", str(LAUNCH), "--uavs", "2", "--rate-hz", "-1"), "rate_hz"),
    Case("eval: unknown variant", ("uav-eval", "--policy", "nope", "--episodes", "1"), "'nope'"),
    Case("eval: corrupt model", ("uav-eval", "--policy", "rltcw-sp", "--model", "{tmp}/corrupt.pt",
                                 "--episodes", "1"), "{tmp}/corrupt.pt"),
    Case("eval: scenario with a bad field", ("uav-eval", "--scenario", "{tmp}/bad.yaml", "--episodes", "1"),
         "{tmp}/bad.yaml: field 'uav.max_speed_mps'"),
    Case("eval: unknown case kind", ("uav-eval", "--cases", "zigzag"), "--cases", argparse=True),
    Case("eval: negative batch", ("uav-eval", "--batch", "-1", "--episodes", "1"), "--batch"),
    Case("train: missing config", ("uav-train", "--config", "{tmp}/missing.yaml"), "{tmp}/missing.yaml"),
    Case("train: unknown variant", ("uav-train", "--config", "{tmp}/variant.yaml", "--out", "{tmp}/t1"),
         "field 'variant'"),
    Case("train: field of the wrong type", ("uav-train", "--config", "{tmp}/type.yaml", "--out", "{tmp}/t2"),
         "field 'agents'"),
    Case("train: corrupt warm-start model", ("uav-train", "--config", "{tmp}/init.yaml", "--out", "{tmp}/t3"),
         "{tmp}/corrupt.pt"),
    Case("train: negative episodes", ("uav-train", "--config", "{tmp}/variant.yaml", "--episodes", "-3"),
         "--episodes"),
]


def _files(tmp: Path) -> None:
    (tmp / "bad.yaml").write_text(BAD_FIELD)
    (tmp / "corrupt.pt").write_bytes(CORRUPT)
    (tmp / "variant.yaml").write_text("variant: nope\n")
    (tmp / "type.yaml").write_text("variant: rltcw-sp\nagents: two\n")
    (tmp / "init.yaml").write_text(f"variant: rltcw-sp\ninit_model: {tmp / 'corrupt.pt'}\n")


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Every case run once (two at a time), on a claimed domain so no node hears another run."""
    tmp = tmp_path_factory.mktemp("bad_input")
    _files(tmp)
    domain = Domain()
    env = dict(domain.env)

    def run(case: Case) -> subprocess.CompletedProcess:
        argv = [a.replace("{tmp}", str(tmp)) for a in case.argv]
        if argv[0] == "bash":
            argv += ["--quiet", "--run-dir", str(tmp / case.name.replace(" ", "_").replace(":", "")),
                     "--timeout", "60"]
        if argv[0] in ("uav-eval", "uav-train"):
            argv[0] = resolve_executable("uav_harness", argv[0])
        try:
            return subprocess.run(argv, capture_output=True, text=True, timeout=90, cwd=tmp, env=env)
        except subprocess.TimeoutExpired as exc:  # it did not refuse: kept running
            return subprocess.CompletedProcess(argv, 0, f"still running after {exc.timeout} s", "")

    try:
        with ThreadPoolExecutor(max_workers=2) as pool:
            done = dict(zip((c.name for c in CASES), pool.map(run, CASES)))
    finally:
        domain.close()
    return tmp, done


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_one_clear_line_and_a_non_zero_exit(case, results):
    tmp, done = results
    proc = done[case.name]
    output = proc.stdout + proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode != 0, output
    assert "Traceback" not in output, output
    assert lines and case.needle.replace("{tmp}", str(tmp)) in lines[-1], output
    if not case.argparse:
        assert len(lines) == 1, output
