"""Measurements the planner refuses (docs/ros_interface.md, "Odometry and actuator feedback
the planner refuses"): each kind gets an InputError naming its field and reason; good
ones pass unchanged."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from berth_planner_py import frames
from berth_planner_py.errors import InputError
from berth_planner_py.sensing import (
    NEW_CLOCK_AFTER,
    ShipClock,
    actuator_positions,
    check_frame,
    planar_yaw,
)


@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.5, math.pi - 1e-6])
def test_a_level_pose_gives_its_yaw(yaw):
    assert planar_yaw(*frames.yaw_to_quaternion(yaw)) == pytest.approx(yaw)


def test_a_few_degrees_of_heel_and_trim_are_a_ship_afloat():
    # 5 deg roll about x, then the yaw: q = q_yaw * q_roll
    r, y = math.radians(5.0) / 2, 0.7 / 2
    q = (math.sin(r) * math.cos(y), math.sin(r) * math.sin(y), math.cos(r) * math.sin(y))
    assert planar_yaw(*q, math.cos(r) * math.cos(y)) == pytest.approx(0.7, abs=1e-9)


@pytest.mark.parametrize(
    "quaternion, words",
    [
        ((0.0, 0.0, 0.0, 0.0), "not a unit quaternion (norm 0"),  # gave heading 1.571
        ((0.0, 0.0, 0.0, 2.0), "not a unit quaternion (norm 2"),
        ((0.0, 0.0, math.nan, 1.0), "non-finite"),
        ((0.0, 0.0, 0.0, math.inf), "non-finite"),
        ((0.5, 0.5, 0.5, 0.5), "not a ship's pose"),  # gave heading 0.000
        ((1.0, 0.0, 0.0, 0.0), "not a ship's pose"),  # capsized
    ],
)
def test_an_orientation_that_is_not_a_ships_is_refused(quaternion, words):
    with pytest.raises(InputError) as e:
        planar_yaw(*quaternion)
    assert e.value.field == "pose.orientation" and words in e.value.reason


@pytest.mark.parametrize("frame", ["utm", "", "base_link", "Map"])
def test_a_pose_in_another_frame_is_refused(frame):
    check_frame("map", "map")
    with pytest.raises(InputError) as e:
        check_frame(frame, "map")
    assert e.value.field == "header.frame_id" and "'map'" in e.value.reason


def _stream(clock: ShipClock, t0: float, w0: float, rate: float, n: int, hz: float = 10.0):
    """n stamps of a clock at ``rate`` x real time from (t0, w0); the (stamp, wall) last."""
    for k in range(n):
        w = w0 + k / hz
        clock.check(t0 + rate * (w - w0), w)
    return t0 + rate * (w - w0), w


@pytest.mark.parametrize("rate", [1.0, 10.0])
def test_a_running_or_held_clock_is_accepted(rate):
    c = ShipClock()
    assert c.check(100.0, 0.0) is True  # the first stamp starts the clock
    s, w = _stream(c, 100.0, 0.0, rate, 50)
    for k in range(5):  # a simulator holding its clock (waiting for a plan)
        assert c.check(s, w + 0.1 * (k + 1)) is False


def test_one_stamp_far_ahead_is_refused_and_does_not_move_the_clock():
    c = ShipClock()
    s, w = _stream(c, 100.0, 0.0, 1.0, 20)
    with pytest.raises(InputError) as e:
        c.check(s + 1e6, w + 0.1)
    assert e.value.field == "header.stamp" and "+1000000" in e.value.reason
    assert c.check(s + 0.2, w + 0.2) is False  # the good stream goes on


def test_a_stamp_going_back_is_refused():
    c = ShipClock()
    s, w = _stream(c, 100.0, 0.0, 1.0, 20)
    with pytest.raises(InputError, match=re.escape("header.stamp: 96.900 s is -5.000 s")):
        c.check(s - 5.0, w + 0.1)


def test_a_restarted_clock_is_taken_after_it_ran_consistently():
    """A mock ship restarted 4.9 s behind its old clock: refused at first, then, after
    NEW_CLOCK_AFTER wall seconds of a consistent stream, the new clock (check: True)."""
    c = ShipClock()
    s, w = _stream(c, 100.0, 0.0, 1.0, 20)
    t, wall, taken = s - 4.9, w + 1.0, None
    for k in range(40):
        try:
            taken = c.check(t + 0.1 * k, wall + 0.1 * k)
            break
        except InputError:
            continue
    assert taken is True and NEW_CLOCK_AFTER <= 0.1 * k < NEW_CLOCK_AFTER + 0.2
    assert c.check(t + 0.1 * (k + 1), wall + 0.1 * (k + 1)) is False


@pytest.mark.parametrize(
    "names, positions, field, words",
    [
        (["a", "b"], [0.0], "actuators", "2 names but 1 positions"),
        (["a"], [0.0], "actuators", "no position for 'b'"),
        (["a", "b"], [0.0, math.nan], "actuators.b", "outside its range"),
        (["a", "b"], [0.0, 1e6], "actuators.b", "outside its range"),
    ],
)
def test_bad_actuator_reports_are_refused(names, positions, field, words):
    lo, hi = np.array([-1.0, -2.0]), np.array([1.0, 2.0])
    with pytest.raises(InputError) as e:
        actuator_positions(names, positions, ("a", "b"), lo, hi)
    assert e.value.field == field and words in e.value.reason


def test_actuator_reports_are_taken_in_the_ships_order():
    lo, hi = np.array([-1.0, -2.0]), np.array([1.0, 2.0])
    assert actuator_positions(["b", "x", "a"], [1.5, 9.0, -0.5], ("a", "b"), lo, hi) == [
        -0.5,
        1.5,
    ]
