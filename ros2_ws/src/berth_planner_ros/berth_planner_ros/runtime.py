"""Process set-up shared by the nodes: DDS stays on this machine unless told otherwise."""

from __future__ import annotations

import os


def default_to_localhost() -> None:
    """Jazzy discovers on the whole subnet when ROS_AUTOMATIC_DISCOVERY_RANGE is unset or
    empty; default it to LOCALHOST (an explicit setting is respected). Call before
    ``rclpy.init``."""
    if not os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE"):
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
