"""Loopback-only DDS for the integration tests (real rclpy, headless).

At import time, before any test imports rclpy: discovery range LOCALHOST, a random domain id
in 100-200 for this run, no static peers, the package's Fast DDS profile (SHM + UDPv4 on
127.0.0.1 only), and ROS_HOME/ROS_LOG_DIR in a temporary directory so that nothing is
written outside tmp. ``ros_env`` hands the same environment to subprocesses.
"""

from __future__ import annotations

import atexit
import os
import random
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PACKAGE_DIR = REPO / "ros2_ws" / "src" / "berth_planner_ros"
PROFILE = PACKAGE_DIR / "config" / "fastdds_localhost.xml"
VENV_BIN = Path(sys.executable).parent

_ROS_TMP = tempfile.mkdtemp(prefix="berth_ros_it_")
DOMAIN_ID = random.randint(100, 200)

os.environ.pop("ROS_STATIC_PEERS", None)
os.environ.update(
    {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "ROS_DOMAIN_ID": str(DOMAIN_ID),
        "FASTRTPS_DEFAULT_PROFILES_FILE": str(PROFILE),
        "FASTDDS_DEFAULT_PROFILES_FILE": str(PROFILE),
        "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
        "ROS_HOME": _ROS_TMP,
        "ROS_LOG_DIR": str(Path(_ROS_TMP) / "log"),
        "PYTHONUNBUFFERED": "1",
        "MPLBACKEND": "Agg",
    }
)


# the temporary ROS home goes when the test process ends
atexit.register(shutil.rmtree, _ROS_TMP, ignore_errors=True)


@pytest.fixture(scope="module")
def ros_env() -> dict[str, str]:
    """Environment for subprocesses that use ROS: the loopback settings of this run."""
    env = dict(os.environ)
    env.pop("ROS_STATIC_PEERS", None)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert Path(env["FASTRTPS_DEFAULT_PROFILES_FILE"]).is_file()
    return env


@pytest.fixture(scope="module")
def venv_bin() -> Path:
    return VENV_BIN


@pytest.fixture(scope="module")
def repo_root() -> Path:
    return REPO
