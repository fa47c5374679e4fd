"""Hold a CPU wake-up latency limit for as long as a run lasts (Linux PM QoS, no rclpy).

A process that writes a limit in microseconds to ``/dev/cpu_dma_latency`` keeps the CPUs out of
idle states slower to leave than that until it closes the file; at 0 an idle CPU polls instead of
halting. A node woken by a message then starts at once, on a CPU that did not halt since the last
step (docs/performance.md measures what that is worth here). It is the usual real-time Linux
setting (cyclictest holds it, tuned's latency-performance profile sets it) and costs power while
held. The device needs write access: root, or a udev rule that grants it.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import BinaryIO

DEVICE = Path("/dev/cpu_dma_latency")


class CpuLatencyError(RuntimeError):
    """The limit cannot be held: the device is missing or not writable (one line says which)."""


def hold_cpu_latency(limit_us: int, device: Path = DEVICE) -> BinaryIO:
    """Request ``limit_us`` on ``device``; the request lasts until the returned file is closed."""
    if limit_us < 0:
        raise CpuLatencyError(f"a CPU wake-up latency limit is >= 0 us, got {limit_us}")
    try:
        held = open(device, "wb", buffering=0)  # noqa: SIM115 - held open for the run's lifetime
    except OSError as exc:
        raise CpuLatencyError(f"cannot open {device} ({exc.strerror}): holding a CPU latency limit "
                              "needs write access to it (root, or a udev rule)") from exc
    try:
        held.write(struct.pack("=i", limit_us))
    except OSError as exc:
        held.close()
        raise CpuLatencyError(f"cannot write {device} ({exc.strerror})") from exc
    return held


def current_limit_us(device: Path = DEVICE) -> int:
    """The limit the kernel applies now (the smallest of all held requests)."""
    with open(device, "rb") as f:
        return struct.unpack("=i", f.read(4))[0]
