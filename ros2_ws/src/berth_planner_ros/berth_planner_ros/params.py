"""Declaring node parameters: one helper for all nodes (docs/ros_interface.md,
"Parameters")."""

from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor


def declare(node, name: str, default, description: str, bounds=None):
    """Declare ``name`` on ``node`` with its description and, for numbers, its range
    ``bounds`` = (low, high) (rclpy refuses values outside it); returns the value."""
    desc = ParameterDescriptor(description=description)
    if bounds is not None and isinstance(default, int) and not isinstance(default, bool):
        desc.integer_range = [IntegerRange(from_value=bounds[0], to_value=bounds[1], step=1)]
    elif bounds is not None:
        desc.floating_point_range = [
            FloatingPointRange(from_value=float(bounds[0]), to_value=float(bounds[1]))
        ]
    return node.declare_parameter(name, default, desc).value
