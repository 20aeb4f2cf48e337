"""Starts pmf_node the ROS way.

    ros2 launch pmf_node pmf.launch.py
    ros2 launch pmf_node pmf.launch.py namespace:=left name:=pmf \
        params_file:=/path/to/params.yaml use_sim_time:=true target_pose:=/servo/pose_cmd

Every setting is a launch argument: the node's name and namespace, its
parameters file (default: the installed config/pmf_node.yaml), the task
made active at start-up (default: the installed painting task; '' for
none), use_sim_time, and where the target and the wrench go. For two arms,
include this file twice with namespaces 'left' and 'right'.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description():
    share = get_package_share_directory("pmf_node")
    config = os.path.join(share, "config")
    args = [
        DeclareLaunchArgument("name", default_value="pmf_node", description="node name"),
        DeclareLaunchArgument("namespace", default_value="", description="node namespace (e.g. left)"),
        DeclareLaunchArgument("params_file", default_value=os.path.join(config, "pmf_node.yaml"),
                              description="ROS parameters file"),
        DeclareLaunchArgument("task_file", default_value=os.path.join(config, "tasks", "painting.yaml"),
                              description="task made active at start-up ('' for none)"),
        DeclareLaunchArgument("use_sim_time", default_value="false", description="stamps from /clock"),
        DeclareLaunchArgument("master_pose", default_value="master_pose", description="master pose input"),
        DeclareLaunchArgument("target_pose", default_value="target_pose", description="target output"),
        DeclareLaunchArgument("guidance_wrench", default_value="guidance_wrench",
                              description="wrench output"),
    ]
    node = Node(
        package="pmf_node",
        executable="pmf_node",
        name=LaunchConfiguration("name"),
        namespace=LaunchConfiguration("namespace"),
        output="screen",
        parameters=[
            LaunchConfiguration("params_file"),
            {
                "task_file": LaunchConfiguration("task_file"),
                "use_sim_time": ParameterValue(LaunchConfiguration("use_sim_time"), value_type=bool),
            },
        ],
        remappings=[
            ("master_pose", LaunchConfiguration("master_pose")),
            ("target_pose", LaunchConfiguration("target_pose")),
            ("guidance_wrench", LaunchConfiguration("guidance_wrench")),
        ],
    )
    return LaunchDescription(args + [node])
