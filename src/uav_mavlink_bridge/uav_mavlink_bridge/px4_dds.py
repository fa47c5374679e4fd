"""PX4's uXRCE-DDS interface (px4_msgs over ROS 2) as plain numbers and dicts, pure (no rclpy).

The route without MAVLink: PX4 v1.14+ publishes ``/fmu/out/*`` and subscribes ``/fmu/in/*``
through its uXRCE-DDS client (``MicroXRCEAgent udp4 -p 8888`` on the companion). For offboard
velocity control a node publishes ``/fmu/in/offboard_control_mode`` (velocity = true) faster than
2 Hz (PX4 leaves OFFBOARD otherwise) and ``/fmu/in/trajectory_setpoint`` with position NaN and
velocity in NED; ``/fmu/in/vehicle_command`` arms and sets modes; ``/fmu/out/vehicle_odometry``
carries the state in NED/FRD. Vehicle instance N > 0 of a multi-vehicle setup lives in ROS
namespace ``/px4_N`` with MAVLink system id N + 1 (PX4's multi-vehicle start-up scripts).
Timestamps are microseconds. ``px4_msgs_adapter`` turns these dicts into px4_msgs messages.
"""

from __future__ import annotations

import math

from uav_mavlink_bridge import modes, ned
from uav_msgs_py.validation import BadMessage

TRAJECTORY_SETPOINT = "fmu/in/trajectory_setpoint"
OFFBOARD_CONTROL_MODE = "fmu/in/offboard_control_mode"
VEHICLE_COMMAND = "fmu/in/vehicle_command"
VEHICLE_ODOMETRY = "fmu/out/vehicle_odometry"
OFFBOARD_MIN_RATE_HZ = 2.0
"""PX4 needs OffboardControlMode faster than this to enter and stay in OFFBOARD."""

POSE_FRAME_NED, POSE_FRAME_FRD = 1, 2
VELOCITY_FRAME_NED, VELOCITY_FRAME_FRD, VELOCITY_FRAME_BODY_FRD = 1, 2, 3
VEHICLE_CMD_DO_SET_MODE, VEHICLE_CMD_COMPONENT_ARM_DISARM = 176, 400
NAN3 = [math.nan] * 3


def namespace(instance: int) -> str:
    """ROS namespace of PX4 instance ``instance``: '' for 0, ``/px4_N`` otherwise."""
    if int(instance) < 0:
        raise ValueError(f"PX4 instance must be >= 0, got {instance}")
    return "" if int(instance) == 0 else f"/px4_{int(instance)}"


def topic(instance: int, name: str) -> str:
    """Absolute topic of ``name`` (e.g. ``TRAJECTORY_SETPOINT``) for PX4 instance ``instance``."""
    return f"{namespace(instance)}/{name}"


def system_id(instance: int) -> int:
    """MAVLink system id (VehicleCommand.target_system) of PX4 instance ``instance``."""
    return int(instance) + 1


def offboard_rate_ok(rate_hz: float) -> bool:
    """Whether publishing OffboardControlMode at ``rate_hz`` keeps PX4 in OFFBOARD."""
    return rate_hz > OFFBOARD_MIN_RATE_HZ


def trajectory_setpoint(velocity_enu: tuple[float, float, float], timestamp_us: int,
                        yaw_enu: float | None = None) -> dict:
    """TrajectorySetpoint fields for a velocity-only set-point (position, acceleration, jerk NaN)."""
    return dict(timestamp=int(timestamp_us), position=list(NAN3),
                velocity=list(ned.enu_to_ned(*velocity_enu)), acceleration=list(NAN3),
                jerk=list(NAN3), yaw=math.nan if yaw_enu is None else ned.yaw_enu_to_ned(yaw_enu),
                yawspeed=math.nan)


def offboard_control_mode(timestamp_us: int) -> dict:
    """OffboardControlMode fields: velocity control only."""
    return dict(timestamp=int(timestamp_us), position=False, velocity=True, acceleration=False,
                attitude=False, body_rate=False, thrust_and_torque=False, direct_actuator=False)


def vehicle_command(command: int, timestamp_us: int, target_system: int, param1: float = 0.0,
                    param2: float = 0.0, param3: float = 0.0, source_system: int = 1) -> dict:
    """VehicleCommand fields for ``command`` to the autopilot of ``target_system``."""
    return dict(timestamp=int(timestamp_us), command=int(command), param1=float(param1),
                param2=float(param2), param3=float(param3), param4=0.0, param5=0.0, param6=0.0,
                param7=0.0, target_system=int(target_system), target_component=1,
                source_system=int(source_system), source_component=1, from_external=True)


def arm_command(timestamp_us: int, target_system: int, arm: bool = True) -> dict:
    return vehicle_command(VEHICLE_CMD_COMPONENT_ARM_DISARM, timestamp_us, target_system, 1.0 if arm else 0.0)


def offboard_mode_command(timestamp_us: int, target_system: int) -> dict:
    """DO_SET_MODE to OFFBOARD: param1 custom-mode flag, param2 PX4 main mode 6."""
    return vehicle_command(VEHICLE_CMD_DO_SET_MODE, timestamp_us, target_system, 1.0,
                           float(modes.PX4_MAIN_OFFBOARD))


def vehicle_odometry_to_enu(fields: dict) -> dict:
    """ENU/FLU state of VehicleOdometry fields: ``position`` (map-less local ENU), ``orientation``
    (x, y, z, w), ``velocity`` (world ENU), ``body_velocity`` and ``body_rates`` (FLU).

    Raises BadMessage for frames without a north reference (FRD world frames), unknown frames and
    NaN values.
    """
    if fields.get("pose_frame") != POSE_FRAME_NED:
        raise BadMessage(f"vehicle_odometry: pose_frame {fields.get('pose_frame')!r} refused "
                         "(NED only: an FRD world frame has no north to convert from)")
    values = [*fields["position"], *fields["q"], *fields["velocity"], *fields["angular_velocity"]]
    if not all(map(math.isfinite, values)):
        raise BadMessage("vehicle_odometry: non-finite value")
    w, x, y, z = fields["q"]
    orientation = ned.ned_quaternion_to_enu(w, x, y, z)
    vframe = fields.get("velocity_frame")
    if vframe == VELOCITY_FRAME_NED:
        velocity = ned.ned_to_enu(*fields["velocity"])
        body = ned.rotate_world_to_body(orientation, velocity)
    elif vframe == VELOCITY_FRAME_BODY_FRD:
        body = ned.frd_to_flu(*fields["velocity"])
        velocity = ned.rotate_body_to_world(orientation, body)
    else:
        raise BadMessage(f"vehicle_odometry: velocity_frame {vframe!r} refused (NED or BODY_FRD only)")
    return dict(position=ned.ned_to_enu(*fields["position"]), orientation=orientation,
                velocity=tuple(velocity), body_velocity=tuple(body),
                body_rates=ned.frd_to_flu(*fields["angular_velocity"]))
