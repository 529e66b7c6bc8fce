"""The planner node's lead time (how far ahead of the odometry a plan starts) must cover
the solve on the node's clock, also when a simulated clock runs faster than the wall."""

from __future__ import annotations

import rclpy

from berth_planner_ros.planner_node import PlannerNode


def test_lead_covers_a_replan_on_a_fast_simulated_clock():
    rclpy.init(args=["--ros-args", "-p", "autostart:=false", "-p", "replan_solve_time:=15.0"])
    try:
        node = PlannerNode()
        assert node.lead() == 0.0  # first plan: first_lead_time
        node._solves.append(19.0)  # a replan that took 19 s of node-clock time ...
        node._clock_rate = 2.0  # ... on a clock twice as fast as the wall (9.5 s wall)
        assert node.lead() > 19.0  # 1.3 x 19 s, the 15 s wall budget is 30 node-clock s
        node._clock_rate = 1.0  # real time: the wall budget bounds the lead
        assert node.lead() == 15.0
        node.destroy_node()
    finally:
        rclpy.shutdown()
