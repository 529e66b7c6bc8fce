"""ament_python package of the berthing planner's ROS 2 nodes.

``colcon build`` installs ``planner_node``, ``plan_tracker_node`` and ``mock_ship_node`` to
``lib/berth_planner_ros/`` (for ``ros2 run``); a plain ``pip install -e`` additionally gives
``berth-planner-node``, ``berth-plan-tracker-node`` and ``berth-mock-ship-node`` on the
PATH.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "berth_planner_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*"))),
        (f"share/{PACKAGE}/launch", sorted(glob("launch/*.launch.py"))),
        (f"share/{PACKAGE}/security", sorted(glob("security/*"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="berth planner maintainers",
    maintainer_email="berth-planner@example.org",
    description="ROS 2 nodes of the online berthing trajectory planner",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            f"planner_node = {PACKAGE}.planner_node:main",
            f"mock_ship_node = {PACKAGE}.mock_ship_node:main",
            f"berth-planner-node = {PACKAGE}.planner_node:main",
            f"berth-mock-ship-node = {PACKAGE}.mock_ship_node:main",
            f"plan_tracker_node = {PACKAGE}.tracker_node:main",
            f"berth-plan-tracker-node = {PACKAGE}.tracker_node:main",
        ],
    },
)
