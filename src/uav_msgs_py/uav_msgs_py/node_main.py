"""The ``main`` every node executable shares (ROS-dependent): init, spin, clean exit codes.

Exit status: 0 after SIGINT / SIGTERM (rclpy's signal handlers shut the context down) or when
``done()`` becomes true; 2 when a node refuses to start (it raises ``SystemExit`` with a message,
printed to stderr); 1 for anything unexpected (with the traceback).
"""

from __future__ import annotations

import ctypes
import faulthandler
import functools
import gc
import os
import signal
import sys
import threading
import time
import traceback
from pathlib import Path
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from uav_msgs_py.executors import DEFAULT_EXECUTOR, EXECUTORS


def make_executor(kind: str):
    """``single``: rclpy's SingleThreadedExecutor; ``events``: rclpy's EventsExecutor
    (rclpy.experimental in Jazzy: the same callbacks, dispatched from an event queue instead of
    a wait set rebuilt on every wake-up, so far less overhead per message)."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    return SingleThreadedExecutor()


def run_nodes(build: Callable[[], list[Node]], argv: list[str] | None = None,
              done: Callable[[], bool] | None = None, linger_s: float = 0.0,
              hard_exit: bool | None = None) -> int:
    """Create the nodes ``build()`` returns, spin them in one executor until shutdown or ``done()``.

    The executor is the one the first node's ``executor`` parameter names (``events``, the
    default, or ``single``; see ``declare_executor``). After ``done()`` the nodes keep spinning
    for ``linger_s`` seconds (so latched or last messages reach their subscribers) before the
    process exits.

    ``hard_exit`` (default: when ``argv`` is None, i.e. called as a process's main) ends the
    process right after the nodes and the context are shut down, with output flushed, without
    Python's interpreter teardown: with torch loaded that teardown can take seconds of CPU, which
    dozens of nodes stopping together on two cores turn into a stop timeout.
    """
    # `kill -USR1 <pid>` prints every thread's stack to the log (uav-launch does it to a node
    # that does not stop in time, before killing it).
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    guard_clock()
    rclpy.init(args=sys.argv if argv is None else argv)
    nodes: list[Node] = []
    executor = None
    code = 0
    # The start-up objects (torch, the models, the messages' types) are never freed: out of the
    # collector's sight, a full collection takes 0.002 ms instead of 75 ms (a policy node).
    freeze_start_up_objects()  # the imports' objects, before the nodes appear in the graph
    try:
        nodes = build()
        freeze_start_up_objects()  # the nodes' own: a short pass, as the imports' are frozen
        kind = nodes[0].get_parameter("executor").value if nodes[0].has_parameter("executor") else DEFAULT_EXECUTOR
        executor = make_executor(kind)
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
    except RuntimeError as exc:
        # A SIGINT/SIGTERM that shuts the context down while spin_once waits can surface as a
        # RuntimeError from the wait set ("Unable to convert call argument ...", seen now and
        # then under load): a requested stop, not a failure. Anything else is one.
        if rclpy.ok():
            traceback.print_exc()
            code = 1
        else:
            print(f"shutdown: the executor stopped with {exc!r} after the context was shut down",
                  file=sys.stderr)
    except Exception:  # noqa: BLE001 - report, and fail the process
        traceback.print_exc()
        code = 1
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        for node in nodes:  # what each node refused or warned about, counted exactly
            throttle = getattr(node, "throttle", None)
            if throttle is not None and throttle.counts:
                line = f"throttled reports at exit: {throttle.summary()}"
                if node.context.ok():
                    node.get_logger().info(line)
                else:  # SIGINT shut the context down: the logger could not reach /rosout
                    print(f"[INFO] [{node.get_logger().name}]: {line}", file=sys.stderr, flush=True)
        _tear_down(nodes, DESTROY_TIMEOUT_S)
    if hard_exit is None:
        hard_exit = argv is None
    if hard_exit:
        sys.stdout.flush()
        sys.stderr.flush()
        try:
            ctypes.CDLL(None).fflush(None)  # C stdio: rcutils writes the console log there
        except OSError:
            pass
        os._exit(code)
    return code


def freeze_start_up_objects() -> None:
    """Collect, then move every object left into the collector's permanent generation. Run once
    before the nodes are built and once after: a node is in the ROS graph (and a simulator may
    start the flight) as soon as it is built, and a full pass over the imports' objects then
    took 0.1-0.6 s on two cores shared by eight policy processes doing the same."""
    gc.collect()
    gc.freeze()


def guard_clock() -> None:
    """Make rclpy's sim-time source drop a ``/clock`` message it cannot represent (negative
    seconds, nanoseconds >= 1e9) with a throttled warning: rclpy's own callback raises
    ValueError from inside the executor, so one such message would kill any use_sim_time node."""
    from rclpy.time_source import TimeSource

    original = TimeSource.clock_callback
    if getattr(original, "guarded", False):
        return
    from uav_msgs_py.validation import Throttle

    throttle = Throttle(rclpy.logging.get_logger("clock_guard").warning)

    def clock_callback(self, msg) -> None:
        if msg.clock.sec < 0 or msg.clock.nanosec >= 1_000_000_000:
            throttle.report("clock", f"/clock: ignored: invalid time {msg.clock.sec} s "
                                     f"{msg.clock.nanosec} ns")
            return
        original(self, msg)

    clock_callback.guarded = True
    TimeSource.clock_callback = clock_callback


DESTROY_TIMEOUT_S = 2.0
"""How long a process waits for its nodes to be destroyed before it exits anyway."""


def _tear_down(nodes: list[Node], timeout_s: float) -> None:
    """Destroy the nodes and shut rclpy down, giving up after ``timeout_s``: at shutdown rclpy's
    destroy_node can wait for ever in ``destroy_when_not_in_use`` (seen now and then under load),
    and the launcher then had to SIGKILL the process, which it reports as a failed node."""
    def tear_down() -> None:
        for node in nodes:
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001 - shutting down anyway
                pass
        rclpy.try_shutdown()

    worker = threading.Thread(target=tear_down, name="tear-down", daemon=True)
    worker.start()
    worker.join(timeout_s)
    if worker.is_alive():
        print(f"shutdown: nodes not destroyed within {timeout_s:g} s; exiting anyway", file=sys.stderr)


def process_age_s() -> float:
    """Seconds since this process started (Linux; NaN where that cannot be read): how long a
    (re)started node took to do something, measured from its real start, imports included. The
    start is read from /proc once; the boot-time clock (what /proc/uptime counts) is read after."""
    start_s = _process_start_s()
    return time.clock_gettime(time.CLOCK_BOOTTIME) - start_s if start_s is not None else float("nan")


@functools.lru_cache(maxsize=1)
def _process_start_s() -> float | None:
    """When this process started, s on the boot-time clock (/proc/self/stat's start time)."""
    try:
        start_ticks = float(Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[19])
        return start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def clock_now_s(node: Node) -> float:
    """The node clock's time in s (sim time under ``use_sim_time``), as ``get_clock().now()``
    reads it but without building a ``Time`` (half the cost; nodes read it for every message)."""
    clock = node.get_clock()
    with clock.handle:
        return clock.handle.get_now().nanoseconds / 1e9


def declare_executor(node: Node) -> str:
    """Declare the ``executor`` parameter (read by ``run_nodes``) on a process's first node."""
    from uav_msgs_py import params

    return params.declare(node, "executor", DEFAULT_EXECUTOR, "events (rclpy's EventsExecutor) | single",
                          params.one_of(*EXECUTORS))


ODOMETRY_TYPE = "nav_msgs/msg/Odometry"


def uav_odometry_topics(node: Node) -> dict[int, str]:
    """The ``/uav<i>/odom`` topics of type Odometry in the ROS graph, by UAV index: how nodes find
    the fleet without being given a list of peers."""
    from uav_msgs_py import topics

    names = [name for name, types in node.get_topic_names_and_types() if ODOMETRY_TYPE in types]
    return topics.uav_topics_in(names, topics.ODOM)


class ScanBackoff:
    """When a node scans the ROS graph again: every ``period_s`` while scans find something new,
    then at an interval that doubles up to ``max_period_s`` while they find nothing. A scan
    (``get_topic_names_and_types``) costs a policy node 0.4-0.7 ms of CPU; at a fixed 0.5 s eight
    of them and the cellular node spent about 1 ms of every 0.1 s control cycle re-reading a
    settled fleet. The node's timer ticks every ``period_s`` and asks ``due()``."""

    def __init__(self, period_s: float, max_period_s: float,
                 clock: Callable[[], float] = time.monotonic):
        self.period_s = period_s
        self.max_period_s = max(max_period_s, period_s)
        self.interval_s = period_s
        self.clock = clock
        self.next_s = -float("inf")

    def due(self) -> bool:
        """Whether this tick scans (half a tick early counts: the timer's own jitter)."""
        return self.clock() >= self.next_s - self.period_s / 2

    def scanned(self, found: int, known: int) -> None:
        """A scan ran and found ``found`` new things, ``known`` in all now: the scans stay at
        ``period_s`` while they find something or nothing is known yet."""
        fast = found > 0 or known == 0
        self.interval_s = self.period_s if fast else min(2 * self.interval_s, self.max_period_s)
        self.next_s = self.clock() + self.interval_s


def declare_scan_backoff(node: Node, period_s: float, what: str) -> ScanBackoff:
    """Declare ``discovery_period`` and ``discovery_period_max`` on ``node`` (scans for ``what``)."""
    from uav_msgs_py import params

    period = params.declare(node, "discovery_period", period_s,
                            f"wall s between ROS graph scans for {what} while the graph changes",
                            params.positive)
    longest = params.declare(node, "discovery_period_max", DISCOVERY_PERIOD_MAX_S,
                             "wall s the scans slow down to while they find nothing new",
                             params.positive)
    return ScanBackoff(period, longest)


def declare_stamp_window(node: Node, what: str) -> tuple[float, float]:
    """Declare ``max_future`` and ``max_age`` on ``node``, the window ``validation.check_stamp``
    accepts ``what`` in; returns their values."""
    from uav_msgs_py import params
    from uav_msgs_py.validation import MAX_AGE_S, MAX_FUTURE_S

    future = params.declare(node, "max_future", MAX_FUTURE_S,
                            f"s: {what} stamped further ahead of the node clock is refused", params.positive)
    age = params.declare(node, "max_age", MAX_AGE_S,
                         f"s: {what} stamped longer ago (node clock) is refused", params.positive)
    return future, age


DISCOVERY_PERIOD_MAX_S = 4.0
"""A UAV that joins a settled fleet is found within this long (the scans speed up again then)."""
