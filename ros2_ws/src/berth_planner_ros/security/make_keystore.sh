#!/usr/bin/env bash
# Make an SROS2 keystore with the berth planner's enclaves (planner, plan tracker, mock
# ship/ship driver, operator) from berth_policy.xml: usage  make_keystore.sh KEYSTORE_DIR
# Needs a ROS 2 Jazzy system with sros2 and a Fast DDS built with its security plugins
# (the apt packages; the PyPI wheels are not). docs/ros_interface.md, "SROS2 enclaves".
set -euo pipefail
keystore="${1:?usage: make_keystore.sh KEYSTORE_DIR}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ros2 security generate_artifacts -k "$keystore" -p "$here/berth_policy.xml"
echo "keystore $keystore: enclaves /berth/planner, /berth/tracker, /berth/mock_ship, /berth/operator"
echo "run with ROS_SECURITY_KEYSTORE=$keystore ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce"
