"""Helpers for the MAVLink tests: free loopback UDP ports, the emulator as a real process, and a
pymavlink peer that waits for messages (real sockets, no mocks)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EMULATOR = [sys.executable, "-m", "uav_mavlink_bridge.emulator_cli"]


def free_udp_port() -> int:
    """A loopback UDP port nobody holds right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_emulator(args: list[str], log: Path, env: dict | None = None) -> subprocess.Popen:
    """The emulator executable's module in its own process group, output to ``log``."""
    out = open(log, "w")
    proc = subprocess.Popen(EMULATOR + args, stdout=out, stderr=subprocess.STDOUT, cwd=ROOT,
                            env={**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})},
                            start_new_session=True)
    out.close()
    return proc


class Peer:
    """A pymavlink connection that remembers the latest message of each type."""

    def __init__(self, url: str, source_system: int = 255, source_component: int = 191):
        from uav_mavlink_bridge.link import open_link

        self.conn = open_link(url, source_system, source_component)
        self.latest: dict[str, object] = {}
        self.counts: dict[str, int] = {}
        self.acks: list = []

    def pump(self, seconds: float, every=None) -> None:
        """Receive for ``seconds``, calling ``every()`` about every 50 ms (e.g. to stream set-points)."""
        end = time.monotonic() + seconds
        next_call = time.monotonic()
        while time.monotonic() < end:
            if every is not None and time.monotonic() >= next_call:
                every()
                next_call += 0.05
            msg = self.conn.recv_match(blocking=True, timeout=0.02)
            if msg is not None:
                self.note(msg)

    def note(self, msg) -> None:
        kind = msg.get_type()
        self.latest[kind] = msg
        self.counts[kind] = self.counts.get(kind, 0) + 1
        if kind == "COMMAND_ACK":
            self.acks.append(msg)

    def wait(self, predicate, timeout_s: float, every=None) -> bool:
        """Pump until ``predicate(self)`` holds (True) or ``timeout_s`` passes (False)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if predicate(self):
                return True
            self.pump(0.05, every)
        return predicate(self)

    def ack_for(self, command: int, timeout_s: float = 5.0, every=None):
        """The next COMMAND_ACK of ``command``."""
        self.acks.clear()
        self.wait(lambda p: any(a.command == command for a in p.acks), timeout_s, every)
        return next((a for a in self.acks if a.command == command), None)

    def close(self) -> None:
        self.conn.close()
