"""What every command-line tool's ``main(argv) -> int`` shares (no rclpy): argparse that returns
its exit status instead of raising, and the one-line ``PROG: error: ...`` exit."""

from __future__ import annotations

import argparse
import sys


def parse_args(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace | int:
    """The parsed arguments, or the exit status where argparse has printed usage, help or an
    error (so tests call ``main`` and read its status)."""
    try:
        return parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code) if isinstance(exc.code, int) else 2


def fail(prog: str, message: str, status: int = 2) -> int:
    """Print ``PROG: error: MESSAGE`` to stderr and return ``status``."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    return status
