"""px4_msgs messages from and to ``px4_dds`` dicts, where px4_msgs is installed (ROS-dependent).

px4_msgs is not on PyPI; it is built from PX4's ``px4_msgs`` repository (matching the PX4
release) in a colcon workspace. The import is guarded: without it ``AVAILABLE`` is False and the
builders raise RuntimeError with that explanation. Fields a message version lacks (e.g.
``thrust_and_torque`` before PX4 v1.15) are skipped. Not exercised by this repository's tests:
px4_msgs is not installable here.
"""

from __future__ import annotations

try:
    from px4_msgs.msg import OffboardControlMode, TrajectorySetpoint, VehicleCommand
    AVAILABLE = True
except ImportError:
    OffboardControlMode = TrajectorySetpoint = VehicleCommand = None
    AVAILABLE = False

MISSING = ("px4_msgs is not installed: build https://github.com/PX4/px4_msgs (the branch of your "
           "PX4 release) in a colcon workspace and source it")


def _fill(cls, fields: dict):
    if not AVAILABLE:
        raise RuntimeError(MISSING)
    msg = cls()
    for name, value in fields.items():
        if hasattr(msg, name):
            setattr(msg, name, value)
    return msg


def trajectory_setpoint_msg(fields: dict):
    """px4_msgs/TrajectorySetpoint of ``px4_dds.trajectory_setpoint`` fields."""
    return _fill(TrajectorySetpoint, fields)


def offboard_control_mode_msg(fields: dict):
    """px4_msgs/OffboardControlMode of ``px4_dds.offboard_control_mode`` fields."""
    return _fill(OffboardControlMode, fields)


def vehicle_command_msg(fields: dict):
    """px4_msgs/VehicleCommand of ``px4_dds.vehicle_command`` fields."""
    return _fill(VehicleCommand, fields)


def odometry_fields(msg) -> dict:
    """The fields of a px4_msgs/VehicleOdometry that ``px4_dds.vehicle_odometry_to_enu`` reads."""
    return dict(pose_frame=msg.pose_frame, position=list(msg.position), q=list(msg.q),
                velocity_frame=msg.velocity_frame, velocity=list(msg.velocity),
                angular_velocity=list(msg.angular_velocity))
