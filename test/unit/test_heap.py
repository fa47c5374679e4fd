"""The batched tools keep freed memory in the heap: their large temporaries stop page-faulting."""

import subprocess
import sys

import pytest

STEPS = """
import resource, numpy as np
from uav_msgs_py.heap import keep_freed_memory
kept = {keep}
if kept:
    assert keep_freed_memory()
def step():  # a batched decision's pattern: several MB-sized temporaries alive at once, then freed
    parts = [np.ones(500_000) * k for k in range(8)]
    return sum(float(p[0]) for p in parts)
step()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    step()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def faults_in_steps(keep: bool) -> int:
    done = subprocess.run([sys.executable, "-c", STEPS.format(keep=keep)], capture_output=True,
                          text=True, timeout=60, check=True)
    return int(done.stdout.split()[-1])


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator")
def test_kept_freed_memory_serves_repeated_temporaries_without_page_faults():
    default, kept = faults_in_steps(False), faults_in_steps(True)
    assert kept < 100, kept  # 20 steps x 8 arrays of 4 MB: about 156,000 page faults if each is mapped afresh
    assert kept < default, (kept, default)
