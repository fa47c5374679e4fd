"""The ``main`` every node executable shares (ROS-dependent): init, spin, clean exit codes.

Exit status: 0 after SIGINT / SIGTERM (rclpy's signal handlers shut the context down) or when
``done()`` becomes true; 2 when a node refuses to start (it raises ``SystemExit`` with a message,
printed to stderr); 1 for anything unexpected (with the traceback).
"""

from __future__ import annotations

import sys
import time
import traceback
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node


def run_nodes(build: Callable[[], list[Node]], argv: list[str] | None = None,
              done: Callable[[], bool] | None = None, linger_s: float = 0.0) -> int:
    """Create the nodes ``build()`` returns, spin them in one executor until shutdown or ``done()``.

    After ``done()`` the nodes keep spinning for ``linger_s`` seconds (so latched or last
    messages reach their subscribers) before the process exits.
    """
    rclpy.init(args=sys.argv if argv is None else argv)
    nodes: list[Node] = []
    code = 0
    try:
        nodes = build()
        executor = SingleThreadedExecutor()
        for node in nodes:
            executor.add_node(node)
        while rclpy.ok() and not (done is not None and done()):
            executor.spin_once(timeout_sec=0.1)
        end = time.monotonic() + linger_s
        while rclpy.ok() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    except SystemExit as exc:
        if isinstance(exc.code, str):
            print(exc.code, file=sys.stderr)
            code = 2
        else:
            code = exc.code or 0
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    except Exception:  # noqa: BLE001 - report, and fail the process
        traceback.print_exc()
        code = 1
    finally:
        for node in nodes:
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001 - shutting down anyway
                pass
        rclpy.try_shutdown()
    return code
