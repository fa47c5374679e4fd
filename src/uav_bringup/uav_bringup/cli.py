"""Run the stack from a shell: the simulator (or autopilot bridges), the cellular node and a
policy node per UAV, supervised, with the outcome table at the end.

``uav-launch`` is also ``ros2 run uav_bringup launch``:

    uav-launch --uavs 3 --scenario paper --policy orca --lockstep

Each node starts as ``ros2 run <pkg> <exe> --ros-args ...`` when a ``ros2`` command exists,
otherwise as the same executable resolved through the ament index. Which processes run, with
which parameters, is the launch plan of ``uav_bringup.plan`` (the one ``ros2 launch uav_bringup
sim.launch.py`` uses). Exit status: 0 on a completed run, 1 if a node failed, 124 on timeout, 130
on Ctrl-C, 2 on bad arguments or a missing ROS 2 environment.
"""

from __future__ import annotations

import argparse
import sys

from uav_bringup.executables import NO_ENVIRONMENT, find_ros_environment
from uav_bringup.launcher import LauncherOptions, run
from uav_bringup.options import OptionError, add_options, from_namespace
from uav_bringup.plan import LaunchConfig


def build_parser() -> argparse.ArgumentParser:
    """The options: the launch plan's (LaunchConfig), then the launcher's own (LauncherOptions)."""
    parser = argparse.ArgumentParser(prog="uav-launch", description=__doc__.split("\n\n")[0])
    add_options(parser.add_argument_group("the launch plan"), LaunchConfig)
    add_options(parser.add_argument_group("the launcher"), LauncherOptions)
    return parser


def parse(argv: list[str] | None = None) -> tuple[LaunchConfig, LauncherOptions]:
    """The plan's configuration and the launcher's options from a command line."""
    parser = build_parser()
    namespace = parser.parse_args(argv)
    try:
        return from_namespace(LaunchConfig, namespace), from_namespace(LauncherOptions, namespace)
    except OptionError as exc:
        parser.error(str(exc))


def main(argv: list[str] | None = None) -> int:
    config, options = parse(argv)
    if not find_ros_environment():
        print(f"uav-launch: error: {NO_ENVIRONMENT}", file=sys.stderr)
        return 2
    return run(config, options)


if __name__ == "__main__":
    sys.exit(main())
