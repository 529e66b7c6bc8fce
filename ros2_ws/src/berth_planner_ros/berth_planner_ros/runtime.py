"""Process set-up shared by the nodes: DDS stays on this machine unless told otherwise."""

from __future__ import annotations

import os


def default_to_localhost() -> None:
    """Jazzy discovers on the whole subnet when ROS_AUTOMATIC_DISCOVERY_RANGE is unset or
    empty; default it to LOCALHOST (an explicit setting is respected). Call before
    ``rclpy.init``."""
    if not os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE"):
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


def run_node(make_node, threads: int = 1, args=None) -> int:
    """Initialise rclpy (loopback default), spin the node made by ``make_node`` until
    Ctrl-C or shutdown (a MultiThreadedExecutor when ``threads`` > 1), clean up."""
    import sys

    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import (
        ExternalShutdownException,
        MultiThreadedExecutor,
        SingleThreadedExecutor,
    )

    default_to_localhost()
    rclpy.init(args=args if args is not None else sys.argv)
    node = None
    try:
        try:
            node = make_node()
        except (ParameterException, ValueError) as exc:  # out of range, or a node's own check
            print(f"error: bad parameter: {exc}", file=sys.stderr)
            return 2
        executor = (
            MultiThreadedExecutor(num_threads=threads) if threads > 1 else SingleThreadedExecutor()
        )
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0
