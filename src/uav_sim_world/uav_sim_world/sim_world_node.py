"""``ros2 run uav_sim_world sim_world_node``: the world simulator as a ROS 2 node.

A thin adapter over ``SimSession`` (the batched core world with one episode). It publishes, for
every flying UAV ``uav<i>``, ``/uav<i>/odom`` each step and ``/uav<i>/goal`` once (latched),
``/clock`` (sim time, starting at 0 and advancing Δt per step) and ``/world/outcomes`` (latched,
every UAV's state); it applies ``/uav<i>/cmd_vel`` under the kinematic limits.

``step_mode``:
- ``realtime``: one step every 1/``rate_hz`` wall seconds with each UAV's latest command (a
  command older than ``cmd_timeout`` on the sim clock is dropped: the UAV holds).
- ``lockstep``: the next step starts as soon as every flying UAV has sent a command stamped
  with the current step's time, or after ``lockstep_timeout`` wall seconds (then the same rule as
  realtime applies). While waiting, the current step's odometry is re-sent every
  ``resend_period`` s to UAVs that have not answered (best-effort subscribers may drop one).
  Runs are deterministic.

Before the first step the node waits (up to ``startup_timeout``) until every UAV has a command
publisher and every odometry topic has ``expect_subscribers`` subscribers (default ``uavs``:
one policy node per UAV, each listening to every UAV), and then ``startup_settle`` s more, so
that the latched goals reach every policy before step 0 (a subscription is in the graph before
its latched data has arrived). When every UAV has finished, it writes
the run record to ``record`` (if set) and exits (``exit_when_done``).

Bad commands (NaN/inf, unknown frame, stamps from the future) are logged (throttled) and
ignored, so the UAV keeps its last valid command until that times out and then holds.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from uav_interfaces.msg import FleetOutcomes

from uav_msgs_py import incoming, outgoing, params, qos, topics
from uav_msgs_py.command_inputs import CommandInput, declare_commander
from uav_msgs_py.node_main import declare_executor, run_nodes
from uav_msgs_py.scenario import ScenarioError, load_scenario
from uav_msgs_py.validation import BadMessage, Throttle
from uav_sim_world.cases import KINDS, SPLITS, CaseError, CaseGenerator
from uav_sim_world.run_record import write_record
from uav_sim_world.sim_session import SimSession
from uav_sim_world.stepping import CommandLatency, Lockstep, Startup, Stepper
from uav_msgs_py.outcomes import Outcome


RECORD_EVERY_STEPS = 100
"""The run record is also written at the start, every this many steps and after terminal events:
once every flying UAV has answered the step (the fleet is idle until the next), else before the
next step. A write serialises the whole flight (about 3 ms at 8 UAVs, 30 ms at 64, 200 steps);
written right after a step's odometry, it took that CPU from the policies answering it."""
RECORD_EVENT_GAP_S = 1.0
"""The record is written at most once per this many wall seconds: writing at every event stalled
the simulator step after step as a large fleet finished."""


class SimWorldNode(Node):
    def __init__(self, **kwargs):
        super().__init__("sim_world_node", **kwargs)
        self.throttle = Throttle(self.get_logger().warning)
        declare_executor(self)
        scenario_name = params.declare(self, "scenario", "paper", "shipped scenario name or YAML path",
                                       fatal=True)
        uavs = params.declare(self, "uavs", 2, "number of UAVs (namespaces uav0..uav<N-1>)",
                              lambda v: None if 1 <= v <= 1000 else "must be in 1..1000", fatal=True)
        seed = params.declare(self, "seed", SPLITS["test"][0], "case seed (as uav-eval --seed)",
                              params.non_negative, fatal=True)
        case_kind = params.declare(self, "case", "random", f"case generator: {', '.join(KINDS)}",
                                   params.one_of(*KINDS), fatal=True)
        self.rate_hz = params.declare(self, "rate_hz", 10.0, "realtime: steps per wall second",
                                      params.positive, fatal=True)
        self.step_mode = params.declare(self, "step_mode", "realtime", "realtime | lockstep",
                                        params.one_of("realtime", "lockstep"), fatal=True)
        cmd_timeout = params.declare(self, "cmd_timeout", 0.5,
                                     "s (sim clock): older commands are dropped, the UAV holds",
                                     params.non_negative)
        self.lockstep_timeout = params.declare(self, "lockstep_timeout", 5.0,
                                               "wall s a lockstep step waits for commands",
                                               params.positive)
        self.resend_period = params.declare(self, "resend_period", 0.2,
                                            "wall s between odometry re-sends while waiting",
                                            params.positive)
        self.startup_timeout = params.declare(self, "startup_timeout", 60.0,
                                              "wall s to wait for the policy nodes before step 0",
                                              params.non_negative)
        self.startup_settle = params.declare(self, "startup_settle", 1.0,
                                             "wall s between the fleet being ready and step 0 "
                                             "(latched goals reach the policies)", params.non_negative)
        self.expect_subscribers = params.declare(self, "expect_subscribers", -1,
                                                 "subscribers per odometry topic to wait for "
                                                 "before step 0 (-1: uavs)")
        ends_flight = params.declare(self, "disconnection_ends_flight", True,
                                     "a disconnection ends the UAV's flight (as in the paper); "
                                     "false: it is only counted")
        self.record_path = params.declare(self, "record", "", "write the run record (JSON) here")
        odom_frame = params.declare(self, "odom_frame", "map",
                                    "pose frame of the odometry: map, or odom (each UAV's <ns>/odom, "
                                    "starting where the UAV starts, as an autopilot's local frame)",
                                    params.one_of("map", "odom"))
        child_frame = params.declare(self, "child_frame", "",
                                     "odometry child frame ('' = <ns>/base_link; base_link as MAVROS)")
        self.exit_when_done = params.declare(self, "exit_when_done", True,
                                             "exit when every UAV has finished")
        self.loop = params.declare(self, "loop", False,
                                   "when every UAV has finished, fly the next case (seed + 1) on the "
                                   "same clock, until stopped (a long run)")
        commander = declare_commander(self)
        if self.expect_subscribers < 0:
            self.expect_subscribers = uavs

        try:
            self.scenario = load_scenario(scenario_name)
            self.cases = CaseGenerator(self.scenario)  # kept: it holds the coverage map
            case = self.cases.make(case_kind, uavs, seed)
            self.upcoming = self.cases.make(case_kind, uavs, seed + 1) if self.loop else None
        except (ScenarioError, CaseError, ValueError) as exc:
            raise SystemExit(f"sim_world_node: error: {exc}") from None
        self.session = SimSession(self.scenario, case, cmd_timeout, ends_flight)
        self.case_kind, self.seed = case_kind, seed
        self.session_options = (cmd_timeout, ends_flight)
        self.t0 = 0.0                      # sim time the current case started at (loop mode)
        self.episodes: list[dict] = []     # finished cases' outcomes (loop mode)
        self.altitude = self.scenario.uav.altitude_m
        self.ns = [topics.uav_ns(j) for j in range(uavs)]
        self.odom_topics = [topics.uav_topic(j, topics.ODOM) for j in range(uavs)]
        self.cmd_topics = [topics.uav_topic(j, topics.CMD_VEL) for j in range(uavs)]
        self.odom_pub = [self.create_publisher(Odometry, t, qos.SENSOR_PUB) for t in self.odom_topics]
        # Local odometry frames start at the start positions (origin z 0: the altitude stays absolute).
        self.origins = ([None] * uavs if odom_frame == "map"
                        else [(float(x), float(y), 0.0) for x, y in case.starts])
        self.child_frames = [child_frame or None] * uavs
        self.origin_pub = [self.create_publisher(TransformStamped, topics.uav_topic(j, topics.ODOM_ORIGIN),
                                                 qos.LATCHED) for j in range(uavs)]
        self.goal_pub = [self.create_publisher(PoseStamped, topics.uav_topic(j, topics.GOAL), qos.LATCHED)
                         for j in range(uavs)]
        self.clock_pub = self.create_publisher(ClockMsg, topics.CLOCK, qos.CLOCK_PUB)
        self.outcome_pub = self.create_publisher(FleetOutcomes, topics.OUTCOMES, qos.LATCHED)
        # serialized commands (read by incoming's cdr path), from the plan's commander only
        self.commands = [CommandInput(self, topic, self.ns[j], commander,
                                      lambda data, j=j: self.on_command(j, data), self.throttle, f"cmd{j}")
                         for j, topic in enumerate(self.cmd_topics)]
        self.latency = CommandLatency(uavs, 1.0 / self.rate_hz)
        self.stepper = Stepper(self.startup_settle, self.startup_timeout, self.lockstep_timeout,
                               self.resend_period, waiting_since=time.monotonic())
        self.record_due = False            # a terminal event or a RECORD_EVERY_STEPS step not yet on disk
        self.record_wall = -math.inf       # when the record was last written (monotonic s)
        self.finished = False

        wall = Clock(clock_type=ClockType.STEADY_TIME)
        for j in range(uavs):
            self.goal_pub[j].publish(outgoing.goal_msg(0.0, case.goals[j], self.altitude))
            self.origin_pub[j].publish(outgoing.odom_origin_msg(self.ns[j], 0.0, self.origins[j] or (0, 0, 0)))
        self.publish_outcomes()
        self.clock_pub.publish(outgoing.clock_msg(0.0))
        period = 1.0 / self.rate_hz if self.step_mode == "realtime" else min(self.resend_period, 0.05)
        self.timer = self.create_timer(period, self.on_timer, clock=wall)
        self.get_logger().info(
            f"{self.scenario.name}: {uavs} UAVs, case {case_kind} seed {seed}, {self.step_mode}"
            + (f" at {self.rate_hz:g} Hz" if self.step_mode == "realtime" else "")
            + "; waiting for the policy nodes")

    # --- startup -----------------------------------------------------------------------------
    def fleet_ready(self) -> bool:
        return all(c.commander_present() for c in self.commands) and all(
            self.count_subscribers(o) >= self.expect_subscribers for o in self.odom_topics)

    def start(self) -> None:
        self.stepper.started = time.monotonic()
        self.get_logger().info("starting the flight")
        self.write_record()
        self.publish_step()

    # --- commands ----------------------------------------------------------------------------
    def on_command(self, j: int, msg: bytes) -> None:
        if self.finished or self.session.outcome(j) != Outcome.FLYING:
            return
        try:
            stamp, velocity = incoming.command_to_world(msg, self.ns[j], self.session.heading(j))
        except BadMessage as exc:
            self.throttle.report(f"cmd{j}", f"{self.cmd_topics[j]}: ignored: {exc}")
            return
        stamp -= self.t0  # the session counts from its own case's start
        why = self.session.submit(j, stamp, velocity)
        if why is not None:
            if stamp > self.session.time_s:
                self.throttle.report(f"cmd{j}-stamp", f"{self.cmd_topics[j]}: ignored: {why}")
            return
        # The first answer to step k's odometry (late ones included) gives the loop latency.
        k = int(round(stamp / self.session.world.dt))
        if self.latency.answered(j, k, time.monotonic(), self.session.step_index) and self.record_wanted():
            self.write_record()  # every UAV answered: the fleet is idle until the next step
        if self.step_mode == "lockstep" and self.stepper.started is not None and not self.session.missing():
            self.advance()

    # --- stepping ----------------------------------------------------------------------------
    def on_timer(self) -> None:
        if self.finished:
            return
        for command in self.commands:
            command.poll()
        now = time.monotonic()
        if self.stepper.started is None:
            startup = self.stepper.before_start(now, self.fleet_ready())
            if startup is Startup.TIMED_OUT:
                self.get_logger().warning(
                    f"startup: not every UAV has a policy after {self.startup_timeout:g} s; starting")
            if startup is not Startup.WAIT:
                self.start()
            return
        if self.step_mode == "realtime":
            self.advance()
            return
        missing = self.session.missing()
        action = self.stepper.lockstep(now, bool(missing))
        if action is Lockstep.OVERDUE:
            self.throttle.report("lockstep-timeout",
                                 f"step {self.session.step_index}: no command from "
                                 f"{', '.join(self.ns[j] for j in missing)} after "
                                 f"{self.lockstep_timeout:g} s; stepping anyway")
        if action in (Lockstep.STEP, Lockstep.OVERDUE):
            self.advance()
        elif action is Lockstep.RESEND:
            # Re-send every UAV's odometry, not only the missing ones': a policy may be waiting
            # for a peer's message that its best-effort subscription dropped.
            self.publish_odometry(self.session.active())

    def advance(self) -> None:
        if self.record_wanted():  # not written while the fleet was idle after the last step
            self.write_record()
        report = self.session.step()
        if np.any(report.events[0] != Outcome.FLYING):
            for j in np.flatnonzero(report.events[0] != Outcome.FLYING):
                self.get_logger().info(f"{self.ns[j]}: {Outcome(int(report.events[0, j])).label} "
                                       f"at t = {self.session.world.end_time[0, j]:.2f} s")
            self.publish_outcomes()
        if self.session.done:
            self.finish()
            return
        self.publish_step()
        self.record_due |= (bool(np.any(report.events[0] != Outcome.FLYING))
                            or self.session.step_index % RECORD_EVERY_STEPS == 0)

    def record_wanted(self) -> bool:
        """Whether to write the record now: something new to keep, and the last write long enough ago."""
        return self.record_due and time.monotonic() - self.record_wall >= RECORD_EVENT_GAP_S

    def publish_step(self) -> None:
        active = self.session.active()
        self.stepper.step_sent = time.monotonic()
        self.latency.sent(self.session.step_index, self.stepper.step_sent, active)
        self.clock_pub.publish(outgoing.clock_msg(self.now_s()))
        self.publish_odometry(active)

    def publish_odometry(self, uavs: list[int]) -> None:
        s, t = self.session, self.now_s()
        for j in uavs:
            self.odom_pub[j].publish(outgoing.to_bytes(outgoing.odometry(  # serialized: no message objects
                self.ns[j], t, s.position(j), self.altitude, s.heading(j), s.velocity(j),
                float(s.yaw_rate[j]), self.origins[j], self.child_frames[j])))
        self.stepper.last_send = time.monotonic()

    def publish_outcomes(self) -> None:
        self.outcome_pub.publish(outgoing.outcomes_msg(self.now_s(), self.session.world.outcome_rows()))

    def now_s(self) -> float:
        """The sim clock: the current case's time after the cases flown before it (loop mode)."""
        return self.t0 + self.session.time_s

    def finish(self) -> None:
        summary = ", ".join(f"{self.ns[j]} {self.session.outcome(j).label}"
                            for j in range(self.session.agents))
        self.get_logger().info(f"case seed {self.seed}: all UAVs finished after "
                               f"{self.session.step_index} steps: {summary}")
        if self.loop:
            self.next_case()
            return
        self.finished = True
        self.clock_pub.publish(outgoing.clock_msg(self.now_s()))
        self.write_record()

    def next_case(self) -> None:
        """Loop mode: keep the finished case's outcomes, then fly the next seed's case from here,
        and draw the one after it. Cases are drawn a case ahead (the draw takes a while on a
        loaded machine): a stop then never falls between a case's outcome table (already in a
        bag) and the record that keeps it with the case in flight."""
        record = self.session.record()
        finished = {k: record[k] for k in ("seed", "outcomes", "end_time_s", "straight_time_s",
                                           "min_separation_m", "held_steps", "steps")}
        case = self.upcoming
        self.t0 = self.now_s() + self.session.world.dt
        session = SimSession(self.scenario, case, *self.session_options)
        # the finished case joins the episodes as the next one takes its place, with nothing
        # between: a stop while the session was being built recorded the finished case both as
        # an episode and as the case in flight (test_launcher's loop test, once in CI)
        self.episodes.append(finished)
        self.session = session
        self.seed += 1
        self.latency.new_case()
        self.write_record()  # the finished cases, and the one now in flight
        for j in range(self.session.agents):
            self.goal_pub[j].publish(outgoing.goal_msg(self.now_s(), case.goals[j], self.altitude))
        self.publish_outcomes()
        self.publish_step()
        self.upcoming = self.cases.make(self.case_kind, self.session.agents, self.seed + 1)

    def write_record(self) -> None:
        """The run record of the current case (with the cases flown before it, in loop mode)."""
        if not self.record_path:
            return
        wall = time.monotonic() - (self.stepper.started or time.monotonic())
        record = self.session.record()
        record.update(step_mode=self.step_mode, rate_hz=self.rate_hz, wall_time_s=wall,
                      **self.latency.as_record(),
                      command_refusals={c.topic: c.gate.refused for c in self.commands if c.gate.refused},
                      parameters=params.values(self))
        if self.loop:
            record["episodes"] = self.episodes
        write_record(self.record_path, record)
        self.record_due, self.record_wall = False, time.monotonic()
        if self.finished or self.loop:
            self.get_logger().info(f"run record written to {self.record_path}")

    def destroy_node(self):
        if self.loop and not self.finished:  # stopped mid-case: keep what was flown
            self.write_record()
        return super().destroy_node()


def main(argv: list[str] | None = None) -> int:
    nodes: list[SimWorldNode] = []

    def build():
        nodes.append(SimWorldNode())
        return nodes

    return run_nodes(build, argv, done=lambda: bool(nodes) and nodes[0].finished
                     and nodes[0].exit_when_done, linger_s=0.3)


if __name__ == "__main__":
    sys.exit(main())
