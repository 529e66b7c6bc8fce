"""The bad-input catalogue of the ROS interface (docs/bad_inputs.md): every kind of bad
message on every topic the planner node takes, and parameters out of range for both
nodes. A bad message is refused naming the field (or, for values only a plan can judge,
the next replan is rejected naming it); it never raises, and the node keeps its last
good odometry, wind, goal and its last valid plan. A bad parameter ends the node with
exit code 2 and one line naming it."""

from __future__ import annotations

import json
import math
import subprocess

import pytest
import rclpy
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.lifecycle import TransitionCallbackReturn
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from berth_msgs_json import encode
from berth_msgs_json.examples import SHIP_B_ACTUATORS, example_plan
from berth_planner_ros import conversions as conv
from berth_planner_ros.planner_node import PlannerNode

START_ENU = (-2.0, 14.0)  # MMG x0 = 14, y0 = -2: the mock ship's default start
PIER_ENU = (4.5, -8.0)  # MMG x0 = -8, y0 = 4.5: on the pond's pier


def odom(now: float, *, frame="map", q=(0.0, 0.0, 0.0, 1.0), xy=START_ENU, surge=0.0):
    msg = Odometry()
    msg.header.frame_id = frame
    if now:
        msg.header.stamp = conv.sec_to_stamp(now)
    msg.child_frame_id = "base_link"
    msg.pose.pose.position.x, msg.pose.pose.position.y = xy
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = q
    msg.twist.twist.linear.x = surge
    return msg


def wind(now: float, *, vector=(0.3, 0.0, 0.0), frame="map"):
    msg = Vector3Stamped()
    msg.header.frame_id = frame
    msg.header.stamp = conv.sec_to_stamp(now)
    msg.vector.x, msg.vector.y, msg.vector.z = vector
    return msg


def goal(now: float, *, xy=(-1.0, -3.0), q=(0.0, 0.0, 1.0, 0.0), frame="map"):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.header.stamp = conv.sec_to_stamp(now)
    msg.pose.position.x, msg.pose.position.y = xy
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = q
    return msg


def actuators(now: float, *, names=None, positions=None, node=None):
    lim = node.planner.limits
    names = list(lim.names) if names is None else names
    positions = [float(v) for v in lim.neutral()] if positions is None else positions
    return JointState(name=names, position=positions)


def followed(now: float, *, text: str):
    return String(data=text)


NAN = math.nan
B_PLAN = encode(example_plan(actuators=SHIP_B_ACTUATORS))  # ship B's actuators

#: kind -> (topic, message(now, node), field named in the refusal)
REFUSED_MESSAGES = {
    "odom zero quaternion": ("odom", lambda t, n: odom(t, q=(0, 0, 0, 0)), "pose.orientation"),
    "odom non-planar quaternion": (
        "odom",
        lambda t, n: odom(t, q=(0.5, 0.5, 0.5, 0.5)),
        "pose.orientation",
    ),
    "odom non-normalised quaternion": (
        "odom",
        lambda t, n: odom(t, q=(0, 0, 0, 3.0)),
        "pose.orientation",
    ),
    "odom NaN quaternion": ("odom", lambda t, n: odom(t, q=(0, 0, NAN, 1)), "pose.orientation"),
    "odom frame utm": ("odom", lambda t, n: odom(t, frame="utm"), "header.frame_id"),
    "odom empty frame": ("odom", lambda t, n: odom(t, frame=""), "header.frame_id"),
    "odom no stamp": ("odom", lambda t, n: odom(0.0), "header.stamp"),
    "odom stamp 1e6 s ahead": ("odom", lambda t, n: odom(t + 1e6), "header.stamp"),
    "odom stamp 30 s back": ("odom", lambda t, n: odom(t - 30.0), "header.stamp"),
    "wind NaN": ("wind", lambda t, n: wind(t, vector=(NAN, 0, 0)), "vector"),
    "wind infinite": ("wind", lambda t, n: wind(t, vector=(0, math.inf, 0)), "vector"),
    "wind 100 m/s": ("wind", lambda t, n: wind(t, vector=(100.0, 0, 0)), "vector"),
    "wind frame utm": ("wind", lambda t, n: wind(t, frame="utm"), "header.frame_id"),
    "current NaN": ("current", lambda t, n: wind(t, vector=(0, NAN, 0)), "vector"),
    "current 10 m/s": ("current", lambda t, n: wind(t, vector=(0, 10.0, 0)), "vector"),
    "current frame utm": ("current", lambda t, n: wind(t, frame="utm"), "header.frame_id"),
    "berth goal on the pier": ("berth_goal", lambda t, n: goal(t, xy=PIER_ENU), "goal"),
    "berth goal 100 km away": ("berth_goal", lambda t, n: goal(t, xy=(0.0, 1e5)), "goal"),
    "berth goal NaN": ("berth_goal", lambda t, n: goal(t, xy=(NAN, 0.0)), "pose.position"),
    "berth goal frame utm": ("berth_goal", lambda t, n: goal(t, frame="utm"), "header.frame_id"),
    "berth goal zero quaternion": (
        "berth_goal",
        lambda t, n: goal(t, q=(0, 0, 0, 0)),
        "pose.orientation",
    ),
    "actuators 1e6": (
        "actuators",
        lambda t, n: actuators(t, node=n, positions=[1e6] * len(n.planner.limits.names)),
        "actuators.",
    ),
    "actuators NaN": (
        "actuators",
        lambda t, n: actuators(t, node=n, positions=[NAN] * len(n.planner.limits.names)),
        "actuators.",
    ),
    "actuators a name missing": (
        "actuators",
        lambda t, n: actuators(
            t, node=n, names=list(n.planner.limits.names)[1:], positions=[0.0] * 3
        ),
        "actuators",
    ),
    "actuators lengths differ": (
        "actuators",
        lambda t, n: actuators(t, node=n, positions=[0.0]),
        "actuators",
    ),
    "plan_followed malformed JSON": (
        "plan_followed",
        lambda t, n: followed(t, text='{"schema": "berth_msgs_json/Plan/1", "t": [0, "x"]'),
        "$",
    ),
    "plan_followed truncated JSON": (
        "plan_followed",
        lambda t, n: followed(t, text=B_PLAN[: len(B_PLAN) // 2]),
        "$",
    ),
    "plan_followed another ship's actuators": (
        "plan_followed",
        lambda t, n: followed(t, text=B_PLAN),
        "actuator_names",
    ),
    "plan_followed another ship's name": (
        "plan_followed",
        lambda t, n: followed(t, text=encode(example_plan()).replace('"ship":"A"', '"ship":"B"')),
        "ship",
    ),
    "plan_followed not a Plan": (
        "plan_followed",
        lambda t, n: followed(t, text=json.dumps({"schema": "berth_msgs_json/Wind/1"})),
        "schema",
    ),
}

#: kind -> (odometry(now), field the replan names): taken at receipt, rejected by 'replan'
REJECTED_AT_REPLAN = {
    "odom NaN position": (lambda t: odom(t, xy=(NAN, 14.0)), "start.y"),
    "odom 10 km outside the port": (lambda t: odom(t, xy=(0.0, 1e4)), "not inside the port"),
    "odom surge 20 m/s": (lambda t: odom(t, surge=20.0), "low-speed model's range"),
}

CALLBACKS = {
    "odom": "_on_odom",
    "wind": "_on_wind",
    "current": "_on_current",
    "berth_goal": "_on_goal",
    "actuators": "_on_actuators",
    "plan_followed": "_on_followed",
}


# first in the file: it needs rclpy's default context before the module's node takes it
def test_an_unreadable_signing_key_leaves_the_planner_unconfigured(capfd):
    rclpy.init(args=["--ros-args", "-p", "autostart:=false", "-p", "signing_key:=/nonexistent"])
    n = PlannerNode()
    try:
        assert n.trigger_configure() == TransitionCallbackReturn.FAILURE
        assert "configure failed: signing_key: cannot read" in capfd.readouterr().err
    finally:
        n.destroy_node()
        rclpy.shutdown()


@pytest.fixture(scope="module")
def node():
    """An active planner node (pond, ship A, N = 20) with a valid plan."""
    rclpy.init(args=["--ros-args", "-p", "autostart:=false", "-p", "n_segments:=20"])
    n = PlannerNode()
    try:
        assert n.trigger_configure() == TransitionCallbackReturn.SUCCESS
        n.trigger_activate()
        n._on_odom(odom(n._now()))
        n._on_wind(wind(n._now()))
        status = n.replan()
        assert status.status in ("optimal", "feasible"), status
        yield n
    finally:
        n.destroy_node()
        rclpy.shutdown()


def _kept(n) -> dict:
    """What a bad message must not change."""
    return {
        "odom": n._odom,
        "odom_times": list(n._odom_times),
        "wind": n._wind,
        "current": n._current,
        "goal": n.planner.goal,
        "last_valid": n._last_valid,
        "published": list(n._published),
        "actuators": n._actuators,
    }


@pytest.mark.parametrize("kind", list(REFUSED_MESSAGES))
def test_a_bad_message_is_refused_naming_the_field_and_changes_nothing(node, kind, capfd):
    node._on_odom(odom(node._now()))  # a fresh good stream before each case
    before, refusals = _kept(node), dict(node._refusals)
    topic, make, field = REFUSED_MESSAGES[kind]
    node._refusal_diag = -math.inf  # the log is rate-limited to 1 Hz: let this one through
    getattr(node, CALLBACKS[topic])(make(node._now(), node))
    assert _kept(node) == before
    assert node._refusals.get(topic, 0) == refusals.get(topic, 0) + 1
    assert f"refusing a message on '{topic}': {field}" in capfd.readouterr().err
    node._on_odom(odom(node._now()))  # and good messages are taken again
    assert node._odom is not before["odom"]


@pytest.mark.parametrize("kind", list(REJECTED_AT_REPLAN))
def test_odometry_only_a_plan_can_judge_is_rejected_by_replan_and_the_plan_kept(node, kind):
    make, words = REJECTED_AT_REPLAN[kind]
    last = node._last_valid
    node._on_odom(make(node._now()))
    status = node.replan()
    assert status.status == "rejected" and words in status.reason, status
    assert node._last_valid is last
    node._on_odom(odom(node._now()))


#: kind -> (executable, parameter override(s), name in the one-line error)
BAD_PARAMETERS = {
    "planner n_segments 1": ("berth-planner-node", "n_segments:=1", "n_segments"),
    "planner max_solve_time 0": ("berth-planner-node", "max_solve_time:=0.0", "max_solve_time"),
    "planner replan_period -1": ("berth-planner-node", "replan_period:=-1.0", "replan_period"),
    "planner stale_odom_timeout text": (
        "berth-planner-node",
        "stale_odom_timeout:=soon",
        "stale_odom_timeout",
    ),
    "mock ship rate 0": ("berth-mock-ship-node", "rate:=0.0", "rate"),
    "mock ship time_scale 100": ("berth-mock-ship-node", "time_scale:=100.0", "time_scale"),
    "mock ship initial_state of 2": (
        "berth-mock-ship-node",
        "initial_state:=[1.0,2.0]",
        "initial_state",
    ),
    "mock ship noise negative": ("berth-mock-ship-node", "noise:=[-1.0,0.0,0.0,0.0]", "noise"),
    "mock ship model_mismatch 0": (
        "berth-mock-ship-node",
        "model_mismatch:=0.0",
        "model_mismatch",
    ),
    "mock ship current of 1": ("berth-mock-ship-node", "current:=[0.05]", "current"),
    "mock ship model_errors of 2": (
        "berth-mock-ship-node",
        "model_errors:=[1.0,1.1]",
        "model_errors",
    ),
    "mock ship actuator_fault unknown": (
        "berth-mock-ship-node",
        "actuator_fault:=rudder_falls_off",
        "actuator_fault",
    ),
    "mock ship thruster fault on ship B": (
        "berth-mock-ship-node",
        ("ship:=B", "actuator_fault:=thruster_stops"),
        "actuator_fault",
    ),
    "mock ship trusted_keys missing": (
        "berth-mock-ship-node",
        "trusted_keys:=/nonexistent/keys.pem",
        "trusted_keys",
    ),
}


@pytest.mark.parametrize("kind", list(BAD_PARAMETERS))
def test_a_bad_parameter_ends_the_node_with_one_line_naming_it(kind, ros_env, venv_bin):
    exe, override, name = BAD_PARAMETERS[kind]
    if not (venv_bin / exe).exists():
        pytest.skip(f"{exe} not installed")
    overrides = override if isinstance(override, tuple) else (override,)
    run = subprocess.run(
        [str(venv_bin / exe), "--ros-args", *(a for o in overrides for a in ("-p", o))],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    errors = [ln for ln in run.stderr.splitlines() if ln.startswith("error:")]
    assert run.returncode == 2, run.stderr
    assert len(errors) == 1 and name in errors[0] and "Traceback" not in run.stderr, run.stderr


def test_the_catalogue_in_docs_lists_every_kind(repo_root):
    """docs/bad_inputs.md is this file's tables as a list: every kind under its name."""
    text = (repo_root / "docs" / "bad_inputs.md").read_text()
    kinds = [*REFUSED_MESSAGES, *REJECTED_AT_REPLAN, *BAD_PARAMETERS]
    missing = [k for k in kinds if f"| {k} |" not in text]
    assert not missing, missing
