#!/usr/bin/env python3
"""Fuzz every subscribed topic of the ROS nodes in a live realtime flight, over real DDS.

    python scripts/fuzz_nodes.py --per-topic 10000 --seed 0 --json out/fuzz.json

Starts one flight as real processes on a claimed ROS_DOMAIN_ID: ``sim_world_node`` (2 UAVs,
realtime), ``cellular_node``, a ``policy_node`` for ``uav0`` and a ``policy_container`` hosting
``uav1`` (its odometry goes through the shared subscription). A fuzzer node in this process
publishes ``--per-topic`` generated messages on each topic some node subscribes to, mixed into
the flight: NaN, inf, huge values, wrong frames, zero quaternions, empty or mismatched arrays,
missing or garbled key/values, negative, far-past and far-future stamps, and duplicated and
reordered copies of the real messages it hears. Every generator is seeded (``--seed``). The
fuzzer is not a UAV's commander: the simulator and the bridges refuse its ``cmd_vel`` at the
command gate, before reading it (``uav_msgs_py.command_gate``; the commander's own bad commands
are fuzzed in test_ros_stack).

``--backend mavlink`` flies the same fuzz over ``uav-launch --backend mavlink`` instead: two
emulated vehicles behind their MAVLink bridges, judged by the referee (which subscribes to the
odometry, SINR and origins), with the cellular and policy nodes; the bridges read ``cmd_vel``.

Printed (and written with ``--json``): messages sent per topic and kind, each node's count of
reports per throttle key at exit (every refused message counts, logged or suppressed), the log
lines each node wrote about refused input, tracebacks (must be 0), exit codes and the flight's
outcomes. Exit status 0 when no node crashed or printed a traceback and the flight finished.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import re
import subprocess
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Callable

import numpy as np

from uav_bringup.executables import node_command
from uav_bringup.isolation import claim_domain, isolated_env, isolated_mavlink_port

ROOT = Path(__file__).resolve().parents[1]

HUGE = 1e300
CASE_SEED = 2_000_006
"""A 2-UAV swap case both UAVs of the shipped rltcw-sp networks win over ROS without fuzz (25 s
of flight): what they should still do under it."""
MAVLINK_CASE = ("random", 2_000_000)
"""The ``autopilot`` case ``test_mavlink_backend.py`` flies on both backends (it completes there)."""
TOPICS = ("/uav0/odom", "/uav1/odom", "/uav0/cmd_vel", "/uav1/cmd_vel", "/uav0/goal", "/uav0/sinr",
          "/uav1/sinr", "/gbs", "/world/outcomes", "/uav0/odom_origin", "/clock")
"""What the nodes subscribe to: odometry (policies as own and peer, cellular), commands (sim),
goal, SINR, GBSs, outcomes and odom origins (policies, cellular for origins), /clock (every
use_sim_time node's time source)."""
SUMMARY_RE = re.compile(r"throttled reports at exit: (.*)$")
SUMMARY_ITEM_RE = re.compile(r"(.+?) (\d+)(?:, |$)")
REFUSED_RE = re.compile(r"ignored|refused")


class Fuzzer:
    """Builds bad (or duplicated / reordered) messages per topic from the real ones it hears."""

    def __init__(self, node, seed: int):
        from geometry_msgs.msg import PoseArray, PoseStamped, TransformStamped, TwistStamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from uav_interfaces.msg import FleetOutcomes, SinrMeasurement

        from uav_msgs_py import qos

        self.rng = np.random.default_rng(seed)
        self.node = node
        self.now_s = 0.0
        self.history: dict[str, list] = defaultdict(list)  # real messages heard, newest last
        types = {"odom": Odometry, "cmd_vel": TwistStamped, "goal": PoseStamped,
                 "sinr": SinrMeasurement, "gbs": PoseArray, "outcomes": FleetOutcomes,
                 "odom_origin": TransformStamped, "clock": Clock}
        profiles = {"odom": qos.SENSOR_PUB, "cmd_vel": qos.COMMAND, "goal": qos.LATCHED,
                    "sinr": qos.SENSOR_PUB, "gbs": qos.LATCHED, "outcomes": qos.LATCHED,
                    "odom_origin": qos.LATCHED, "clock": qos.CLOCK_PUB}
        self.pubs, self.makers = {}, {}
        for topic in TOPICS:
            kind = self.kind_of(topic)
            self.pubs[topic] = node.create_publisher(types[kind], topic, profiles[kind])
            self.makers[topic] = getattr(self, f"make_{kind}")
            if kind in ("odom", "cmd_vel", "goal", "sinr", "gbs"):
                sub_qos = qos.LATCHED if kind in ("goal", "gbs") else (
                    qos.COMMAND if kind == "cmd_vel" else qos.SENSOR_SUB)
                node.create_subscription(types[kind], topic,
                                         lambda m, t=topic: self.hear(t, m), sub_qos)
        node.create_subscription(Clock, "/clock", self.on_clock, qos.SENSOR_SUB)
        self.sent: dict[str, Counter] = {t: Counter() for t in TOPICS}

    @staticmethod
    def kind_of(topic: str) -> str:
        leaf = topic.rsplit("/", 1)[-1]
        return {"outcomes": "outcomes"}.get(leaf, leaf)

    def hear(self, topic: str, msg) -> None:
        """Keep the real messages (those the contract accepts) to copy; our own bad ones, which
        DDS delivers to this process too, fail the checks and are not kept."""
        if not valid(topic, msg, self.now_s):
            return
        history = self.history[topic]
        history.append(msg)
        del history[:-50]

    def on_clock(self, msg) -> None:
        if msg.clock.sec >= 0 and msg.clock.nanosec < 1_000_000_000:  # not one of ours
            self.now_s = msg.clock.sec + msg.clock.nanosec / 1e9

    def real(self, topic: str, back: int = 0):
        """A deep copy of the ``back``-th newest real message heard on ``topic`` (None if none)."""
        history = self.history.get(topic) or []
        return copy.deepcopy(history[-1 - min(back, len(history) - 1)]) if history else None

    def pick(self, options: dict[str, Callable]):
        name = list(options)[self.rng.integers(len(options))]
        return name, options[name]

    @staticmethod
    def apply(name: str, action: Callable) -> str:
        """Run a spoiler; its kind is the name it returns (e.g. ``NaN``), else ``name``."""
        result = action()
        return result if isinstance(result, str) else name

    def stamp(self, header, t_s: float) -> None:
        ns = int(round(t_s * 1e9))
        header.stamp.sec = max(min(ns // 1_000_000_000, 2**31 - 1), -2**31)
        header.stamp.nanosec = ns % 1_000_000_000

    def stamp_kinds(self, header) -> dict[str, Callable]:
        return {"negative stamp": lambda: setattr(header.stamp, "sec", -int(self.rng.integers(1, 2**31))),
                "far-future stamp": lambda: self.stamp(header, self.now_s + self.rng.uniform(5, 1e6)),
                "far-past stamp": lambda: self.stamp(header, max(self.now_s - self.rng.uniform(5, 1e3), 0)
                                                     if self.now_s > 5 else 0) if self.now_s > 5
                else setattr(header.stamp, "sec", -1)}

    def frame(self) -> str:
        return ["", "odom", "world", "base_link_x", "uav7/base_link", "uav1/odom", "/", "map/", "ma p",
                "\u00fcav0/base_link", "x" * 300][self.rng.integers(11)]

    def bad_value(self) -> tuple[str, float]:
        return [("NaN", math.nan), ("inf", math.inf), ("-inf", -math.inf), ("huge", HUGE),
                ("huge", -HUGE)][self.rng.integers(5)]

    # --- generators: each returns (kind, message) --------------------------------------------
    def make_odom(self, topic: str):
        from uav_msgs_py import outgoing

        ns = topic.split("/")[1]
        msg = self.real(topic)
        if msg is None:
            msg = outgoing.to_msg(outgoing.odometry(ns, self.now_s, (100.0, 100.0), 50.0, 0.0, (0.0, 0.0)))
        p, q, lin = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear

        def value():
            name, v = self.bad_value()
            setattr(*[(p, "x"), (p, "y"), (p, "z"), (q, "z"), (q, "w"), (lin, "x"), (lin, "y")]
                    [self.rng.integers(7)], v)
            return name

        kinds = {"value": value,
                 "wrong pose frame": lambda: setattr(msg.header, "frame_id", self.frame()),
                 "wrong child frame": lambda: setattr(msg, "child_frame_id", self.frame()),
                 "zero quaternion": lambda: (setattr(q, "x", 0.0), setattr(q, "y", 0.0),
                                             setattr(q, "z", 0.0), setattr(q, "w", 0.0)),
                 "duplicate": lambda: None,
                 "reordered": None, **self.stamp_kinds(msg.header)}
        name, action = self.pick(kinds)
        if name == "reordered":
            msg = self.real(topic, int(self.rng.integers(2, 20))) or msg
        else:
            name = self.apply(name, action)
        return name, msg

    def make_cmd_vel(self, topic: str):
        from uav_msgs_py import outgoing

        msg = self.real(topic) or outgoing.to_msg(outgoing.command(self.now_s, (0.0, 0.0)))

        def value():
            name, v = self.bad_value()
            setattr(msg.twist.linear, "xy"[self.rng.integers(2)], v)
            return name

        kinds = {"value": value, "wrong frame": lambda: setattr(msg.header, "frame_id", self.frame()),
                 "duplicate": lambda: None, "reordered": None, **self.stamp_kinds(msg.header)}
        name, action = self.pick(kinds)
        if name == "reordered":
            msg = self.real(topic, int(self.rng.integers(2, 20))) or msg
        else:
            name = self.apply(name, action)
        return name, msg

    def make_goal(self, topic: str):
        from uav_msgs_py import outgoing

        msg = self.real(topic) or outgoing.goal_msg(0.0, (math.nan, 0.0), 50.0)

        def value():
            name, v = self.bad_value()
            setattr(msg.pose.position, "xy"[self.rng.integers(2)], v)
            return name

        name, action = self.pick({"value": value, "duplicate": lambda: None,
                                  "wrong frame": lambda: setattr(msg.header, "frame_id", self.frame())})
        return self.apply(name, action), msg

    def make_sinr(self, topic: str):
        from uav_msgs_py import outgoing

        ns = topic.split("/")[1]
        msg = self.real(topic) or outgoing.to_msg(outgoing.sinr(ns, self.now_s, 1.0, 0, (0.0, 0.0), -3.0, -2.0, 100, 0))
        kinds = {"NaN SINR": lambda: setattr(msg, "sinr_db", math.nan),
                 "infinite SINR": lambda: setattr(msg, "sinr_db", [math.inf, -math.inf][self.rng.integers(2)]),
                 "huge SINR": lambda: setattr(msg, "sinr_db", float(self.rng.choice([1e300, -1e300, 1e9]))),
                 "duplicate": lambda: None, **self.stamp_kinds(msg.header)}
        name, action = self.pick(kinds)
        return self.apply(name, action), msg

    def make_gbs(self, topic: str):
        from geometry_msgs.msg import Pose

        msg = self.real(topic)
        if msg is None:
            from geometry_msgs.msg import PoseArray
            msg = PoseArray()
            msg.header.frame_id = "map"
            msg.poses = [Pose() for _ in range(12)]

        def value():
            name, v = self.bad_value()
            setattr(msg.poses[self.rng.integers(len(msg.poses))].position, "xy"[self.rng.integers(2)], v)
            return name

        kinds = {"empty": lambda: setattr(msg, "poses", []),
                 "too few": lambda: setattr(msg, "poses", list(msg.poses)[:int(self.rng.integers(1, 8))]),
                 "value": value, "wrong frame": lambda: setattr(msg.header, "frame_id", self.frame())}
        name, action = self.pick(kinds)
        return self.apply(name, action), msg

    def make_outcomes(self, topic: str):
        from uav_interfaces.msg import UavOutcome

        from uav_msgs_py import outgoing
        from uav_msgs_py.outcomes import Outcome, OutcomeRow

        rows = [OutcomeRow(j, Outcome.FLYING, math.nan, 20.0) for j in range(2)]
        msg = outgoing.outcomes_msg(max(self.now_s, 0.0), rows)

        def garble_name():
            msg.uavs[self.rng.integers(2)].ns = self.frame()

        def garble_outcome():
            msg.uavs[self.rng.integers(2)].outcome = int(self.rng.choice([5, 7, 99, 255]))

        def garble_time():
            entry = msg.uavs[self.rng.integers(2)]
            if self.rng.integers(2):
                entry.end_time_s = float(self.rng.choice([math.inf, -math.inf]))
            else:
                entry.straight_time_s = float(self.rng.choice([math.inf, -math.inf, math.nan]))

        kinds = {"empty table": lambda: setattr(msg, "uavs", []), "garbled name": garble_name,
                 "unknown outcome": garble_outcome, "garbled time": garble_time,
                 "stale table": lambda: self.stamp(msg.header, max(self.now_s - 3.0, 0.0)) if self.now_s > 4
                 else setattr(msg, "uavs", []),
                 "mismatched": lambda: setattr(msg, "uavs", list(msg.uavs) + [UavOutcome(ns="uav0")])}
        name, action = self.pick(kinds)
        return self.apply(name, action), msg

    def make_odom_origin(self, topic: str):
        from uav_msgs_py import outgoing

        msg = outgoing.odom_origin_msg("uav0", max(self.now_s, 0.0), (0.0, 0.0, 0.0))
        t, q = msg.transform.translation, msg.transform.rotation

        def value():
            name, v = self.bad_value()
            setattr(t, "xyz"[self.rng.integers(3)], v)
            return name if name != "huge" else ("NaN", setattr(t, "x", math.nan))[0]

        kinds = {"value": value, "wrong parent": lambda: setattr(msg.header, "frame_id", self.frame()),
                 "wrong child": lambda: setattr(msg, "child_frame_id", self.frame()),
                 "rotation": lambda: (setattr(q, "z", 0.6), setattr(q, "w", 0.8))}
        name, action = self.pick(kinds)
        return self.apply(name, action), msg

    def make_clock(self, topic: str):
        from rosgraph_msgs.msg import Clock

        msg = Clock()
        kinds = {"negative": lambda: setattr(msg.clock, "sec", -int(self.rng.integers(1, 2**31))),
                 "nanosec overflow": lambda: (setattr(msg.clock, "sec", int(max(self.now_s, 0))),
                                              setattr(msg.clock, "nanosec", int(self.rng.integers(10**9, 2**32))))}
        name, action = self.pick(kinds)
        return self.apply(name, action), msg

    def send(self, topic: str) -> None:
        kind, msg = self.makers[topic](topic)
        self.pubs[topic].publish(msg)
        self.sent[topic][kind] += 1


def valid(topic: str, msg, now_s: float) -> bool:
    """Whether ``msg`` passes the contract's checks (a real message, not a fuzzed one)."""
    from uav_msgs_py import incoming
    from uav_msgs_py.validation import MAX_AGE_S, MAX_FUTURE_S, BadMessage, check_stamp

    kind, ns = Fuzzer.kind_of(topic), topic.split("/")[1]
    try:
        if kind == "odom":
            stamp = incoming.odometry_to_state(msg, ns).stamp_s
        elif kind == "cmd_vel":
            stamp = incoming.command_to_world(msg, ns, 0.0)[0]
        elif kind == "sinr":
            reading = incoming.sinr_from_msg(msg)
            if abs(reading.sinr_db) > 1e3:
                return False
            stamp = reading.stamp_s
        elif kind == "goal":
            return bool(np.all(np.abs(incoming.goal_from_msg(msg)) < 1e6))
        elif kind == "gbs":
            xy = incoming.gbs_from_msg(msg)
            return len(xy) >= 8 and bool(np.all(np.abs(xy) < 1e6))
        else:
            return False
        check_stamp(stamp, now_s, MAX_FUTURE_S, MAX_AGE_S)
    except BadMessage:
        return False
    return True


def parse_summary(log: str) -> dict[str, int]:
    """The node's ``throttled reports at exit`` counts (key -> reports), summed over its nodes."""
    counts: Counter = Counter()
    for line in log.splitlines():
        m = SUMMARY_RE.search(line)
        if m:  # "key n, key n": a key may hold ", " itself, never a count
            for key, n in SUMMARY_ITEM_RE.findall(m.group(1)):
                counts[key] += int(n)
    return dict(counts)


class Session:
    """The fuzzer: its own rclpy node on a claimed ROS domain, spun by hand between messages."""

    def __init__(self, seed: int):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.domain, self.lock = claim_domain()
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=self.domain)
        self.node = rclpy.create_node("fuzzer", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.fuzzer = Fuzzer(self.node, seed)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            self.executor.spin_once(timeout_sec=0.0)
            if time.monotonic() >= end:
                return

    def send_all(self, per_topic: int, duration_s: float) -> float:
        """``per_topic`` messages on every topic, spread over ``duration_s``; the wall s it took."""
        start = time.monotonic()
        for k in range(per_topic):
            for topic in TOPICS:
                self.fuzzer.send(topic)
            self.spin(max(start + duration_s * (k + 1) / per_topic - time.monotonic(), 0.0))
        return time.monotonic() - start

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
        self.lock.close()


def findings(fuzzer: Fuzzer, texts: dict[str, str], run_dir: Path) -> dict:
    """What was sent, and what each node's log says of it (``texts``: name -> log text)."""
    record_path = run_dir / "record.json"
    record = json.loads(record_path.read_text()) if record_path.is_file() else {}
    return {
        "command": " ".join(sys.argv) if __name__ == "__main__" else None,
        "topics": list(TOPICS),
        "sent": {t: dict(sorted(c.items())) for t, c in fuzzer.sent.items()},
        "sent_total": {t: sum(c.values()) for t, c in fuzzer.sent.items()},
        "reports_at_exit": {name: parse_summary(text) for name, text in texts.items()},
        "refusal_log_lines": {name: sum(1 for line in text.splitlines() if REFUSED_RE.search(line))
                              for name, text in texts.items()},
        "tracebacks": {name: text.count("Traceback") for name, text in texts.items()},
        "clock_guard_lines": {name: text.count("/clock: ignored") for name, text in texts.items()},
        "outcomes": record.get("outcomes"), "held_steps": record.get("held_steps"),
        "steps": record.get("steps"),
    }


def fuzz(per_topic: int, seed: int, rate_hz: float, policy: str, run_dir: Path, duration_s: float,
         say: Callable[[str], None] = print) -> dict:
    """Fly one case with the fuzzer injecting ``per_topic`` messages per topic; the findings."""
    run_dir.mkdir(parents=True, exist_ok=True)
    session = Session(seed)
    env = isolated_env(session.domain)
    env.update(PYTHONUNBUFFERED="1", RCUTILS_COLORIZED_OUTPUT="0", OMP_NUM_THREADS="1",
               ROS_LOG_DIR=str(run_dir / "ros_log"))
    common = ["-p", "scenario:=paper"]
    policy_args = common + ["-p", "use_sim_time:=true", "-p", f"variant:={policy}"]
    specs = {
        "sim": ("uav_sim_world", "sim_world_node", common + [
            "-p", "uavs:=2", "-p", "case:=swap", "-p", f"seed:={CASE_SEED}", "-p", "step_mode:=realtime",
            "-p", f"rate_hz:={float(rate_hz)}", "-p", "expect_subscribers:=3",
            "-p", f"record:={run_dir / 'record.json'}"]),
        "cellular": ("uav_cellular_model", "cellular_node", common + ["-p", "use_sim_time:=true",
                                                                       "-p", f"seed:={CASE_SEED}"]),
        "uav0": ("uav_nav_policy", "policy_node", policy_args + ["-r", "__ns:=/uav0"]),
        "uav1": ("uav_nav_policy", "policy_container", policy_args + ["-p", "uavs:=[1]",
                                                                      "-p", "executor:=events"]),
    }
    procs: dict[str, subprocess.Popen] = {}
    logs = {name: run_dir / f"{name}.log" for name in specs}
    started = time.monotonic()
    alive_through: dict[str, bool] = {}
    try:
        for name, (pkg, exe, ros_args) in specs.items():
            with open(logs[name], "w") as out:
                procs[name] = subprocess.Popen(node_command(pkg, exe, ros_args), stdout=out,
                                               stderr=subprocess.STDOUT, env=env, start_new_session=True)
        deadline = time.monotonic() + 90
        while session.fuzzer.now_s <= 0 and time.monotonic() < deadline:
            session.spin(0.1)
        if session.fuzzer.now_s <= 0:
            raise RuntimeError("the flight never started")
        say(f"fuzz: flight started after {time.monotonic() - started:.1f} s; sending {per_topic} "
            f"messages on each of {len(TOPICS)} topics over about {duration_s:g} s")
        fuzz_wall = session.send_all(per_topic, duration_s)
        alive_through = {name: p.poll() is None for name, p in procs.items()}
        say(f"fuzz: sent in {fuzz_wall:.1f} s; waiting for the flight to end")
        end = time.monotonic() + 240
        while procs["sim"].poll() is None and time.monotonic() < end:
            session.spin(0.2)
    finally:
        codes = {}
        for name in ("sim", "uav0", "uav1", "cellular"):
            if name in procs:
                codes[name] = _stop(procs[name])
        session.close()
    texts = {name: logs[name].read_text(errors="replace") for name in specs}
    return {"per_topic": per_topic, "seed": seed, "rate_hz": rate_hz, "policy": policy,
            "fuzz_wall_s": round(fuzz_wall, 1), "total_wall_s": round(time.monotonic() - started, 1),
            **findings(session.fuzzer, texts, run_dir), "alive_after_fuzz": alive_through,
            "exit_codes": codes}


def fuzz_mavlink(per_topic: int, seed: int, policy: str, run_dir: Path, duration_s: float,
                 say: Callable[[str], None] = print) -> dict:
    """The same fuzz over ``uav-launch --backend mavlink`` (two emulated vehicles, their MAVLink
    bridges, the referee, the cellular and policy nodes): the findings, per node log."""
    run_dir.mkdir(parents=True, exist_ok=True)
    session = Session(seed)
    port = isolated_mavlink_port(session.domain)
    cmd = [sys.executable, "-m", "uav_bringup.cli", "--uavs", "2", "--backend", "mavlink",
           "--scenario", "autopilot", "--case", MAVLINK_CASE[0], "--seed", str(MAVLINK_CASE[1]), "--policy", policy,
           "--no-isolate", "--domain-id", str(session.domain), "--mavlink-port", str(port), "--no-respawn",
           "--run-dir", str(run_dir), "--timeout", "300"]
    referee_log = run_dir / "logs" / "referee_node.log"
    started = time.monotonic()
    alive_through: dict[str, bool] = {}
    with open(run_dir / "uav-launch.log", "w") as out:
        launcher = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT,
                                    env=isolated_env(session.domain), start_new_session=True)
    try:
        deadline = time.monotonic() + 150
        while time.monotonic() < deadline and launcher.poll() is None and not (
                referee_log.is_file() and "the flight starts" in referee_log.read_text(errors="replace")):
            session.spin(0.2)
        if launcher.poll() is not None or time.monotonic() >= deadline:
            raise RuntimeError(f"the flight never started; see {run_dir / 'uav-launch.log'}")
        say(f"fuzz: flight started after {time.monotonic() - started:.1f} s; sending {per_topic} "
            f"messages on each of {len(TOPICS)} topics over about {duration_s:g} s")
        fuzz_wall = session.send_all(per_topic, duration_s)
        alive_through = {"uav-launch": launcher.poll() is None}
        say(f"fuzz: sent in {fuzz_wall:.1f} s; waiting for the flight to end")
        end = time.monotonic() + 300
        while launcher.poll() is None and time.monotonic() < end:
            session.spin(0.2)
    finally:
        status = _stop(launcher, 30.0)
        session.close()
    texts = {log.stem: log.read_text(errors="replace") for log in sorted((run_dir / "logs").glob("*.log"))}
    return {"backend": "mavlink", "per_topic": per_topic, "seed": seed, "policy": policy,
            "fuzz_wall_s": round(fuzz_wall, 1), "total_wall_s": round(time.monotonic() - started, 1),
            **findings(session.fuzzer, texts, run_dir), "alive_after_fuzz": alive_through,
            "exit_codes": {"uav-launch": status}}


def _stop(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    """SIGINT a node's process group and return its exit status (SIGKILL after ``timeout_s``)."""
    import os
    import signal

    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            return proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            return -9
    return proc.returncode


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="fuzz_nodes.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--per-topic", type=int, default=10_000, help="messages sent on each topic")
    p.add_argument("--seed", type=int, default=0, help="seed of every generator")
    p.add_argument("--rate-hz", type=float, default=1.0, help="simulator steps per wall second")
    p.add_argument("--duration", type=float, default=50.0, help="wall s the messages are spread over")
    p.add_argument("--policy", default="rltcw-sp", help="policy variant of both policy nodes")
    p.add_argument("--run-dir", type=Path, default=ROOT / "runs" / f"fuzz-{time.strftime('%Y%m%d-%H%M%S')}")
    p.add_argument("--backend", choices=("sim", "mavlink"), default="sim",
                   help="mavlink: fuzz the referee and the MAVLink bridges (emulated vehicles) too")
    p.add_argument("--json", type=Path, help="write the findings here")
    args = p.parse_args(argv)
    if args.per_topic < 1 or args.rate_hz <= 0 or args.duration <= 0:
        print("fuzz_nodes: error: --per-topic must be >= 1, --rate-hz and --duration > 0", file=sys.stderr)
        return 2
    if args.backend == "mavlink":
        result = fuzz_mavlink(args.per_topic, args.seed, args.policy, args.run_dir, args.duration)
    else:
        result = fuzz(args.per_topic, args.seed, args.rate_hz, args.policy, args.run_dir, args.duration)
    print(json.dumps(result, indent=1))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1) + "\n")
    ok = (not any(result["tracebacks"].values()) and all(result["alive_after_fuzz"].values())
          and all(code == 0 for code in result["exit_codes"].values())
          and result["outcomes"] and "flying" not in result["outcomes"])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
