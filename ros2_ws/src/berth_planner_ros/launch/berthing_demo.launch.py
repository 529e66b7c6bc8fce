"""ros2 launch berth_planner_ros berthing_demo.launch.py [case:=6]

Starts the mock ship at a paper case's start (with its wind) and the planner with periodic
replanning, both reading config/planner.yaml. DDS stays on loopback: the launch sets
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

# Mwange et al., Table "Summary of Initial Conditions" (x0, u, y0, v_m, psi, r), wind from
# [deg], wind speed [m/s]; the same data as berth_planner_py.studies.cases.PAPER_CASES.
CASES = {
    1: ((60.0, 0.74, 0.0, 0.0, 3.14, 0.0), 0.0, 1.0),
    2: ((55.2, 0.58, -6.0, 0.0, 2.36, 0.0), 45.0, 0.75),
    3: ((57.6, 0.58, 10.0, 0.0, 3.93, 0.0), 250.0, 0.5),
    4: ((52.8, 0.47, -10.0, 0.0, 1.57, 0.0), 45.0, 0.25),
    5: ((24.0, 0.34, 6.0, 0.0, 3.77, 0.0), 90.0, 0.5),
    6: ((28.8, 0.29, 0.0, 0.0, 3.14, 0.0), 315.0, 0.75),
}


def _nodes(context):
    share = get_package_share_directory("berth_planner_ros")
    params = os.path.join(share, "config", "planner.yaml")
    start, wind_deg, wind_speed = CASES[int(LaunchConfiguration("case").perform(context))]
    return [
        Node(package="berth_planner_ros", executable="mock_ship_node", name="mock_ship",
             parameters=[params, {"initial_state": list(start), "wind_speed": wind_speed,
                                  "wind_direction": math.radians(wind_deg)}]),
        Node(package="berth_planner_ros", executable="planner_node", name="berth_planner",
             parameters=[params, {"replan_period": 10.0}]),
    ]


def generate_launch_description():
    share = get_package_share_directory("berth_planner_ros")
    profile = os.path.join(share, "config", "fastdds_localhost.xml")
    env = []
    if not os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE"):
        env.append(SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"))
    if not os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE"):
        env.append(SetEnvironmentVariable("FASTRTPS_DEFAULT_PROFILES_FILE", profile))
    return LaunchDescription([
        DeclareLaunchArgument("case", default_value="6", description="paper case 1-6"),
        *env,
        OpaqueFunction(function=_nodes),
    ])
