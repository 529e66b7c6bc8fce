"""The planner node's retries while it has no plan to follow: after a failed cold plan each
retry tries the next of its ``recomputations``, then the cold plan again; an unknown name
leaves the node unconfigured with one line naming the field."""

from __future__ import annotations

import rclpy
from rclpy.lifecycle import TransitionCallbackReturn

from berth_planner_py.trajectory import PlanResult
from berth_planner_ros import planner_node
from berth_planner_ros.planner_node import PlannerNode


def configure(*params: str) -> tuple[TransitionCallbackReturn, PlannerNode]:
    args = ["--ros-args", "-p", "autostart:=false", "-p", "n_segments:=20"]
    for p in params:
        args += ["-p", p]
    rclpy.init(args=args)
    node = PlannerNode()
    return node.trigger_configure(), node


def test_retries_without_a_plan_go_through_the_recomputations_in_turn(monkeypatch):
    tried: list[str] = []
    saving = {"name": None}  # the recomputation that plans

    def cold(req, warm=None, **kw):
        tried.append("cold")
        return PlanResult("failed", "forced")

    def recompute(planner, req, name):
        tried.append(name)
        return PlanResult("feasible" if name == saving["name"] else "failed", "forced")

    try:
        ret, node = configure("recomputations:=other_n, relaxed_then_full")
        assert ret == TransitionCallbackReturn.SUCCESS
        monkeypatch.setattr(node.planner, "plan", cold)
        monkeypatch.setattr(planner_node, "recompute", recompute)
        reasons = [node._plan_without_plan("request", False).reason for _ in range(4)]
        assert tried == ["cold", "other_n", "relaxed_then_full", "cold"]
        assert reasons[1] == "recomputation other_n: forced"
        # one that plans resets the turn: the next call starts from the cold plan
        saving["name"] = "other_n"
        tried.clear()
        assert node._plan_without_plan("request", False).ok  # the turn goes on
        node._plan_without_plan("request", False)
        assert tried == ["other_n", "cold"]
        node.destroy_node()
    finally:
        rclpy.shutdown()


def test_an_unknown_recomputation_leaves_the_node_unconfigured(capfd):
    try:
        ret, node = configure("recomputations:=other_n,guess_harder")
        assert ret == TransitionCallbackReturn.FAILURE and node.planner is None
        node.destroy_node()
    finally:
        rclpy.shutdown()
    err = [line for line in capfd.readouterr().err.splitlines() if "configure failed" in line]
    assert len(err) == 1 and "recomputations: " in err[0] and "guess_harder" in err[0], err
