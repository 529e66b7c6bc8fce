"""A follower switches plans at their stamps; the planner predicts a request's start state
along the same sequence (a plan that has not started yet is still followed until the next
one starts: dropping it made the ship leave the predicted start by metres)."""

from __future__ import annotations

import numpy as np
import pytest

from berth_planner_py.following import (
    active_plan,
    follow_plans,
    follow_then_stop,
    predict,
    safe_command,
    schedule,
    stitched_start,
)
from berth_planner_py.ships.model import build_model
from berth_planner_py.simulate import limits, simulate
from berth_planner_py.trajectory import SolverReport, Trajectory


def const_plan(lim, stamp: float, value: dict, tf: float = 60.0) -> Trajectory:
    """A plan holding every actuator at ``value`` (neutral for the others)."""
    a = dict(zip(lim.names, lim.neutral(), strict=True)) | value
    A = np.array([[float(a[n])] * 2 for n in lim.names])
    return Trajectory(
        f"p{stamp:g}", stamp, "A", "feasible", "", (0.0, 0.0), np.array([0.0, tf]),
        np.zeros((6, 2)), A, tuple(lim.names), SolverReport("test", 0, 0.0, 0.0, "linear"),
    )  # fmt: skip


def test_schedule_keeps_earlier_plans_and_drops_superseded_ones():
    lim = limits(build_model("A"))
    p = [const_plan(lim, s, {}) for s in (0.0, 10.0, 20.0)]
    assert [q.stamp for q in schedule(p, const_plan(lim, 15.0, {}))] == [0.0, 10.0, 15.0]
    assert [q.stamp for q in schedule(p, const_plan(lim, 25.0, {}))] == [0.0, 10.0, 20.0, 25.0]


def test_the_active_plan_is_the_latest_started_one():
    lim = limits(build_model("A"))
    p = [const_plan(lim, s, {}) for s in (0.0, 10.0, 20.0)]
    assert [active_plan(p, t) for t in (-5.0, 0.0, 9.99, 10.0, 35.0)] == [0, 0, 0, 1, 2]


def test_prediction_follows_each_plan_from_its_stamp():
    model = build_model("A")
    lim = limits(model)
    n = lim.names.index("n_bt")
    hi = float(lim.hi[n])
    plans = [const_plan(lim, 0.0, {}), const_plan(lim, 5.0, {"n_bt": hi})]
    t = np.array([0.0, 4.9, 5.0 - lim.lag[n] + 0.01, 30.0])
    C = follow_plans(plans, lim.names, lim.lag, t)
    assert C[0, n] == 0.0 and C[1, n] == 0.0 and C[3, n] == hi
    x0 = np.array([10.0, 0.2, 0.0, 0.0, np.pi, 0.0])
    wind = (0.0, 0.0)
    x, _ = predict(model, lim, x0, 0.0, 20.0, plans, lim.neutral(), wind)
    # the same by hand: 5 s of the first plan, 15 s of the second
    dt = 0.1
    C = follow_plans(plans, lim.names, lim.lag, dt * np.arange(200))
    ref = simulate(model, x0, lim.neutral(), C, dt, wind).states[-1]
    assert np.allclose(x, ref)
    only_second, _ = predict(model, lim, x0, 0.0, 20.0, plans[1:], lim.neutral(), wind)
    assert abs(only_second[4] - x[4]) > 0.02  # heading: the thruster pushed 5 s longer


def test_a_ship_whose_plan_ends_brakes_to_rest_instead_of_driving_on():
    """Ship A at 0.5 m/s with neutral blades (full ahead): holding that last command it
    drives on; after the plan's end the safe state brings it to rest within about a minute
    and keeps it there, for ship B too."""
    for ship in ("A", "B"):
        model = build_model(ship)
        lim = limits(model)
        plan = const_plan(lim, 0.0, {}, tf=10.0)  # neutral actuators: ship A runs ahead
        x0 = np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0])
        a0 = lim.neutral()
        wind = (0.5, 1.0)
        sim = follow_then_stop(model, lim, x0, a0, plan, 0.0, 1800, 0.1, wind)  # 180 s
        u = sim.states[:, 1]
        assert u[-1] < 0.02 and abs(u[-600:]).max() < 0.05, (ship, u[-1])
        held = simulate(model, x0, a0, np.tile(a0, (1800, 1)), 0.1, wind).states
        travelled = np.hypot(*(sim.states[-1, [0, 2]] - x0[[0, 2]]))
        assert travelled < 0.5 * np.hypot(*(held[-1, [0, 2]] - x0[[0, 2]])), ship
        # until the plan ends the ship follows it exactly as a plain follower does
        C = follow_plans([plan], lim.names, lim.lag, 0.1 * np.arange(100))
        ref = simulate(model, x0, a0, C, 0.1, wind).states
        assert np.allclose(sim.states[:101], ref)


def test_the_safe_state_hovers_at_rest_and_brakes_when_moving():
    model = build_model("A")
    lim = limits(model)
    s, p = lim.names.index("delta_stbd"), lim.names.index("delta_port")
    moving = safe_command(model, lim, [0.0, 0.4, 0.0, 0.0, 0.0, 0.0], (0.0, 0.0))
    at_rest = safe_command(model, lim, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], (0.0, 0.0))
    assert moving[s] == -moving[p] and at_rest[s] == -at_rest[p]  # symmetric: no yaw
    assert moving[s] > at_rest[s] > np.radians(60.0)  # braking opens wider than hover
    out = model.forces(x=[0.0] * 6, a=at_rest, w=[0.0] * 4)
    surge = sum(float(out[k]) for k in ("X_H", "X_P", "X_R", "X_A"))
    full = model.forces(x=[0.0] * 6, a=lim.neutral(), w=[0.0] * 4)
    thrust = sum(float(full[k]) for k in ("X_H", "X_P", "X_R", "X_A"))
    assert abs(surge) < 0.05 * thrust  # hover: almost no surge force at rest


def test_a_ship_at_rest_where_its_plan_ended_keeps_the_plans_last_actuators():
    """The plan's end holds the ship against the wind (zero accelerations there): a ship
    at rest at that pose keeps those actuators instead of going to hover."""
    model = build_model("A")
    lim = limits(model)
    n = lim.names.index("n_bt")
    plan = const_plan(lim, 0.0, {"n_bt": 5.0}, tf=10.0)  # ends at (0, 0, 0), at rest
    at_end = safe_command(model, lim, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0], (0.5, 1.0), plan)
    assert at_end[n] == 5.0
    away = safe_command(model, lim, [5.0, 0.0, 0.0, 0.0, 0.0, 0.0], (0.5, 1.0), plan)
    assert away[n] == 0.0  # elsewhere: hover, thruster neutral


def _plan_with(lim, **changes) -> Trajectory:
    """A verified 60 s plan from (0, 0) at rest, stamped 10 s, with ``changes``."""
    p = const_plan(lim, 10.0, {})
    fields = {
        "plan_id": p.plan_id, "stamp": p.stamp, "ship": "A", "status": "feasible",
        "message": "", "wind": p.wind, "t": p.t, "X": p.X, "A": p.A,
        "actuator_names": p.actuator_names, "solver": p.solver, "checks": {"passed": True},
    }  # fmt: skip
    return Trajectory(**(fields | changes))


def _bad_actuator(lim, value: float) -> np.ndarray:
    A = const_plan(lim, 10.0, {}).A.copy()
    A[lim.names.index("n_bt")] = value
    return A


@pytest.mark.parametrize(
    "change, field",
    [
        ({"ship": "B"}, "ship"),  # a plan for another ship
        ({"status": "infeasible"}, "status"),
        ({"checks": {"passed": False}}, "checks"),  # its verification failed
        ({"actuator_names": ("a", "b", "c", "d")}, "actuator_names"),
        ({"A": "1e6"}, "actuators.n_bt"),  # an actuator value of 1e6
        ({"A": "nan"}, "actuators.n_bt"),
        ({"stamp": 5.0}, "stamp"),  # older than the plan followed (a replay)
        ({"plan_id": "current"}, "plan_id"),  # the plan followed, again
        ({"stamp": -100.0}, "stamp"),  # over already
        ({"X": np.tile([[40.0], [0.0], [0.0], [0.0], [0.0], [0.0]], (1, 2))}, "states"),  # far
    ],
)
def test_a_follower_refuses_plans_it_must_not_follow(change, field):
    from berth_planner_py.errors import InputError
    from berth_planner_py.following import check_plan

    lim = limits(build_model("A"))
    if isinstance(change.get("A"), str):
        change = {"A": _bad_actuator(lim, float(change["A"]))}
    current = _plan_with(lim, plan_id="current", stamp=8.0)
    x = np.zeros(6)
    check_plan(_plan_with(lim), "A", lim, x, 12.0, current, 3.0)  # the plan as it is: fine
    with pytest.raises(InputError) as e:
        check_plan(_plan_with(lim, **change), "A", lim, x, 12.0, current, 3.0)
    assert e.value.field == field


def test_a_replan_starts_from_the_plan_while_the_ship_is_near_it():
    """Within twice the docking acceptance of the plan (0.6 m, 0.1 rad, 0.05 m/s, 0.02
    rad/s) the start is the plan's own state and actuators; further off, or outside the
    plan's time span, it is the measurement."""
    lim = limits(build_model("A"))
    plan = const_plan(lim, 10.0, {"n_bt": 5.0})
    on_plan = np.zeros(6)
    a = lim.neutral()
    near = on_plan + np.array([0.4, 0.03, 0.0, 0.0, 0.05, 0.01])
    x, act, stitched = stitched_start(plan, lim.names, 20.0, near, a)
    assert stitched and np.array_equal(x, on_plan)
    assert act[lim.names.index("n_bt")] == 5.0
    for off in ([0.7, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0.15, 0], [0, 0.06, 0, 0, 0, 0]):
        x, act, stitched = stitched_start(plan, lim.names, 20.0, np.array(off, float), a)
        assert not stitched and np.array_equal(x, off) and np.array_equal(act, a)
    assert not stitched_start(plan, lim.names, 75.0, near, a)[2]  # after the plan's end
    assert not stitched_start(None, lim.names, 20.0, near, a)[2]
