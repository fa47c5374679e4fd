"""``ros2 run uav_sim_world referee_node``: the world's judge and clock when autopilots fly, not the sim.

With the MAVLink backend nothing simulates the UAVs, yet the run needs what the simulator gave:
the case's goals (``/uav<i>/goal``, latched, sent at the flight's start so every UAV sets off
at once), a clock (``/clock``: wall seconds since the node
started, published every ``clock_period``, so every node runs ``use_sim_time`` as against the
simulator and the policy nodes' command lines stay the same), and outcomes (``/world/outcomes``,
latched) judged by the simulator's own rules (``Referee`` over ``BatchedWorld.track``) from each
UAV's odometry and measured SINR. The flight starts ``settle`` s after every UAV's odometry
shows it within ``altitude_tolerance`` of the flight altitude and every UAV's ``cmd_vel`` has a
publisher (its policy node is up), at the next clock instant that is a multiple of the
connectivity window T_t: there every step instant is one the bridges stamp odometry at (a
multiple of Δt), and the policies' check phase (their step index, stamp / Δt) is the
referee's, as both are against the simulator, whose step 0 is t = 0. When every UAV has
finished the node writes the run record (the simulator's format) and exits.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg

from uav_interfaces.msg import FleetOutcomes, SinrMeasurement
from uav_msgs_py import incoming, outgoing, params, qos, topics
from uav_msgs_py.command_gate import commander_present, resolve_commander
from uav_msgs_py.command_inputs import declare_commander
from uav_msgs_py.node_main import declare_executor, declare_stamp_window, run_nodes
from uav_msgs_py.sourced_subscription import publisher_names
from uav_msgs_py.origins import OdomOrigins
from uav_msgs_py.outcomes import Outcome
from uav_msgs_py.scenario import ScenarioError, load_scenario
from uav_msgs_py.validation import BadMessage, Throttle, check_stamp
from uav_sim_world.cases import KINDS, SPLITS, CaseError, CaseGenerator
from uav_sim_world.referee import Referee
from uav_sim_world.run_record import write_record

PROG = "referee_node"


class RefereeNode(Node):
    def __init__(self, **kwargs):
        super().__init__(PROG, **kwargs)
        self.throttle = Throttle(self.get_logger().warning)
        declare_executor(self)
        scenario_name = params.declare(self, "scenario", "paper", "shipped scenario name or YAML path")
        uavs = params.declare(self, "uavs", 2, "number of UAVs (namespaces uav0..uav<N-1>)",
                              lambda v: None if 1 <= v <= 1000 else "must be in 1..1000")
        seed = params.declare(self, "seed", SPLITS["test"][0], "case seed: the goals", params.non_negative)
        kind = params.declare(self, "case", "random", f"case generator: {', '.join(KINDS)}",
                              params.one_of(*KINDS))
        self.clock_period = params.declare(self, "clock_period", 0.01, "wall s between /clock messages",
                                           params.positive)
        self.tolerance = params.declare(self, "altitude_tolerance", 2.0,
                                        "m: a UAV this close to the flight altitude is airborne",
                                        params.positive)
        self.settle_s = params.declare(self, "settle", 3.0,
                                       "s to wait, once every UAV is airborne with its policy node up, "
                                       "before the goals go out (the bridges enter OFFBOARD / GUIDED)",
                                       params.non_negative)
        late_s = params.declare(self, "late", 1.0, "s a step waits for a UAV's odometry before it "
                                "is judged on the last one, extrapolated", params.positive)
        ends_flight = params.declare(self, "disconnection_ends_flight", True,
                                     "a disconnection ends the UAV's flight (as in the paper)")
        self.max_future, self.max_age = declare_stamp_window(self, "odometry or SINR")
        self.record_path = params.declare(self, "record", "", "write the run record (JSON) here")
        self.exit_when_done = params.declare(self, "exit_when_done", True, "exit when every UAV has finished")
        try:
            self.scenario = load_scenario(scenario_name)
            case = CaseGenerator(self.scenario).make(kind, uavs, seed)
        except (ScenarioError, CaseError, ValueError) as exc:
            raise SystemExit(f"{PROG}: error: {exc}") from None
        self.referee = Referee(self.scenario, case, ends_flight, late_s)
        self.altitude = self.scenario.uav.altitude_m
        self.ns = [topics.uav_ns(j) for j in range(uavs)]
        self.origins = OdomOrigins(self, self.throttle)
        self.altitudes = np.full(uavs, np.nan)
        self.clock_pub = self.create_publisher(ClockMsg, topics.CLOCK, qos.CLOCK_PUB)
        self.outcome_pub = self.create_publisher(FleetOutcomes, topics.OUTCOMES, qos.LATCHED)
        self.goal_pub = [self.create_publisher(PoseStamped, topics.uav_topic(j, topics.GOAL), qos.LATCHED)
                         for j in range(uavs)]
        for j in range(uavs):
            self.origins.watch(j)
            # raw: read from the serialized bytes (uav_msgs_py.cdr), without rclpy's message objects
            self.create_subscription(Odometry, topics.uav_topic(j, topics.ODOM),
                                     lambda msg, j=j: self.on_odom(j, msg), qos.SENSOR_SUB, raw=True)
            self.create_subscription(SinrMeasurement, topics.uav_topic(j, topics.SINR),
                                     lambda msg, j=j: self.on_sinr(j, msg), qos.SENSOR_SUB, raw=True)
        # the bridges follow each UAV's commander only: the flight waits for them to be up
        commander = declare_commander(self)
        self.commanders = [(topics.uav_topic(j, topics.CMD_VEL), resolve_commander(commander, ns) if commander else "")
                           for j, ns in enumerate(self.ns)]
        self.ready_s: float | None = None   # when every UAV was first airborne with a policy
        self.window_s = self.scenario.timing.check_every * self.scenario.timing.step_s
        self.started_wall = time.monotonic()
        self.finished = False
        self.publish_outcomes()
        self.create_timer(self.clock_period, self.on_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"{self.scenario.name}: judging {uavs} UAVs, case {kind} seed {seed}; "
                               f"waiting for every UAV at {self.altitude:g} m")

    def now_s(self) -> float:
        return time.monotonic() - self.started_wall

    def on_odom(self, j: int, msg: Odometry | bytes) -> None:
        try:
            odom = incoming.odometry_to_state(msg, self.ns[j], self.origins.table)
            # a track stamped ahead would let every step be judged at once on its extrapolation
            check_stamp(odom.stamp_s, self.now_s(), self.max_future, self.max_age, "odometry")
        except BadMessage as exc:
            self.throttle.report(f"odom{j}", f"/{self.ns[j]}/odom: ignored: {exc}")
            return
        self.altitudes[j] = odom.altitude
        self.referee.add_odometry(j, odom.stamp_s, odom.position, odom.velocity)

    def on_sinr(self, j: int, msg: bytes) -> None:
        try:
            reading = incoming.sinr_from_msg(msg)
            # one stamped ahead would hide every real measurement until the clock passed it
            check_stamp(reading.stamp_s, self.now_s(), self.max_future, self.max_age, "sinr")
        except BadMessage as exc:
            self.throttle.report(f"sinr{j}", f"/{self.ns[j]}/sinr: ignored: {exc}")
            return
        self.referee.add_sinr(j, reading.stamp_s, reading.sinr_db)

    def on_tick(self) -> None:
        now = self.now_s()
        self.clock_pub.publish(outgoing.clock_msg(now))
        if self.finished:
            return
        if self.referee.start_s is None:
            if self.ready_s is None:
                commanded = all(commander_present(publisher_names(self, topic).values(), who)
                                for topic, who in self.commanders)
                if commanded and np.all(np.abs(self.altitudes - self.altitude) <= self.tolerance):
                    self.ready_s = now
                    self.get_logger().info(f"every UAV airborne with its policy node up at t = {now:.2f} s")
            else:
                start = math.ceil((self.ready_s + self.settle_s) / self.window_s - 1e-9) * self.window_s
                if now >= start:
                    self.start(start)
            return
        while self.referee.due(now):
            report = self.referee.judge()
            ended = np.flatnonzero(report.events[0] != Outcome.FLYING)
            for j in ended:
                w = self.referee.world
                self.get_logger().info(f"{self.ns[j]}: {Outcome(int(report.events[0, j])).label} "
                                       f"at t = {w.end_time[0, j]:.2f} s of the flight")
            if ended.size:
                self.publish_outcomes()
            if self.referee.world.done:
                self.finish()
                return

    def start(self, start_s: float) -> None:
        """Step 0 at ``start_s`` (just past): the goals go out (the policy nodes hold until they
        have one), every UAV at once."""
        self.referee.begin(start_s)
        for j, goal in enumerate(self.referee.case.goals):
            self.goal_pub[j].publish(outgoing.goal_msg(start_s, goal, self.altitude))
        self.get_logger().info(f"the flight starts at t = {start_s:.2f} s: goals sent")

    def publish_outcomes(self) -> None:
        self.outcome_pub.publish(outgoing.outcomes_msg(self.now_s(), self.referee.world.outcome_rows()))

    def finish(self) -> None:
        self.finished = True
        summary = ", ".join(f"{ns} {Outcome(int(o)).label}"
                            for ns, o in zip(self.ns, self.referee.world.outcome[0]))
        self.get_logger().info(f"all UAVs finished: {summary}")
        if self.record_path:
            record = self.referee.record()
            record.update(step_mode="realtime", backend="mavlink", wall_time_s=self.now_s(),
                          parameters=params.values(self))
            write_record(self.record_path, record)
            self.get_logger().info(f"run record written to {self.record_path}")


def main(argv: list[str] | None = None) -> int:
    nodes: list[RefereeNode] = []

    def build():
        nodes.append(RefereeNode())
        return nodes

    return run_nodes(build, argv, done=lambda: bool(nodes) and nodes[0].finished
                     and nodes[0].exit_when_done, linger_s=0.5)


if __name__ == "__main__":
    sys.exit(main())
