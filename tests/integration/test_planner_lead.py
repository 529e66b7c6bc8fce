"""The planner node's lead time (how far ahead of the odometry a plan starts) must cover
the solve on the ship's clock, also when a simulated clock runs faster than the wall."""

from __future__ import annotations

import pytest
import rclpy

from berth_planner_ros.planner_node import OdomSample, PlannerNode


def test_lead_covers_a_replan_on_a_fast_simulated_clock():
    rclpy.init(args=["--ros-args", "-p", "autostart:=false", "-p", "replan_solve_time:=15.0"])
    try:
        node = PlannerNode()
        assert node.lead() == 0.0  # first plan: first_lead_time
        node._solves.append(9.5)  # a replan that took 9.5 s of wall time ...
        assert node.lead() == pytest.approx(1.3 * 9.5)  # ... in real time
        # a simulated clock held for 2 s (the mock ship waits for the first plan), then 2x
        node._odom_times.extend([(98.0, 50.0), (100.0, 50.0), (103.0, 56.0)])
        assert node.clock_rate() == 2.0
        assert node.lead() == pytest.approx(2.0 * 1.3 * 9.5)  # 19 ship-clock s
        node._solves.append(40.0)  # the wall budget bounds the lead
        assert node.lead() == 2.0 * 15.0
        node.destroy_node()
    finally:
        rclpy.shutdown()


def test_lateness_is_measured_on_the_ships_clock():
    """Odometry stamps 40 s behind the node clock (a mock ship that held its clock for the
    first plan): a plan that starts 1 s after the latest stamp is not late."""
    rclpy.init(args=["--ros-args", "-p", "autostart:=false"])
    try:
        node = PlannerNode()
        now = node._now()
        node._odom = OdomSample((0.0,) * 6, stamp=now - 40.0, received=now)
        assert -1.01 < node.lateness(now - 40.0 + 1.0) < -0.9  # starts in a second
        assert 1.9 < node.lateness(now - 40.0 - 2.0) < 2.1  # started 2 s ago
        node.destroy_node()
    finally:
        rclpy.shutdown()
