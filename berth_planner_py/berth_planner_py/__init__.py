"""berth_planner_py: ROS-free core of the online berthing trajectory planner.

Frames inside the library (see ``frames.py`` for the ROS side):
MMG earth frame x0 forward ("north"), y0 starboard ("east"), psi clockwise from x0;
ship frame u forward, v starboard, r clockwise, origin at midship. SI units, radians.
"""

__version__ = "0.1.0"
