"""ros2 launch berth_planner_ros berthing_demo.launch.py [case:=6]

Starts the mock ship at a paper case's start (with its wind), the planner with periodic
replanning and the plan tracker (feedback along the plan), all reading
config/planner.yaml. DDS stays on loopback: the launch sets
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and the package's Fast DDS profile unless the caller
has set them. (Not runnable in the pip-only environment: there is no `launch` on PyPI; the
same closed loop runs there with `berth-planner demo`.)
"""

import math
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, SetEnvironmentVariable
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from berth_planner_py.studies.cases import PAPER_CASES  # the paper's table of starts


def _nodes(context):
    share = get_package_share_directory("berth_planner_ros")
    params = os.path.join(share, "config", "planner.yaml")
    case = int(LaunchConfiguration("case").perform(context))
    start, wind_deg, wind_speed = PAPER_CASES[case]
    return [
        Node(
            package="berth_planner_ros",
            executable="mock_ship_node",
            name="mock_ship",
            parameters=[
                params,
                {
                    "initial_state": list(start),
                    "wind_speed": wind_speed,
                    "wind_direction": math.radians(wind_deg),
                },
            ],
        ),
        Node(
            package="berth_planner_ros",
            executable="planner_node",
            name="berth_planner",
            parameters=[params, {"replan_period": 10.0}],
        ),
        Node(
            package="berth_planner_ros",
            executable="plan_tracker_node",
            name="plan_tracker",
            parameters=[params],
        ),
    ]


def generate_launch_description():
    share = get_package_share_directory("berth_planner_ros")
    profile = os.path.join(share, "config", "fastdds_localhost.xml")
    env = []
    if not os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE"):
        env.append(SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"))
    if not os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE"):
        env.append(SetEnvironmentVariable("FASTRTPS_DEFAULT_PROFILES_FILE", profile))
    return LaunchDescription(
        [
            DeclareLaunchArgument("case", default_value="6", description="paper case 1-6"),
            *env,
            OpaqueFunction(function=_nodes),
        ]
    )
