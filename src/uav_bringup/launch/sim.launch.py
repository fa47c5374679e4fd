"""``ros2 launch uav_bringup sim.launch.py uavs:=3 policy:=rltcw-sp lockstep:=true``: the whole stack.

The processes and their parameters come from ``uav_bringup.plan``, the plan ``uav-launch``
runs, so the two start the same stack; each UAV's policy node runs in a group under its
namespace. ``ros2 launch uav_bringup sim.launch.py --show-args`` lists the arguments.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, GroupAction, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node, PushRosNamespace
from launch_ros.substitutions import ExecutableInPackage

from uav_bringup.plan import LAUNCH_ARGUMENTS, config_from_launch_arguments, launch_node_kwargs, plan


def _actions(context):
    values = {name: LaunchConfiguration(name).perform(context) for name in LAUNCH_ARGUMENTS}
    actions = []
    for spec in plan(config_from_launch_arguments(values)):
        kwargs = launch_node_kwargs(spec)
        if not spec.ros:
            head = ExecutableInPackage(kwargs.pop("executable"), kwargs.pop("package"))
            actions.append(ExecuteProcess(cmd=[head, *kwargs.pop("arguments")], **kwargs))
            continue
        namespace = kwargs.pop("namespace", "")
        node = Node(**kwargs)
        actions.append(GroupAction([PushRosNamespace(namespace), node]) if namespace else node)
    return actions


def generate_launch_description() -> LaunchDescription:
    arguments = [DeclareLaunchArgument(name, default_value=default, description=text)
                 for name, (default, text) in LAUNCH_ARGUMENTS.items()]
    return LaunchDescription([*arguments, OpaqueFunction(function=_actions)])
