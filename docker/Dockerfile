# Berth planner on ROS 2 Jazzy: builds ros2_ws with colcon and runs the closed-loop demo.
# Build from the repository root:  docker build -f docker/Dockerfile -t berth-planner .
# (Not buildable on the development machine, which has no Docker engine; checked by
# tests/unit/test_docker_files.py.)
FROM ros:jazzy

SHELL ["/bin/bash", "-o", "pipefail", "-c"]

RUN apt-get update \
    && apt-get install -y --no-install-recommends python3-venv python3-pip ros-jazzy-sros2 \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/berth_planner
COPY README.md ./
COPY berth_msgs_json/ berth_msgs_json/
COPY berth_planner_py/ berth_planner_py/
COPY ros2_ws/src/ ros2_ws/src/

# The core's pinned dependencies in a venv that also sees the system's ROS packages; the
# nodes' package too, for the demo's `berth-planner-node` and `berth-mock-ship-node`.
RUN python3 -m venv --system-site-packages /opt/venv \
    && /opt/venv/bin/pip install --no-cache-dir ./berth_msgs_json ./berth_planner_py \
        ./ros2_ws/src/berth_planner_ros

# The venv first on PATH: the colcon-installed nodes start with `/usr/bin/env python3`
# (setup.cfg), so `ros2 run` uses the venv's python, which has the core.
ENV PATH=/opt/venv/bin:$PATH

RUN source /opt/ros/jazzy/setup.bash \
    && cd ros2_ws \
    && colcon build --event-handlers console_direct-

# DDS stays inside the container's loopback unless the user overrides these.
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    FASTRTPS_DEFAULT_PROFILES_FILE=/opt/berth_planner/ros2_ws/src/berth_planner_ros/config/fastdds_localhost.xml

# SROS2 (docs/ros_interface.md, "SROS2 enclaves"): the policy and the keystore script are
# installed to ros2_ws/install/berth_planner_ros/share/berth_planner_ros/security/; make the
# keystore when the container starts (never bake private keys into the image), e.g.
#   ros2_ws/src/berth_planner_ros/security/make_keystore.sh /keystore
CMD ["bash", "-c", "source /opt/ros/jazzy/setup.bash && source ros2_ws/install/setup.bash && berth-planner demo --out /tmp/demo"]
