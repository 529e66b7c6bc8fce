"""The one berthed rule (acceptance.py), as a table, and the signed clearance."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from berth_planner_py.acceptance import (
    DOCKING_ACCEPTANCE,
    is_berthed,
    min_clearance,
    plan_end_tolerance,
    terminal_error,
    within,
)
from berth_planner_py.port import DockingPose, Port
from berth_planner_py.problem import GoalTolerance

GOAL = DockingPose(-3.0, -1.0, math.pi)


def at(dx=0.0, dy=0.0, dpsi=0.0, u=0.0, v=0.0, r=0.0):
    return (GOAL.x + dx, u, GOAL.y + dy, v, GOAL.psi + dpsi, r)


@pytest.mark.parametrize(
    "state, berthed",
    [
        (at(), True),
        (at(dx=0.29), True),
        (at(dx=0.31), False),
        (at(dx=0.2, dy=0.25), False),  # 0.32 m off: distance, not per axis
        (at(dpsi=0.049), True),
        (at(dpsi=0.051), False),
        (at(dpsi=2 * math.pi + 0.01), True),  # headings wrap
        (at(dpsi=-0.049), True),
        (at(u=0.024), True),
        (at(u=0.018, v=0.018), False),  # |(u, v)| = 0.0255 m/s: the speed, not the larger one
        (at(v=-0.024), True),
        (at(r=0.0099), True),
        (at(r=-0.011), False),  # still turning
    ],
)
def test_berthed_table(state, berthed):
    assert is_berthed(state, GOAL) is berthed


def test_the_rule_works_on_many_states_at_once():
    S = np.array([at(), at(dx=0.31), at(r=0.02)])
    np.testing.assert_array_equal(within(terminal_error(S, GOAL), DOCKING_ACCEPTANCE), [1, 0, 0])


def test_a_plan_end_is_verified_with_the_resimulation_slack():
    tol = plan_end_tolerance(GoalTolerance(position=0.2, heading=0.04, speed=0.015))
    assert tol.position == pytest.approx(0.22) and tol.heading == pytest.approx(0.043)
    assert tol.speed == pytest.approx(math.sqrt(2) * 0.015 + 1e-3)
    assert within(terminal_error(at(dx=0.219, u=0.015, v=0.015, r=0.5), GOAL), tol)


def test_clearance_is_positive_inside_and_the_depth_over_land():
    port = Port("box", "test", shapely.box(0.0, 0.0, 10.0, 10.0))
    inside = shapely.box(4.0, 4.0, 6.0, 6.0)
    near = shapely.box(8.5, 4.0, 9.5, 6.0)
    over = shapely.box(9.0, 4.0, 11.0, 6.0)
    assert min_clearance(port, np.array([inside, near])) == pytest.approx(0.5)
    assert min_clearance(port, np.array([inside, over, near])) == pytest.approx(-1.0, abs=2e-3)


def test_every_plan_end_is_a_berthing():
    """The corner of a plan's end box (every goal tolerance at its limit, u and v bounded
    separately) is inside the docking acceptance."""
    tol = GoalTolerance()
    corner = at(dx=tol.position, dpsi=tol.heading, u=tol.speed, v=tol.speed, r=tol.yaw_rate)
    assert is_berthed(corner, GOAL)


def test_path_quality_flags_a_loop_and_measures_the_detour():
    from berth_planner_py.acceptance import path_quality
    from berth_planner_py.port import default_port

    port = default_port()
    s = np.linspace(0.0, 1.0, 200)
    straight = np.column_stack([20 + 20 * s, 0 * s, 5 + 0 * s, 0 * s, 0 * s, 0 * s])
    q = path_quality(port, straight)
    assert q["path_ratio"] == pytest.approx(1.0) and not q["loop"]
    assert q["path_length"] == pytest.approx(20.0)
    # the same ends, with a full circle of 3 m radius on the way
    a = 2 * math.pi * s
    circle = np.column_stack([30 + 3 * np.sin(a), 0 * s, 5 + 3 * (1 - np.cos(a)), 0 * s, a, 0 * s])
    after = straight[straight[:, 0] >= 30].copy()
    after[:, 4] = 2 * math.pi  # headings are continuous (unwrapped), as a ship's are
    looped = np.vstack([straight[straight[:, 0] < 30], circle, after])
    q = path_quality(port, looped)
    assert q["loop"] and q["net_heading_change"] == pytest.approx(2 * math.pi)
    assert q["path_ratio"] > 1.9  # 20 m + a 18.8 m circle
    # the long way round (300 degrees to end 60 degrees to the other side) is no loop
    turn = np.column_stack([20 + 0 * s, 0 * s, 5 + 0 * s, 0 * s, -5 / 3 * math.pi * s, 0 * s])
    assert not path_quality(port, turn)["loop"]
