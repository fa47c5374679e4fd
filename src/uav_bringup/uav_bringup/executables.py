"""The command line of a planned process: ``ros2 run`` where a ``ros2`` command exists, else the
executable found the way ``ros2 run`` finds it, through the ament index."""

from __future__ import annotations

import importlib.util
import os
import shutil
import sys
from pathlib import Path

from uav_bringup.plan import NodeSpec

NO_ENVIRONMENT = ("no ROS 2 environment: source your ROS 2 / colcon install (install/setup.bash), "
                  "or this checkout's scripts/env.sh")


def find_ros_environment() -> bool:
    """Whether the nodes' ROS 2 environment is there: rclpy and an ament index. Where none is
    sourced but this interpreter's prefix holds one (the project venv's ``ament_prefix``, which
    ``scripts/env.sh`` would put first), use it, so ``.venv/bin/uav-launch`` runs from anywhere."""
    if importlib.util.find_spec("rclpy") is None or importlib.util.find_spec("ament_index_python") is None:
        return False
    if os.environ.get("AMENT_PREFIX_PATH"):
        return True
    own = Path(sys.prefix) / "ament_prefix"
    if not (own / "share" / "ament_index").is_dir():
        return False
    os.environ["AMENT_PREFIX_PATH"] = f"{own}:{sys.prefix}"
    return True


def resolve_executable(package: str, executable: str) -> str:
    """``<prefix>/lib/<package>/<executable>`` found the way ``ros2 run`` finds it.

    As ros2run.api.get_executable_path: prefix = ament_index_python's get_package_prefix(package),
    then the one executable file of that name found walking ``<prefix>/lib/<package>`` (folders
    starting with a dot skipped). FileNotFoundError says what is missing in one line.
    """
    if not os.environ.get("AMENT_PREFIX_PATH"):
        raise FileNotFoundError(NO_ENVIRONMENT)
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        raise FileNotFoundError(f"package {package!r} not found in the ament index "
                                f"(AMENT_PREFIX_PATH={os.environ.get('AMENT_PREFIX_PATH', '')}): "
                                f"{NO_ENVIRONMENT}") from None
    base = Path(prefix) / "lib" / package
    matches = []
    for dirpath, dirnames, filenames in os.walk(base):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        matches += [Path(dirpath) / f for f in sorted(filenames)
                    if f == executable and os.access(Path(dirpath) / f, os.X_OK)]
    if not matches:
        raise FileNotFoundError(f"no executable {executable!r} under {base}")
    if len(matches) > 1:
        raise FileNotFoundError(f"several executables {executable!r} under {base}: {matches}")
    return str(matches[0])


def has_ros2_command() -> bool:
    return shutil.which("ros2") is not None


def node_command(package: str, executable: str, ros_args: list[str], use_ros2: bool | None = None) -> list[str]:
    """The command line that starts one node (``ros2 run`` if available)."""
    if use_ros2 is None:
        use_ros2 = has_ros2_command()
    head = ["ros2", "run", package, executable] if use_ros2 else [resolve_executable(package, executable)]
    return head + (["--ros-args", *ros_args] if ros_args else [])


def spec_command(spec: NodeSpec, use_ros2: bool | None = None) -> list[str]:
    """The command line of one planned process (``ros2 run`` for nodes if available)."""
    if use_ros2 is None:
        use_ros2 = has_ros2_command()
    head = (["ros2", "run", spec.package, spec.executable] if use_ros2 and spec.ros
            else [resolve_executable(spec.package, spec.executable)])
    return head + spec.ros_args()
