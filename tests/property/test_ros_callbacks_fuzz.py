"""Fuzzing the ROS callbacks (docs/studies.md, "Fuzzing"): generated odometry, wind, berth
goals, actuator reports and plan texts, fed straight to the callbacks of an active planner
node with a valid plan and of a mock ship that trusts the planner's key (in-process, no
DDS). No callback may raise; the planner keeps its last valid plan and the mock ship its
plan; afterwards both still work."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from hypothesis import given
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.lifecycle import TransitionCallbackReturn
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from berth_msgs_json import Plan, decode
from berth_planner_py.signing import write_key_pair
from berth_planner_ros import conversions as conv

anything = st.floats(allow_nan=True, allow_infinity=True, width=64)
frames = st.sampled_from(["map", "", "utm", "base_link"]) | st.text(max_size=8)
stamps = st.tuples(st.integers(0, 2**31 - 1), st.integers(0, 10**9 - 1))


@pytest.fixture(scope="module")
def nodes(tmp_path_factory):
    """(planner, mock ship, the planner's plan JSON): a planner node (pond, N = 20) that
    signed one valid plan, which the mock ship follows."""
    from berth_planner_ros.mock_ship_node import MockShipNode
    from berth_planner_ros.planner_node import PlannerNode

    private, public = write_key_pair(tmp_path_factory.mktemp("keys"))
    rclpy.init(
        args=[
            "--ros-args",
            *("-p", "autostart:=false", "-p", "n_segments:=20"),
            *("-p", f"signing_key:={private}", "-p", f"trusted_keys:={public}"),
        ]
    )
    planner = PlannerNode()
    mock = MockShipNode()
    texts: list[str] = []
    planner.create_subscription(String, "plan", lambda m: texts.append(m.data), 1)
    try:
        assert planner.trigger_configure() == TransitionCallbackReturn.SUCCESS
        planner.trigger_activate()
        planner._on_odom(conv.state_to_odom(mock.x, mock.t_sim, "map", "base_link"))
        status = planner.replan()
        assert status.status in ("optimal", "feasible"), status
        text = planner._plan_text(planner._last_valid)
        mock._on_plan(String(data=text))
        assert mock.plan is not None and mock.plan.plan_id == status.plan_id
        yield planner, mock, text
    finally:
        mock.destroy_node()
        planner.destroy_node()
        rclpy.shutdown()


def _header(msg, frame: str, stamp) -> None:
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp


@given(
    frame=frames,
    stamp=stamps,
    pose=st.lists(anything, min_size=7, max_size=7),
    twist=st.lists(anything, min_size=3, max_size=3),
)
def test_odometry(nodes, frame, stamp, pose, twist):
    planner, _, _ = nodes
    last = planner._last_valid
    msg = Odometry()
    _header(msg, frame, stamp)
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    p.x, p.y, p.z, o.x, o.y, o.z, o.w = pose
    t = msg.twist.twist
    t.linear.x, t.linear.y, t.angular.z = twist
    planner._on_odom(msg)
    assert planner._last_valid is last


@given(frame=frames, stamp=stamps, vector=st.lists(anything, min_size=3, max_size=3))
def test_wind(nodes, frame, stamp, vector):
    planner, _, _ = nodes
    msg = Vector3Stamped()
    _header(msg, frame, stamp)
    msg.vector.x, msg.vector.y, msg.vector.z = vector
    planner._on_wind(msg)
    speed, direction = planner._wind
    assert math.isfinite(speed) and 0.0 <= speed <= 30.0 and math.isfinite(direction)


@given(frame=frames, stamp=stamps, pose=st.lists(anything, min_size=7, max_size=7))
def test_berth_goal(nodes, frame, stamp, pose):
    planner, _, _ = nodes
    goal, last = planner.planner.goal, planner._last_valid
    msg = PoseStamped()
    _header(msg, frame, stamp)
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z, o.x, o.y, o.z, o.w = pose
    planner._on_goal(msg)
    g = planner.planner.goal
    assert all(math.isfinite(v) for v in (g.x, g.y, g.psi))
    assert planner._last_valid is last
    planner.planner.set_goal(goal)  # the next example starts from the port's berth


@given(
    names=st.lists(st.sampled_from(["n_bt", "delta_stbd", "delta_port", "n_prop", "x"]))
    | st.lists(st.text(max_size=6), max_size=6),
    positions=st.lists(anything, max_size=6),
)
def test_actuator_reports(nodes, names, positions):
    planner, _, _ = nodes
    planner._on_actuators(JointState(name=names, position=positions))
    reported = planner._actuators
    if reported is not None:
        assert np.all(np.isfinite(reported[0]))


def _mutated(text: str, data: st.DataObject) -> str:
    """The plan JSON with one value anywhere in it replaced by a generated one."""
    doc = json.loads(text)
    parent, key = None, None
    node = doc
    path = data.draw(st.lists(st.integers(0, 50), min_size=1, max_size=4), label="path")
    for step in path:
        children = list(node.items()) if isinstance(node, dict) else list(enumerate(node))
        if not children:
            break
        parent, (key, node) = node, children[step % len(children)]
        if not isinstance(node, (dict, list)):
            break
    value = data.draw(
        st.none() | st.booleans() | st.integers() | anything | st.text(max_size=5), label="value"
    )
    parent[key] = value
    return json.dumps(doc)


@given(data=st.data())
def test_plan_texts_to_the_mock_ship_and_the_planner(nodes, data):
    """Random text, truncated plans and plans with one value changed: the mock ship keeps
    the plan it follows (a changed plan no longer matches its signature), the planner its
    own plans."""
    planner, mock, text = nodes
    kind = data.draw(st.sampled_from(["text", "truncated", "mutated"]), label="kind")
    if kind == "text":
        fuzz = data.draw(st.text(max_size=200), label="text")
    elif kind == "truncated":
        fuzz = text[: data.draw(st.integers(0, len(text) - 1), label="cut")]
    else:
        fuzz = _mutated(text, data)
    following, last = mock.plan, planner._last_valid
    mock._on_plan(String(data=fuzz))
    planner._on_followed(String(data=fuzz))
    if fuzz != text:
        assert mock.plan is following and not mock.pending
    assert planner._last_valid is last


def test_after_the_fuzz_both_nodes_still_work(nodes):
    planner, mock, text = nodes
    import time

    # a good stream again, on the ship clock as the fuzz left it, long enough to replace
    # the clock-rate estimate (its last 50 samples) that accepted fuzz may have skewed
    stamp = planner._odom.stamp
    for _ in range(60):
        time.sleep(0.02)
        stamp += 0.02
        planner._on_odom(conv.state_to_odom(mock.x, stamp, "map", "base_link"))
    planner._on_wind(conv.mmg_wind_to_msg(0.3, 1.0, stamp, "map"))
    status = planner.replan()
    assert status.status in ("optimal", "feasible"), status
    assert decode(text, Plan).plan_id == mock.plan.plan_id  # the genuine plan, still
