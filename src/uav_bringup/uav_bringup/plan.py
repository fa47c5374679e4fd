"""The launch plan: which processes one run of the stack starts, with which parameters (pure).

``uav-launch`` (``uav_bringup.launcher``) turns the plan into command lines (``ros2 run`` or the
ament-index executables) and ``launch/sim.launch.py`` into ``launch_ros`` actions, so the two
cannot drift. Each ``NodeSpec`` carries typed parameters; ``ros_args`` renders them as
``--ros-args`` and ``launch_node_kwargs`` as the keyword arguments of ``launch_ros.actions.Node``.
``LaunchConfig`` is the one source of the launch options: ``uav-launch``'s command line and
``sim.launch.py``'s arguments are generated from its fields (``uav_bringup.options``).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import yaml

from uav_bringup.options import (OptionError, from_launch_arguments, launch_arguments, option,
                                 parse_assignment)
from uav_msgs_py import topics
from uav_msgs_py.executors import DEFAULT_EXECUTOR, EXECUTORS

BACKENDS = ("sim", "mavlink")
CPU_AFFINITIES = ("auto", "all", "policies", "none")
"""How the launcher pins processes to CPUs (``LaunchConfig.cpus``, dealt in turn): ``all`` pins
every process in start order, ``policies`` only the policy processes (the rest float), ``none``
none; ``auto`` is ``all`` with one process per policy node and ``policies`` with containers
(docs/performance.md, "Processes pinned to the CPUs")."""
MAVLINK_PORT = 14540
"""PX4 SITL's first offboard port: emulated vehicle i talks on MAVLINK_PORT + i unless told."""

__all__ = ["BACKENDS", "CPU_AFFINITIES", "LAUNCH_ARGUMENTS", "LaunchConfig", "NodeSpec", "PlanError",
           "available_cpus", "config_from_launch_arguments", "launch_node_kwargs", "parse_assignment",
           "plan", "render"]


class PlanError(OptionError):
    """A launch configuration that cannot be run (the message names the argument)."""


@dataclass(frozen=True)
class LaunchConfig:
    """The launch options: ``uav-launch --help`` and ``sim.launch.py --show-args`` show these."""

    uavs: int = option(3, "number of UAVs (namespaces uav0..uav<N-1>)")
    scenario: str = option("paper", "scenario name or YAML path")
    policy: str = option("rltcw-sp", "policy variant of every policy node")
    model: str = option("", "model file for learned variants ('' = the shipped one)")
    seed: int = option(2_000_000, "case seed (as uav-eval --seed)")
    case: str = option("random", "case kind: random, swap or circle")
    lockstep: bool = option(False, "deterministic lockstep stepping")
    rate_hz: float | None = option(None, "realtime steps per second (default: the parameters "
                                   "file's, else 10)", kind="float", metavar="HZ")
    """None: not passed, so a parameters file or the node default decides (the same for the
    other tunables that default to None or '')."""
    cmd_timeout: float | None = option(None, "command timeout, sim s (default: the parameters "
                                       "file's, else 0.5)", kind="float", metavar="S")
    online_sinr_learning: bool = option(False, "policy nodes learn SINR online")
    inference: str = option("", "what runs the policy nodes' networks: numpy, onnx (onnxruntime) "
                            "or torch (default: the parameters file's, else numpy)")
    container: int = option(0, "host K policy nodes per process (policy_container); 0: one "
                            "process each", metavar="K")
    executor: str = option(DEFAULT_EXECUTOR, "rclpy executor of every node process: events "
                           "(rclpy's EventsExecutor, about half the per-message cost) or single "
                           "(SingleThreadedExecutor)", choices=EXECUTORS)
    cpu_affinity: str = option("auto", "pin processes to the launcher's CPUs in turn: all (every "
                               "process, in start order), policies (the policy processes; the rest "
                               "float), none, or auto (all with one process per policy node, "
                               "policies with containers)", choices=CPU_AFFINITIES)
    cpus: tuple[int, ...] = ()
    """The CPUs ``cpu_affinity`` deals processes over (the launcher's own: its affinity)."""
    params_file: str = option("", "ROS parameters file passed to every node (e.g. "
                              "src/uav_bringup/config/stack.params.yaml)", metavar="FILE")
    sim_params: dict = option({}, "extra sim_world_node (or referee) parameter",
                              flag="--sim-param", launch=False)
    policy_params: dict = option({}, "extra policy node parameter", flag="--policy-param",
                                 launch=False)
    cellular: bool = option(True, "start the cellular node")
    record: str = option("", "record every topic into a rosbag2 (MCAP) bag in DIR", metavar="DIR")
    record_topics: str = option("", "with a recording: only the topics matching this regex",
                                metavar="REGEX")
    backend: str = option("sim", "sim: the world simulator; mavlink: one MAVLink bridge per UAV "
                          "(to emulated vehicles, or real ones with vehicle URLs) and a referee "
                          "judging outcomes", choices=BACKENDS)
    vehicle_urls: tuple[str, ...] = option((), "mavlink backend: one vehicle's MAVLink URL per UAV, "
                                           "in order (default: an emulated vehicle per UAV on "
                                           "loopback UDP)", flag="--vehicle-url", metavar="URL")
    respawn: bool = option(True, "restart a policy or cellular node that dies")
    run_record: str = option("", "the simulator writes the run record (JSON) here", cli=False)
    loop: bool = option(False, "fly the next case (seed + 1) whenever every UAV has finished, "
                        "until stopped")
    mavlink_port: int = option(0, "mavlink backend, emulated vehicles: UAV i talks on loopback UDP "
                               "PORT + i (0: 14540, as PX4 SITL; uav-launch's isolated runs: a "
                               "range of the run's own)", metavar="PORT")
    emulator_args: tuple[str, ...] = option((), "mavlink backend: an option for every emulated "
                                            "vehicle, e.g. --emulator-arg=--tau=0.1",
                                            flag="--emulator-arg", metavar="OPTION", launch=False)

    def check(self) -> None:
        """Raise PlanError naming the first argument out of range."""
        if self.uavs < 1:
            raise PlanError(f"uavs must be >= 1, got {self.uavs}")
        if self.container < 0:
            raise PlanError(f"container must be >= 0, got {self.container}")
        if self.rate_hz is not None and not (self.rate_hz > 0 and math.isfinite(self.rate_hz)):
            raise PlanError(f"rate_hz must be > 0, got {self.rate_hz}")
        if self.executor not in EXECUTORS:
            raise PlanError(f"executor must be one of {', '.join(EXECUTORS)}, got {self.executor!r}")
        if self.cpu_affinity not in CPU_AFFINITIES:
            raise PlanError(f"cpu_affinity must be one of {', '.join(CPU_AFFINITIES)}, "
                            f"got {self.cpu_affinity!r}")
        if self.backend not in BACKENDS:
            raise PlanError(f"backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}")
        if self.backend == "mavlink" and self.lockstep:
            raise PlanError("lockstep needs the simulator backend (autopilots run in real time)")
        if self.vehicle_urls and len(self.vehicle_urls) != self.uavs:
            raise PlanError(f"vehicle_urls lists {len(self.vehicle_urls)} URLs for {self.uavs} UAVs")


@dataclass(frozen=True)
class NodeSpec:
    """One process of the run: a ROS node (``ros``) or a plain executable (an emulator)."""

    name: str
    package: str
    executable: str
    namespace: str = ""
    parameters: dict = field(default_factory=dict)
    params_files: tuple[str, ...] = ()
    arguments: tuple[str, ...] = ()
    ros: bool = True
    respawn: bool = False
    cpus: tuple[int, ...] = ()
    """CPUs the process may run on (its affinity, inherited by every thread); () = any."""

    def ros_args(self) -> list[str]:
        """Everything after the executable on a command line (``--ros-args ...`` for nodes)."""
        if not self.ros:
            return list(self.arguments)
        out = list(self.arguments) + ["--ros-args"]
        if self.namespace:
            out += ["-r", f"__ns:=/{self.namespace}"]
        for path in self.params_files:  # first: the plan's own -p values below win over a file
            out += ["--params-file", path]
        for name, value in self.parameters.items():
            out += ["-p", f"{name}:={render(value)}"]
        return out if len(out) > len(self.arguments) + 1 else list(self.arguments)


def render(value) -> str:
    """A parameter value as ``-p name:=<value>`` spells it (YAML, as rcl parses it)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(render(v) for v in value) + "]"
    text = str(value)
    try:
        plain = yaml.safe_load(text) == text
    except yaml.YAMLError:
        plain = False
    return text if plain else "'" + text.replace("'", "''") + "'"  # a string rcl must not retype


def launch_node_kwargs(spec: NodeSpec) -> dict:
    """Keyword arguments of ``launch_ros.actions.Node`` for a node; for a plain executable, those
    of ``ExecuteProcess`` less ``cmd``'s head (``ExecutableInPackage(executable, package)``)."""
    if not spec.ros:
        return {"name": spec.name, "package": spec.package, "executable": spec.executable,
                "arguments": list(spec.arguments), "output": "screen", "respawn": spec.respawn}
    kwargs = {"package": spec.package, "executable": spec.executable,
              "output": "screen", "parameters": [dict(spec.parameters), *spec.params_files],
              "respawn": spec.respawn}
    if spec.namespace:
        kwargs["namespace"] = spec.namespace
    if spec.arguments:
        kwargs["arguments"] = list(spec.arguments)
    if spec.cpus:
        kwargs["prefix"] = f"taskset -c {','.join(map(str, spec.cpus))}"
    return kwargs


LAUNCH_ARGUMENTS: dict[str, tuple[str, str]] = launch_arguments(LaunchConfig)
"""``sim.launch.py``'s arguments: name -> (default as text, description), from LaunchConfig."""


def config_from_launch_arguments(values: dict[str, str]) -> LaunchConfig:
    """A LaunchConfig from ``sim.launch.py``'s string arguments; PlanError names a bad one."""
    try:
        return from_launch_arguments(LaunchConfig, values, cpus=available_cpus())
    except OptionError as exc:
        raise PlanError(str(exc)) from None


def available_cpus() -> tuple[int, ...]:
    """The CPUs this process may run on, the ones ``cpu_affinity`` deals the run's processes over."""
    return tuple(sorted(os.sched_getaffinity(0)))


POLICY_EXECUTABLES = ("policy_node", "policy_container")


def pin_to_cpus(specs: list[NodeSpec], config: LaunchConfig) -> list[NodeSpec]:
    """The specs with their CPUs: the processes ``cpu_affinity`` pins, in start order, each to
    the next CPU in turn. Left to itself, Linux wakes a process next to the one that woke it,
    and a step's policy processes queued on the simulator's CPU while the other idled. Pinned
    too, the simulator and the cellular node starve beside a container that decides 32 UAVs in
    one go, so with containers they float (``auto``)."""
    mode = config.cpu_affinity
    if mode == "auto":
        mode = "policies" if config.container > 0 else "all"
    if mode == "none" or len(config.cpus) < 2:
        return specs
    out, k = [], 0
    for spec in specs:
        if mode == "all" or spec.executable in POLICY_EXECUTABLES:
            spec, k = replace(spec, cpus=(config.cpus[k % len(config.cpus)],)), k + 1
        out.append(spec)
    return out


def plan(config: LaunchConfig) -> list[NodeSpec]:
    """The processes of one run, in start order (recorder first, so it misses nothing)."""
    config.check()
    files = (str(Path(config.params_file).resolve()),) if config.params_file else ()
    common = {"scenario": config.scenario, "executor": config.executor}
    specs: list[NodeSpec] = []
    if config.record:
        # odometry_after_commands / _topics: the simulator's wait for the recorder's odometry
        # subscriptions covers the commands and the cellular node's topics too (a participant
        # started under load can be discovered seconds late); custom_data: the run's description
        # in the bag, for uav-analyze
        described = (("policy", config.policy), ("scenario", config.scenario), ("seed", config.seed),
                     ("case", config.case))
        recorder = {"output": str(Path(config.record).resolve()), **common, "odometry_after_commands": True,
                    "custom_data": [f"{k}={v}" for k, v in described]}
        if config.cellular:
            recorder["odometry_after_topics"] = [topics.GBS, topics.COVERAGE] + [
                topics.uav_topic(i, topics.SINR) for i in range(config.uavs)]
        if config.record_topics:
            recorder["topics"] = config.record_topics
        specs.append(NodeSpec("flight_recorder", "uav_flight_data", "flight_recorder",
                              parameters=recorder, params_files=files))
    # Each policy process subscribes once to every odometry topic (a container shares one
    # subscription among its hosted nodes), as do the cellular node and the recorder; the
    # simulator waits for all of them before step 0.
    policy_processes = -(-config.uavs // config.container) if config.container > 0 else config.uavs
    listeners = policy_processes + int(config.cellular) + int(bool(config.record))
    if config.backend == "sim":
        sim = {**common, "uavs": config.uavs, "seed": config.seed, "case": config.case,
               **{name: float(value) for name, value in (("rate_hz", config.rate_hz),
                                                          ("cmd_timeout", config.cmd_timeout))
                  if value is not None},
               "step_mode": "lockstep" if config.lockstep else "realtime",
               "expect_subscribers": listeners, "cmd_vel_commander": topics.POLICY_NODE}
        if config.run_record:
            sim["record"] = config.run_record
        if config.loop:
            sim["loop"] = True
        sim.update(config.sim_params)
        specs.append(NodeSpec("sim_world_node", "uav_sim_world", "sim_world_node",
                              parameters=sim, params_files=files))
    else:
        specs += mavlink_backend(config, common, files)
    if config.cellular:
        specs.append(NodeSpec("cellular_node", "uav_cellular_model", "cellular_node",
                              parameters={**common, "use_sim_time": True, "seed": config.seed},
                              params_files=files, respawn=config.respawn))
    policy = {**common, "use_sim_time": True, "variant": config.policy, "fleet_size": config.uavs,
              "online_sinr_learning": config.online_sinr_learning}
    if config.model:
        policy["model"] = str(Path(config.model).resolve())
    if config.inference:
        policy["inference"] = config.inference
    if config.lockstep:
        policy["sync_timeout"] = 2.0
    else:  # realtime: no decision waits for the cellular node (nothing in it is deterministic)
        policy["wait_for_sinr"] = False
    policy.update(config.policy_params)
    if config.container > 0:
        for first in range(0, config.uavs, config.container):
            ids = list(range(first, min(first + config.container, config.uavs)))
            specs.append(NodeSpec(f"policy_container_{first}", "uav_nav_policy", "policy_container",
                                  parameters={**policy, "uavs": ids}, params_files=files,
                                  respawn=config.respawn))
    else:
        for i in range(config.uavs):
            specs.append(NodeSpec(f"policy_uav{i}", "uav_nav_policy", "policy_node",
                                  namespace=topics.uav_ns(i), parameters=dict(policy),
                                  params_files=files, respawn=config.respawn))
    return pin_to_cpus(specs, config)


def mavlink_backend(config: LaunchConfig, common: dict, files: tuple[str, ...]) -> list[NodeSpec]:
    """The simulator's place taken by autopilots: the referee (goals, clock, outcomes), and per
    UAV a MAVLink bridge and, unless real vehicles' URLs are given, an emulated vehicle booted
    hovering at the flight altitude over the case's start (its local origin). An emulated
    vehicle responds with the scenario's velocity time constant, or its own default where the
    scenario's vehicle is ideal (τ = 0)."""
    from uav_msgs_py.scenario import load_scenario
    from uav_sim_world.cases import CaseGenerator

    scenario = load_scenario(config.scenario)
    case = CaseGenerator(scenario).make(config.case, config.uavs, config.seed)
    tau = scenario.uav.velocity_time_constant_s
    response = ("--tau", f"{tau:g}") if tau > 0 else ()
    referee = {**common, "uavs": config.uavs, "seed": config.seed, "case": config.case,
               "cmd_vel_commander": topics.POLICY_NODE}
    if config.run_record:
        referee["record"] = config.run_record
    referee.update(config.sim_params)
    specs = [NodeSpec("referee_node", "uav_sim_world", "referee_node", parameters=referee,
                      params_files=files)]
    for i, ((x, y), (gx, gy)) in enumerate(zip(case.starts, case.goals)):
        origin = [float(x), float(y), 0.0]
        heading = math.atan2(float(gy - y), float(gx - x))  # facing the goal, as the world starts
        if config.vehicle_urls:
            url = config.vehicle_urls[i]
        else:
            port = (config.mavlink_port or MAVLINK_PORT) + i
            url = f"udpin:127.0.0.1:{port}"
            specs.append(NodeSpec(
                f"vehicle_uav{i}", "uav_mavlink_bridge", "mavlink_vehicle_emulator", ros=False,
                arguments=("--url", f"udpout:127.0.0.1:{port}", "--system-id", str(i + 1),
                           "--origin", ",".join(f"{v:g}" for v in origin),
                           "--heading", repr(heading),
                           "--airborne", f"{scenario.uav.altitude_m:g}", *response,
                           *config.emulator_args)))
        specs.append(NodeSpec(
            f"bridge_uav{i}", "uav_mavlink_bridge", "mavlink_bridge", namespace=topics.uav_ns(i),
            parameters={**common, "use_sim_time": True, "connection_url": url, "target_system": i + 1,
                        "origin": origin, "arm_and_takeoff": True, "cmd_vel_commander": topics.POLICY_NODE},
            params_files=files))
    return specs
