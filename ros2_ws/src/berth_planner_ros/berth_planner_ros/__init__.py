"""ROS 2 nodes of the berthing planner (thin wrappers around ``berth_planner_py``)."""
