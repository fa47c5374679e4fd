"""The message types the bags are written and read with (no rclpy): rosbags' Jazzy typestore
plus the stack's own ``uav_interfaces`` messages, registered from their installed ``.msg`` files
(one definition: the one rosidl built), so a bag's schema names them for any reader."""

from __future__ import annotations

import sys
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

OWN_PACKAGE = "uav_interfaces"


def own_definitions() -> dict[str, str]:
    """``uav_interfaces/msg/<Name>`` -> its ``.msg`` text, from the package's share directory."""
    try:
        share = Path(get_package_share_directory(OWN_PACKAGE))
    except (PackageNotFoundError, OSError):
        # no ament index on the path (a venv's console script run without scripts/env.sh):
        # scripts/build_interfaces.sh installs into the interpreter's own prefix
        share = Path(sys.prefix) / "share" / OWN_PACKAGE
        if not share.is_dir():
            raise RuntimeError(f"{OWN_PACKAGE} is not installed: run scripts/bootstrap.sh "
                               "(or colcon build on a ROS install)") from None
    return {f"{OWN_PACKAGE}/msg/{path.stem}": path.read_text() for path in sorted((share / "msg").glob("*.msg"))}


def build_store():
    store = get_typestore(Stores.ROS2_JAZZY)
    for name, text in own_definitions().items():
        store.register(get_types_from_msg(text, name))
    return store


STORE = build_store()
