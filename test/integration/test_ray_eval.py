"""``uav-eval --workers``: Ray tasks fly contiguous shares of the cases, and the metrics equal
the one-process run's bit for bit, because every episode flies alone whatever its batch."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.policies.registry import make_policy
from uav_sim_world.cases import CaseGenerator
from uav_harness import harness_policies  # noqa: F401  (oracle)
from uav_harness.evaluate import run_policy
from uav_harness.ray_eval import SHARES_PER_FLYER, shares

BIN = Path(sys.executable).parent
SCENARIO = load_scenario("paper")


@pytest.mark.parametrize("count,workers,batch", [(400, 2, 256), (500, 2, 256), (7, 3, 2), (3, 8, 256),
                                                 (1000, 2, 100)])
def test_shares_cover_the_cases_in_order_within_the_batch(count, workers, batch):
    parts = shares(count, workers, batch)
    assert parts[0][0] == 0 and parts[-1][1] == count
    assert all(a[1] == b[0] for a, b in zip(parts, parts[1:]))
    sizes = [b - a for a, b in parts]
    assert max(sizes) <= batch and max(sizes) - min(sizes) <= 1
    assert len(parts) >= min(workers * SHARES_PER_FLYER, count)


@pytest.mark.parametrize("policy", ["rltcw-sp", "oracle", "orca"])
def test_an_episode_flies_the_same_whatever_batch_it_is_in(policy):
    cases = CaseGenerator(SCENARIO).make_many("random", 5, 2_000_000, 12)
    whole, cut = (run_policy(SCENARIO, make_policy(policy, agents=5), cases, batch_size=b) for b in (12, 5))
    for key in ("outcome", "end_time", "straight_time", "min_separation"):
        assert np.array_equal(getattr(whole, key), getattr(cut, key)), key


def _eval(tmp_path: Path, *extra: str) -> dict:
    out = tmp_path / f"eval{len(list(tmp_path.iterdir()))}.json"
    proc = subprocess.run([str(BIN / "uav-eval"), "--policy", "rltcw-sp", "--agents", "3", "--episodes", "30",
                           "--batch", "16", "--no-progress", "--json", str(out), *extra],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    document = json.loads(out.read_text())
    document.pop("wall_time_s")
    return document


def test_two_ray_workers_give_the_one_process_metrics(tmp_path):
    assert _eval(tmp_path, "--workers", "2") == _eval(tmp_path)


def test_online_learning_refuses_workers():
    proc = subprocess.run([str(BIN / "uav-eval"), "--online-sinr", "--workers", "2", "--episodes", "4"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "--online-sinr" in proc.stderr and "Traceback" not in proc.stderr
