"""The planner's output satisfies its constraints (checked here independently of the NLP),
warm starts work, broken plans fail verification, bad requests come back as `rejected`."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely

from berth_msgs_json import Plan, decode
from berth_planner_py.domain import domain_vertices
from berth_planner_py.errors import InputError
from berth_planner_py.plan_message import from_message, to_plan_dict
from berth_planner_py.planner import Planner
from berth_planner_py.port import DockingPose
from berth_planner_py.problem import PlannerOptions
from berth_planner_py.trajectory import WarmStart
from berth_planner_py.verify import verify

START = (14.0, 0.2, -2.0, 0.0, math.pi, 0.0)  # 17 m from the default docking pose
#: At rest 2 m off the berth, 0.55 m toward the pier: the domain reaches over it, the hull not
RECOVERY_START = (-1.0, 0.0, -0.45, 0.0, math.pi, 0.0)


@pytest.fixture(scope="module")
def planner():
    return Planner("A", options=PlannerOptions(n_segments=20, max_solve_time=120))


@pytest.fixture(scope="module")
def solved(planner):
    req = planner.request(START, wind_speed=0.5, wind_direction=math.radians(45))
    return req, planner.plan(req)


def arrays(plan, names):
    return plan.t, plan.X, plan.actuators_for(names)


def test_plan_is_valid_and_decodes(solved):
    _, res = solved
    assert res.ok, res.reason
    msg = decode(json.dumps(to_plan_dict(res.trajectory)), Plan)
    assert msg.status == res.status and msg.ship == "A"
    assert res.trajectory.checks["passed"] is True
    back = from_message(msg)  # the adapter round trip keeps every number
    assert np.array_equal(back.X, res.trajectory.X) and np.array_equal(back.t, res.trajectory.t)
    assert back.actuator_names == res.trajectory.actuator_names


def test_plan_satisfies_constraints_independently(planner, solved):
    req, res = solved
    assert planner.verify(req, res.trajectory).passed  # the planner's check, once more
    t, X, A = arrays(res.trajectory, planner.limits.names)
    lim = planner.limits
    # actuator bounds and slew rates
    assert np.all(A >= lim.lo[:, None] - 1e-6) and np.all(A <= lim.hi[:, None] + 1e-6)
    rate = np.abs(np.diff(A, axis=1)) / np.diff(t)
    assert np.all(rate <= lim.rate[:, None] + 1e-6)
    assert np.allclose(A[lim.names.index("n_prop")], 10.0)
    # speed band at every knot after the start
    g = req.goal
    D = np.hypot(X[0] - g.x, X[2] - g.y)
    lo, hi = planner.options.speed_band.limits(D, 3.0)
    assert np.all(X[1, 1:] <= hi[1:] + 1e-3) and np.all(X[1, 1:] >= lo[1:] - 1e-3)
    # ship domain inside the water at every knot (exact test)
    for k in range(1, X.shape[1]):
        poly = shapely.Polygon(
            domain_vertices(planner.dom, X[0, k], X[2, k], X[4, k], X[1, k], X[3, k])
        )
        assert planner.port.water.contains(poly), k
    # terminal pose and rest within tolerance (an early-stopped plan meets the NLP's
    # constraints to 1e-3 of their units: m and rad here; speeds are variable bounds)
    tol = planner.options.goal_tolerance
    assert math.hypot(X[0, -1] - g.x, X[2, -1] - g.y) <= tol.position + 1e-3
    assert abs(math.remainder(X[4, -1] - g.psi, 2 * math.pi)) <= tol.heading + 1e-3
    assert abs(X[1, -1]) <= tol.speed + 1e-9 and abs(X[3, -1]) <= tol.speed + 1e-9
    assert res.trajectory.checks["max_defect"] < 0.01


def test_warm_start_replans_from_the_previous_plan(planner, solved):
    req, res = solved
    p = res.trajectory
    s = [np.interp(2.0, p.t, p.state(n)) for n in ("x", "u", "y", "v", "psi", "r")]
    a = [np.interp(2.0, p.t, p.actuator(n)) for n in planner.limits.names]
    s[0] += 0.05
    req2 = planner.request(s, req.wind_speed, req.wind_direction, stamp=2.0, start_actuators=a)
    r2 = planner.plan(req2, warm_start=res.warm_start)
    assert r2.ok, r2.reason
    assert r2.trajectory.solver.init.startswith("previous") and r2.stats["warm"] is True
    assert r2.trajectory.problem["start"]["x"] == pytest.approx(s[0])
    assert r2.warm_start is not None and r2.warm_start.stamp == 2.0
    # drifts = "cold" (default): the cold plan reports its open-loop drifts, the replan not
    assert res.trajectory.checks["open_loop_drift"] >= 0.0
    assert math.isnan(r2.trajectory.checks["open_loop_drift"])
    # the planner keeps no solution of its own: without a warm start it starts cold
    cold = planner.plan(req2)
    assert cold.trajectory.solver.init in ("linear", "route")
    assert cold.trajectory.checks["open_loop_drift"] >= 0.0


def test_an_iteration_budget_bounds_a_warm_replan(planner, solved):
    """``iteration_budget`` (the node's ``replan_iterations``) stops a warm replan whose
    start moved far off the plan after that many iterations, whatever the wall-time bound;
    the answer is a plan only if that iterate passes verification, and the call does not
    throw."""
    req, res = solved
    p = res.trajectory
    s = [np.interp(2.0, p.t, p.state(n)) for n in ("x", "u", "y", "v", "psi", "r")]
    a = [np.interp(2.0, p.t, p.actuator(n)) for n in planner.limits.names]
    s[2] += 1.0  # 1 m to port: the warm start is no longer near a solution
    req2 = planner.request(s, req.wind_speed, req.wind_direction, stamp=2.0, start_actuators=a)
    bounded = planner.plan(req2, warm_start=res.warm_start, iteration_budget=1)
    assert bounded.iterations <= 1 and not bounded.ok, bounded.reason
    assert "Maximum_Iterations_Exceeded" in bounded.reason
    free = planner.plan(req2, warm_start=res.warm_start)
    assert free.ok and free.iterations > 1, free.reason


def test_verification_catches_a_broken_plan(planner, solved):
    req, res = solved
    t, X, A = arrays(res.trajectory, planner.limits.names)
    X = X.copy()
    X[2, 8] += 0.5  # a 0.5 m jump in y0 at knot 8
    o = planner.options
    ch = verify(
        planner.model,
        planner.limits,
        planner.port,
        planner.dom,
        o.speed_band,
        o.goal_tolerance,
        req,
        t,
        X,
        A,
    )
    assert not ch.passed and ch.max_defect > 0.4


@pytest.mark.parametrize(
    "start, kw, field",
    [
        ((-20.0, 0.0, 3.0, 0.0, 0.0, 0.0), {}, "start"),  # on the pier
        ((20.0, float("nan"), 0.0, 0.0, math.pi, 0.0), {}, "start.u"),
        ((20.0, 0.2, 0.0, 0.0, math.pi, 0.0), {"wind_speed": -1.0}, "wind.speed"),
        ((20.0, 0.2, 0.0, 0.0, math.pi, 0.0), {"current": (math.nan, 0.0)}, "current.x"),
        ((20.0, 0.2, 0.0, 0.0, math.pi, 0.0), {"current": (0.0, 6.0)}, "current"),
        (
            (20.0, 0.2, 0.0, 0.0, math.pi, 0.0),
            {"goal": DockingPose(-20.0, 3.0, math.pi)},
            "goal",
        ),  # goal on land
    ],
)
def test_bad_requests_are_rejected_not_raised(planner, start, kw, field):
    res = planner.plan(planner.request(start, **kw))
    assert res.status == "rejected" and res.trajectory is None and res.warm_start is None
    assert res.reason.startswith(field)


def test_a_plan_in_a_current_holds_in_that_current_and_says_so(planner):
    """A plan made for a beam current is verified in it (its replay from the knots in the
    planner's model with that current meets the knots), carries it through the Plan
    message, and is not a plan for still water: replayed without the current, the ship
    ends far from the berth."""
    from berth_planner_py.simulate import replay

    current = (0.0, 0.03)  # along y0: onto the pier side of the pond's berth
    req = planner.request(START, current=current)
    res = planner.plan(req)
    assert res.ok, res.reason
    tr = res.trajectory
    assert tr.current == current and tr.problem["current"] == {"x": 0.0, "y": 0.03}
    back = from_message(decode(json.dumps(to_plan_dict(tr)), Plan))
    assert back.current == current
    A = tr.actuators_for(planner.limits.names)
    _, X_in = replay(planner.model, tr.X[:, 0], tr.t, A.T, 0.05, tr.environment)
    _, X_still = replay(planner.model, tr.X[:, 0], tr.t, A.T, 0.05, tr.wind)
    end = tr.X[[0, 2], -1]
    assert np.hypot(*(X_in[-1, [0, 2]] - end)) < 0.5
    assert np.hypot(*(X_still[-1, [0, 2]] - end)) > 2.0


def test_a_plan_without_a_lost_actuator_never_uses_it(planner):
    """A bow thruster found stopped: the plan keeps it at 0 throughout (the NLP is not
    rebuilt: its bounds pin it), arrives at rest without the terminal hold (two blades
    cannot hold ship A still), says both in its problem block, and an actuator the ship
    lacks is rejected by name."""
    req = planner.request(START, wind_speed=0.3, lost_actuators=("n_bt",))
    assert planner.holds_still(planner.request(START, wind_speed=0.3))
    assert not planner.holds_still(req)
    res = planner.plan(req)
    assert res.ok, res.reason
    tr = res.trajectory
    assert np.all(tr.actuator("n_bt") == 0.0)
    assert tr.problem["lost_actuators"] == ["n_bt"]
    assert tr.problem["options"]["terminal_hold"] is False
    bad = planner.plan(planner.request(START, lost_actuators=("stern_thruster",)))
    assert bad.status == "rejected" and bad.reason.startswith("lost_actuators")


def test_fewer_collision_rows_per_sample_plan_the_same_start(solved):
    """With 6 of a region's 8 faces per sample (``sample_faces``) the NLP has 6 collision
    rows per sample and the start is planned and verified like with every face."""
    req, every = solved
    six = Planner("A", options=PlannerOptions(n_segments=20, max_solve_time=120, sample_faces=6))
    tr = six.transcription
    rows = tr.constraints["collision"].rows
    assert rows.stop - rows.start == tr.S * 6
    res = six.plan(req)
    assert res.ok and res.checks.passed, res.reason
    assert every.ok and res.tf == pytest.approx(every.tf, rel=0.05)


def test_bad_options_name_the_field():
    with pytest.raises(InputError, match=r"options\.n_segments"):
        PlannerOptions(n_segments=1).validated()
    with pytest.raises(InputError, match=r"options\.objective"):
        PlannerOptions(objective="fastest").validated()
    for aspect in (0.5, float("nan"), 11.0, "3"):
        with pytest.raises(InputError, match=r"options\.corridor_aspect"):
            PlannerOptions(corridor_aspect=aspect).validated()
    bad = {
        "early_stop_dual": (-0.1, float("inf")),
        "verify_step": (0.0, 0.5),
        "threads": (0, 2.0, True),
        "warm_stop": ("first",),
        "drifts": ("sometimes",),
        "sample_faces": (0, 33, 6.0),
    }
    for name, values in bad.items():
        for v in values:
            with pytest.raises(InputError, match=rf"options\.{name}"):
                PlannerOptions(**{name: v}).validated()


def test_band_allowance_recovers_linearly_to_the_margin():
    from berth_planner_py.problem import BAND_RECOVERY_TIME, band_allowance

    t = np.array([0.0, 0.5 * BAND_RECOVERY_TIME, BAND_RECOVERY_TIME, 2 * BAND_RECOVERY_TIME])
    a = band_allowance(0.05, t, 0.01)
    np.testing.assert_allclose(a, [0.05, 0.02, -0.01, -0.01])
    # a start inside the band gets no allowance, only the margin
    np.testing.assert_allclose(band_allowance(-0.2, t, 0.01), -0.01)


def test_a_ship_turns_round_when_the_berth_is_behind_its_beam():
    from berth_planner_py.port import DockingPose
    from berth_planner_py.problem import SpeedBand, turns_round

    goal, band, L = DockingPose(0.0, 0.0, 0.0), SpeedBand(), 3.0
    assert not turns_round((10.0, 0.2, 0.0, 0.0, np.pi, 0.0), goal, band, L)  # bow toward it
    assert not turns_round((10.0, 0.2, 0.0, 0.0, np.radians(-95.0), 0.0), goal, band, L)
    assert turns_round((10.0, 0.0, 0.0, 0.0, np.radians(80.0), 0.0), goal, band, L)
    wound = np.radians(90.0) + 4 * np.pi
    assert turns_round((0.0, 0.0, 10.0, 0.0, wound, 0.0), goal, band, L)


def test_a_ship_at_rest_far_off_its_docking_heading_turns_round():
    """Bow toward the berth point (5 deg off its bearing) but 95 deg off the docking
    heading: at rest (below the band) the ship gets under way and turns round, so no lower
    limit; under way inside the band it is on an approach and keeps it."""
    from berth_planner_py.port import DockingPose
    from berth_planner_py.problem import SpeedBand, turns_round

    goal, band, L = DockingPose(0.0, 0.0, 0.0), SpeedBand(), 3.0
    lo, hi = band.limits(10.0, L)
    at_rest = (0.0, 0.0, 10.0, 0.0, np.radians(-95.0), 0.0)  # berth point dead ahead
    under_way = (0.0, 0.5 * (lo + hi), 10.0, 0.0, np.radians(-95.0), 0.0)
    assert turns_round(at_rest, goal, band, L)
    assert not turns_round(under_way, goal, band, L)
    near = (0.0, 0.0, 10.0, 0.0, np.radians(-85.0), 0.0)  # 85 deg off the docking heading
    assert not turns_round(near, goal, band, L)


def test_max_solve_time_bounds_the_whole_call():
    """The budget covers the corridor re-assignment too: a call that runs out of time
    reports it and does not start a second solve."""
    pl = Planner("A", options=PlannerOptions(n_segments=20, max_solve_time=0.005))
    pl.prepare()
    res = pl.plan(pl.request(START, wind_speed=0.5, wind_direction=math.radians(45)))
    assert not res.ok and "Maximum_Wall_Time_Exceeded" in res.reason, res.reason
    assert "+reassign" not in res.stats["init"]
    assert res.solve_time < 0.005 + 3.0  # the budget plus guess, corridor, verification
    assert res.warm_start is None  # a timed-out iterate is not offered as a warm start


def test_early_stop_returns_a_verified_plan_close_to_the_converged_one(solved):
    """The default early stop hands back a verified iterate; its tf is within a few per
    cent of the converged optimum (IPOPT with the exact Hessian, without early stop: with
    L-BFGS IPOPT's own convergence test rarely fires before max_iter)."""
    req, res = solved
    full = Planner(
        "A",
        options=PlannerOptions(
            n_segments=20, max_solve_time=120, early_stop=False, hessian="exact"
        ),
    ).plan(req)
    assert full.ok and full.stats["return_status"] in (
        "Solve_Succeeded",
        "Solved_To_Acceptable_Level",
    )
    assert res.ok and res.trajectory.checks["passed"] is True
    if res.stats["return_status"] == "Stopped_Early_Objective_Settled":
        assert res.status == "feasible" and "stopped early" in res.reason
    assert full.tf * (1 - 1e-3) <= res.tf <= full.tf * 1.05


#: The first request of closed-loop study case 14 (seed 2026): a ship at 0.3 m/s in a
#: 0.017 m/s current, its wind and current as estimated, its start actuators reported.
CASE14_START = (29.6634, 0.30336, 2.44008, -0.00269, -2.69737, 0.00243)
CASE14_ENVIRONMENT = {"wind": (0.99272, 0.67751), "current": (0.00746, -0.01490)}


def test_early_stop_does_not_take_the_rise_back_to_feasibility_for_a_settled_objective():
    """A cold solve whose objective rises for 30 iterations while feasibility is restored
    has not settled (docs/nlp.md, "Early stop"): the plan is within 2 % of the solve run
    to its iteration limit without early stop. Stopped there, it was 54 % longer."""
    wind, current = CASE14_ENVIRONMENT["wind"], CASE14_ENVIRONMENT["current"]
    actuators = (0.0, 0.0, 10.0, 0.0)
    tf = {}
    for early in (True, False):
        pl = Planner("A", options=PlannerOptions(early_stop=early))
        req = pl.request(CASE14_START, *wind, current=current, start_actuators=actuators)
        res = pl.plan(req)
        assert res.ok, res.reason
        tf[early] = res.tf
    assert tf[True] <= 1.02 * tf[False], tf


def test_domain_allowance_holds_then_ramps_to_zero():
    from berth_planner_py.problem import (
        DOMAIN_RECOVERY_HOLD,
        DOMAIN_RECOVERY_SLACK,
        DOMAIN_RECOVERY_TIME,
        domain_allowance,
    )

    t = np.array(
        [
            0.0,
            DOMAIN_RECOVERY_HOLD,
            0.5 * (DOMAIN_RECOVERY_HOLD + DOMAIN_RECOVERY_TIME),
            DOMAIN_RECOVERY_TIME,
            2 * DOMAIN_RECOVERY_TIME,
        ]
    )
    e = 0.1 + DOMAIN_RECOVERY_SLACK
    np.testing.assert_allclose(domain_allowance(0.1, t), [e, e, 0.5 * e, 0.0, 0.0])
    np.testing.assert_allclose(domain_allowance(0.0, t), 0.0)  # a start inside: none


def test_a_start_with_the_domain_over_the_pier_gets_a_recovering_plan(planner):
    """The hull is in the water but the ship domain reaches over the pier: the plan may
    keep the excess near the start and must be back inside after the recovery time
    (without the allowance every such request was infeasible at its first sample)."""
    from berth_planner_py.problem import DOMAIN_RECOVERY_TIME

    start = RECOVERY_START
    dom0 = shapely.Polygon(domain_vertices(planner.dom, start[0], start[2], start[4], 0, 0))
    assert not planner.port.water.contains(dom0)  # the premise
    res = planner.plan(planner.request(start, wind_speed=0.5, wind_direction=math.radians(45)))
    assert res.ok, res.reason
    rec = res.trajectory.problem["ship_domain"]["recovery"]
    assert rec["excess0"] > 0.05
    t, X, _ = arrays(res.trajectory, planner.limits.names)
    for k in np.flatnonzero(t >= DOMAIN_RECOVERY_TIME):
        poly = shapely.Polygon(
            domain_vertices(planner.dom, X[0, k], X[2, k], X[4, k], X[1, k], X[3, k])
        )
        assert planner.port.water.contains(poly), k
    assert res.trajectory.checks["hull_inside"] is True


def test_a_looping_plan_is_replaced_by_a_loop_free_one():
    """A start handed in that circles once leads the solver to a plan that loops; the
    planner notices (``checks.loop``) and returns the loop-free plan it finds from the
    route-following guess instead, saying so (docs/nlp.md, "Loops")."""
    planner = Planner("A")  # N = 30: room in the horizon for the circle
    req = planner.request((40.0, 0.25, -6.0, 0.0, math.pi, 0.0), 0.3, 1.0)
    res = planner.plan(req)
    assert res.ok and not res.trajectory.checks["loop"], res.reason
    w = res.warm_start
    phase = 2.0 * math.pi * np.clip(3.0 * w.t / w.t[-1], 0.0, 1.0)  # a circle, first third
    X = w.X.copy()
    X[0] += 5.0 * np.sin(phase)
    X[2] += 5.0 * (1.0 - np.cos(phase))
    X[4] += phase
    out = planner.plan(req, warm_start=WarmStart(w.t, X, w.A, w.stamp, None, own=False))
    assert out.ok, out.reason
    c = out.trajectory.checks
    assert not c["loop"] and c.get("loop_free_replan") and "looped" in out.reason
    assert abs(c["net_heading_change"] - res.trajectory.checks["net_heading_change"]) < 0.5


def test_a_ship_at_its_berth_is_held_there(planner):
    """At rest 0.2 m off the docking pose with the blades at hover (as after berthing): a
    station-keeping plan of fixed duration that ends at the berth. Planned toward the
    berth instead, the speed band's positive lower limit made every such replan fail."""
    from berth_planner_py.acceptance import terminal_error
    from berth_planner_py.following import safe_command
    from berth_planner_py.planner import HOLD_TIME

    g = planner.goal
    x = (g.x + 0.2, 0.0, g.y + 0.1, 0.0, g.psi + 0.02, 0.0)
    wind = (0.5, 1.0)
    a = safe_command(planner.model, planner.limits, x, wind)
    res = planner.plan(planner.request(x, *wind, start_actuators=tuple(a)))
    assert res.ok and "holding at the berth" in res.reason, res.reason
    assert res.tf == pytest.approx(HOLD_TIME)
    err = terminal_error(res.trajectory.X[:, -1], g)
    tol = planner.options.goal_tolerance
    assert err["position"] <= tol.position and err["heading"] <= tol.heading
    # a ship still approaching outside the zone (0.5 L) is planned toward the berth
    moving = planner.plan(
        planner.request((g.x + 2.0, 0.08, g.y, 0.0, g.psi, 0.0), *wind), time_budget=2.0
    )
    assert "holding" not in moving.reason


def test_replans_every_2_s_hold_the_ship_in_its_berth_zone(planner):
    """Station keeping as a node does it: a replan every 2 s, each from the state reached
    along the last plan (the actuator lag simulated). Every replan is a valid hold plan,
    also from a ship that drifts at 0.05 m/s or more inside the zone (planned toward the
    berth with the band, those failed after 15 s), and the ship stays in its zone."""
    from berth_planner_py.acceptance import HOLD_RADIUS, terminal_error
    from berth_planner_py.following import follow_then_stop, safe_command

    g, lim, wind = planner.goal, planner.limits, (0.5, 1.0)
    x = np.array([g.x + 0.1, 0.07, g.y + 0.05, 0.0, g.psi + 0.01, 0.0])  # drifting past
    a = safe_command(planner.model, lim, x, wind)
    for k in range(15):
        req = planner.request(x, *wind, stamp=2.0 * k, start_actuators=tuple(a))
        res = planner.plan(req, time_budget=5.0)
        assert res.ok and "holding at the berth" in res.reason, (k, res.reason)
        sim = follow_then_stop(planner.model, lim, x, a, res.trajectory, 2.0 * k, 40, 0.05, wind)
        x, a = sim.states[-1].copy(), sim.actuators[-1].copy()
        assert terminal_error(x, g)["position"] <= HOLD_RADIUS * planner.L


def test_a_planner_without_the_band_holds_at_the_berth_too():
    """The station-keeping plan turns the band off; a planner built without one has no
    band rows to turn off (it raised KeyError)."""
    from berth_planner_py.problem import SpeedBand

    opts = PlannerOptions(
        n_segments=6, codegen="off", speed_band=SpeedBand(enabled=False), max_solve_time=5.0
    )
    pl = Planner("A", options=opts)
    g = pl.goal
    res = pl.plan(pl.request((g.x + 0.1, 0.0, g.y, 0.0, g.psi, 0.0), 0.0, 0.0))
    assert "holding at the berth" in res.reason, res.reason
