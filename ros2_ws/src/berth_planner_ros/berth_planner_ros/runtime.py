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
    Ctrl-C or shutdown (a MultiThreadedExecutor when ``threads`` > 1), clean up. Exit code
    0 after Ctrl-C, also when it interrupted a callback; 2 for a bad parameter."""
    import signal
    import sys
    import threading

    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import (
        ExternalShutdownException,
        MultiThreadedExecutor,
        SingleThreadedExecutor,
    )

    default_to_localhost()
    interrupted = threading.Event()

    def on_sigint(signum, frame):  # Python's own handling, remembered; rclpy chains to it
        interrupted.set()
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, on_sigint)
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
    except Exception:
        if rclpy.ok() and not interrupted.is_set():
            raise
        # Ctrl-C (SIGINT) came while a callback ran, and what it interrupted raised (a
        # publish on the shut-down context, rcl's wait set, a CasADi call whose argument
        # conversion met the KeyboardInterrupt): the end asked for, not a failure
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0
