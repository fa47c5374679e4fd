"""Keep freed memory in the process's heap, so the batched core's large temporaries reuse pages.

A batched decision (256 episodes x 2 UAVs x 46 candidates) allocates and frees about 50 MB of
arrays of a few MB each. glibc maps each such block from the kernel on its own and returns it
when freed (or trims the heap's top), so every decision touched fresh zeroed pages again:
about 12,000 page faults a decision, a third of its time (docs/performance.md). Raising the mmap
threshold to glibc's maximum and the trim threshold above a step's temporaries keeps those pages
mapped: 23 faults a decision. Results are unchanged (the same arithmetic on the same values).
"""

from __future__ import annotations

import ctypes
import sys

M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
"""glibc's ``mallopt`` parameter numbers (malloc.h)."""
MMAP_THRESHOLD_BYTES = 32 << 20
"""Blocks up to this size come from the heap (glibc's maximum threshold on 64-bit)."""
TRIM_THRESHOLD_BYTES = 256 << 20
"""Free memory at the heap's top is given back to the kernel only beyond this much."""


def keep_freed_memory() -> bool:
    """Tune glibc's allocator as above for this process; False where it is not glibc (macOS,
    musl: nothing is changed there)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(
        mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES))
