"""The planner node's feedback beyond single bad messages (those: test_bad_inputs.py): a
restarted ship clock replaces the old one, a restarted planner starts its plans from the
ship's reported actuators, actuators the plan tracker found lost are planned without,
and a node destroyed during a solve ends it quietly."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rclpy
from nav_msgs.msg import Odometry
from rclpy.lifecycle import TransitionCallbackReturn
from sensor_msgs.msg import JointState

from berth_planner_ros import conversions as conv
from berth_planner_ros.planner_node import PlannerNode


def odom(stamp: float, frame: str = "map", q=(0.0, 0.0, 0.0, 1.0), x: float = 14.0):
    msg = Odometry()
    msg.header.frame_id = frame
    if stamp:
        msg.header.stamp = conv.sec_to_stamp(stamp)
    msg.child_frame_id = "base_link"
    msg.pose.pose.position.x, msg.pose.pose.position.y = -2.0, x  # ENU: MMG x0 = x
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = q
    return msg


@pytest.fixture
def node():
    rclpy.init(args=["--ros-args", "-p", "autostart:=false", "-p", "n_segments:=20"])
    n = PlannerNode()
    try:
        yield n
    finally:
        n.destroy_node()
        rclpy.shutdown()


def test_a_restarted_ship_clock_drops_the_plans_of_the_old_one(node, monkeypatch):
    wall = [0.0]
    monkeypatch.setattr("berth_planner_ros.planner_node.time.monotonic", lambda: wall[0])
    for k in range(20):
        wall[0] = 0.1 * k
        node._on_odom(odom(100.0 + 0.1 * k))
    node._published = ["a plan on the old clock"]
    restart = 95.0  # a mock ship restarted behind the old clock
    k = 0
    while node._odom.stamp > 99.0 and k < 50:
        wall[0] += 0.1
        node._on_odom(odom(restart + 0.1 * k))
        k += 1
    assert node._odom.stamp < 99.0, "the restarted clock was never taken"
    assert node._published == [] and node._warm is None
    assert 1.9 < 0.1 * k < 2.3  # after NEW_CLOCK_AFTER of a consistent stream


def test_a_restarted_planner_starts_from_the_ships_reported_actuators(node):
    """No plan of its own (a restart): the request starts from the actuators the ship
    reports on 'actuators', not from those a plan starts from when none are known; a bad
    report is refused."""
    assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
    lim = node.planner.limits
    assert np.allclose(node.ship_actuators(), node.planner.default_actuators())
    braking = {"delta_stbd": math.radians(70.0), "delta_port": math.radians(-70.0)}
    reported = [braking.get(n, float(v)) for n, v in zip(lim.names, lim.neutral(), strict=True)]
    msg = JointState(name=list(lim.names), position=reported)
    node._on_actuators(msg)
    node._on_actuators(JointState(name=list(lim.names), position=[1e6] * len(lim.names)))
    assert node._refusals == {"actuators": 1}
    assert np.allclose(node.ship_actuators(), reported)
    node._on_odom(odom(node._now()))
    req, lead = node._request(node._odom, (0.0, 0.0), (0.0, 0.0))
    assert lead == 0.0 and np.allclose(req.start_actuators, reported)


def test_a_request_freezes_the_mean_current_heard_on_current(node):
    """Readings on 'current' (ENU) become the request's current in the MMG earth frame:
    their mean over the window; still water before any."""
    assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
    node._on_odom(odom(node._now()))
    req, _ = node._request(node._odom, node._wind, node._current)
    assert req.current == (0.0, 0.0)
    t0 = node._now()
    for k, east in enumerate((0.02, 0.04, 0.03)):  # setting east, slightly north
        node._on_current(conv.mmg_current_to_msg(0.01, east, t0 + 0.1 * k, "map"))
    req, _ = node._request(node._odom, node._wind, node._current)
    assert req.current == pytest.approx((0.01, 0.03))  # x0 north, y0 east


def test_actuators_heard_lost_are_planned_without_and_a_bad_name_is_refused(node):
    """The plan tracker's 'lost_actuators' (names, latched): the node's requests carry them
    from then on (a plan keeps them at neutral and arrives at rest without the terminal
    hold, docs/decisions.md "Terminal condition"), its prediction uses a law without them,
    and a periodic replan is due at once. A name the ship lacks is refused, the loss
    already heard kept."""
    assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
    node._on_odom(odom(node._now()))
    req, _ = node._request(node._odom, node._wind, node._current)
    assert req.lost_actuators == ()
    node._last_request = node._now()
    node._on_lost(JointState(name=["n_bt"]))
    req, _ = node._request(node._odom, node._wind, node._current)
    assert req.lost_actuators == ("n_bt",)
    assert not node.planner.holds_still(req)
    assert node._last_request == -math.inf
    assert node._tracker.lim.fixed[node.planner.limits.names.index("n_bt")] == 0.0
    node._on_lost(JointState(name=["stern_thruster"]))
    assert node._refusals == {"lost_actuators": 1}
    req, _ = node._request(node._odom, node._wind, node._current)
    assert req.lost_actuators == ("n_bt",)


def test_a_node_destroyed_during_a_solve_ends_it_quietly(node):
    """Ctrl-C while a replan solves: the solve finishes into a node without publishers and
    returns a status saying so, instead of raising on a destroyed handle."""
    import threading

    assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
    node.trigger_activate()
    node._on_odom(odom(node._now()))
    out: dict = {}

    def solve():
        try:
            out["status"] = node.replan()
        except Exception as exc:  # what used to happen: InvalidHandle on publishing
            out["error"] = exc

    # the node is destroyed while its planner solves: the solve waits for it (a cold
    # solve takes 0.3-1 s, too close to any fixed sleep)
    solving, destroyed = threading.Event(), threading.Event()
    planner = node.planner
    plan = planner.plan

    def plan_after_destroy(*args, **kwargs):
        solving.set()
        destroyed.wait(60.0)
        return plan(*args, **kwargs)

    planner.plan = plan_after_destroy
    worker = threading.Thread(target=solve)
    worker.start()
    assert solving.wait(60.0), "the replan did not reach its solve"
    node.destroy_node()
    destroyed.set()
    worker.join(timeout=120)
    assert "error" not in out, out
    assert "not published: the node shut down" in out["status"].reason


def test_a_ship_moved_off_its_plan_is_planned_for_from_scratch(node, capfd):
    """Odometry 10 m from where the ship's plan has it (a tug moved it, a simulator was
    reset): the node forgets that plan and its warm start and plans cold from the ship's
    new position (with the old plan as warm start such a replan took 8-15 s)."""
    assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
    node.trigger_activate()
    node._on_odom(odom(node._now()))
    first = node.replan()
    assert first.status in ("optimal", "feasible"), first
    node._on_odom(odom(node._now(), x=24.0))  # MMG x0 24 m instead of about 14 m
    again = node.replan()
    assert "planning from scratch" in capfd.readouterr().err
    assert again.status in ("optimal", "feasible") and again.init != "previous", again
    assert node._last_valid.X[0, 0] == pytest.approx(24.0, abs=0.5)  # from the new place


def test_odometry_goes_stale_when_the_simulated_clock_stops(node, monkeypatch):
    """With use_sim_time a dead /clock stops the node clock: odometry received 10 s ago on
    the steady clock is stale although the node clock has not moved."""
    assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
    wall = [100.0]
    monkeypatch.setattr("berth_planner_ros.planner_node.time.monotonic", lambda: wall[0])
    frozen = node._now()
    monkeypatch.setattr(node, "_now", lambda: frozen)
    for k in range(20):  # a running ship clock at real time
        wall[0] += 0.1
        node._on_odom(odom(1000.0 + 0.1 * k))
    assert node.odometry_age(node._odom, frozen) < 0.2
    wall[0] += 10.0  # /clock (and odometry) stop; the node clock stands still
    st = node._replan()
    assert st.status == "rejected" and "stale" in st.reason, st.reason
