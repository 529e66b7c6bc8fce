"""The planner node takes its port, berth, actuator envelope, horizon and recomputations
as parameters; a bad port file, profile or recomputation leaves it unconfigured with one
line naming the field. While it has no plan to follow and its cold plan fails, its
retries go through the recomputations in turn."""

from __future__ import annotations

import json
import math

import pytest
import rclpy
from rclpy.lifecycle import TransitionCallbackReturn

from berth_planner_py.trajectory import PlanResult
from berth_planner_ros import planner_node
from berth_planner_ros.planner_node import PlannerNode

BASIN = [[0.0, 0.0], [60.0, 0.0], [60.0, 30.0], [0.0, 30.0], [0.0, 0.0]]


def port_file(tmp_path, berths, scale: float = 1.0) -> str:
    basin = [[scale * x, scale * y] for x, y in BASIN]
    feats = [{"type": "Feature", "properties": {"kind": "water"},
              "geometry": {"type": "Polygon", "coordinates": [basin]}}]  # fmt: skip
    for name, x, y, heading in berths:
        props = {"kind": "berth", "name": name, "heading_deg": heading}
        feats.append({"type": "Feature", "properties": props,
                      "geometry": {"type": "Point", "coordinates": [x, y]}})  # fmt: skip
    path = tmp_path / "basin.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return str(path)


def configure(*params: str) -> tuple[TransitionCallbackReturn, PlannerNode]:
    args = ["--ros-args", "-p", "autostart:=false", "-p", "n_segments:=20"]
    for p in params:
        args += ["-p", p]
    rclpy.init(args=args)
    node = PlannerNode()
    return node.trigger_configure(), node


def test_the_node_plans_to_the_named_berth_of_its_port(tmp_path):
    path = port_file(tmp_path, [("a", 20.0, 2.0, 0.0), ("b", 40.0, 2.0, 180.0)])
    try:
        ret, node = configure(f"port:={path}", "berth:=b")
        assert ret == TransitionCallbackReturn.SUCCESS
        assert node.planner.port.name == "custom"
        g = node.planner.goal
        assert (g.x, g.y) == (40.0, 2.0) and abs(g.psi - 3.14159265) < 1e-6
        node.destroy_node()
    finally:
        rclpy.shutdown()


def test_a_bad_port_file_leaves_the_node_unconfigured(tmp_path, capfd):
    path = port_file(tmp_path, [("a", 80.0, 2.0, 0.0)])  # a berth on land
    try:
        ret, node = configure(f"port:={path}")
        assert ret == TransitionCallbackReturn.FAILURE and node.planner is None
        node.destroy_node()
    finally:
        rclpy.shutdown()
    err = [line for line in capfd.readouterr().err.splitlines() if "configure failed" in line]
    assert len(err) == 1 and "berth 'a': midship x0=80.00" in err[0], err


def test_the_node_takes_a_ship_at_full_scale_with_its_port(tmp_path):
    path = port_file(tmp_path, [("quay", 47.0 * 40.0, 47.0 * 2.0, 180.0)], scale=47.0)
    try:
        ret, node = configure("ship:=A_full", f"port:={path}")
        assert ret == TransitionCallbackReturn.SUCCESS
        assert node.planner.L == pytest.approx(141.1, abs=0.1)
        assert node.planner.goal.x == pytest.approx(1880.0)
        node.destroy_node()
    finally:
        rclpy.shutdown()


def test_a_full_scale_ship_in_the_model_scale_pond_is_refused(capfd):
    try:
        ret, node = configure("ship:=A_full")
        assert ret == TransitionCallbackReturn.FAILURE and node.planner is None
        node.destroy_node()
    finally:
        rclpy.shutdown()
    err = [line for line in capfd.readouterr().err.splitlines() if "configure failed" in line]
    assert len(err) == 1 and "ship lengths" in err[0], err


def test_the_node_plans_with_the_full_envelope_and_a_set_horizon():
    try:
        ret, node = configure("ship:=B", "saturation_profile:=full", "horizon:=600.0")
        assert ret == TransitionCallbackReturn.SUCCESS
        lim = node.planner.limits
        i = lim.names.index("delta")
        assert lim.hi[i] == pytest.approx(math.radians(35.0))
        assert lim.lo[lim.names.index("n_prop")] == -20.0
        assert node.planner.horizon(100.0, 1.2) == (node.planner.options.tf_min, 600.0)
        node.destroy_node()
    finally:
        rclpy.shutdown()


def refused(capfd, *params: str) -> list[str]:
    """Configure with ``params``, which must fail: the lines the node logged about it."""
    try:
        ret, node = configure(*params)
        assert ret == TransitionCallbackReturn.FAILURE and node.planner is None
        node.destroy_node()
    finally:
        rclpy.shutdown()
    return [line for line in capfd.readouterr().err.splitlines() if "configure failed" in line]


def test_an_unknown_profile_leaves_the_node_unconfigured(capfd):
    err = refused(capfd, "ship:=B", "saturation_profile:=fast")
    assert len(err) == 1 and "saturation_profile: unknown profile 'fast'" in err[0], err


def test_an_unknown_recomputation_leaves_the_node_unconfigured(capfd):
    err = refused(capfd, "recomputations:=other_n,guess_harder")
    assert len(err) == 1 and "recomputations: " in err[0] and "guess_harder" in err[0], err


def test_retries_without_a_plan_go_through_the_recomputations_in_turn(monkeypatch):
    tried: list[str] = []
    budgets: list[float | None] = []
    saving = {"name": None}  # the recomputation that plans

    def cold(req, warm=None, time_budget=None, **kw):
        tried.append("cold")
        budgets.append(time_budget)
        return PlanResult("failed", "forced")

    def recompute(planner, req, name, time_budget=None):
        tried.append(name)
        budgets.append(time_budget)
        return PlanResult("feasible" if name == saving["name"] else "failed", "forced")

    try:
        ret, node = configure("recomputations:=other_n, relaxed_then_full")
        assert ret == TransitionCallbackReturn.SUCCESS
        monkeypatch.setattr(node.planner, "plan", cold)
        monkeypatch.setattr(planner_node, "recompute", recompute)
        budget = node._solve_budget(following=False)
        reasons = [node._plan_without_plan("request", False, budget).reason for _ in range(4)]
        assert tried == ["cold", "other_n", "relaxed_then_full", "cold"]
        assert reasons[1] == "recomputation other_n: forced"
        # one that plans resets the turn: the next call starts from the cold plan
        saving["name"] = "other_n"
        tried.clear()
        assert node._plan_without_plan("request", False, budget).ok  # the turn goes on
        node._plan_without_plan("request", False, budget)
        assert tried == ["other_n", "cold"]
        # a ship waiting for its first plan: max_solve_time (the planner's own bound);
        # one under way moves on meanwhile: every solve within replan_solve_time
        assert set(budgets) == {None}
        monkeypatch.setattr(node, "ship_under_way", lambda: True)
        budgets.clear()
        budget = node._solve_budget(following=False)
        node._plan_without_plan("request", False, budget)
        node._plan_without_plan("request", False, budget)
        assert budgets == [node.replan_solve_time] * 2
        node.destroy_node()
    finally:
        rclpy.shutdown()
