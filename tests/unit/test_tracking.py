"""Plan tracking (tracking.py): feedback along a plan and station keeping at its berth,
against the same plan's commands applied open loop, on a ship that is not the model."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from berth_planner_py.acceptance import (
    DOCKING_ACCEPTANCE,
    at_berth,
    domain_polygons,
    is_berthed,
    min_clearance,
    terminal_error,
)
from berth_planner_py.disturbances import Current, Disturbances
from berth_planner_py.following import follow_then_stop, safe_command
from berth_planner_py.planner import Planner
from berth_planner_py.plant import Plant
from berth_planner_py.ships.model import IPSI, IR, IU, IV, IX, IY, build_model
from berth_planner_py.simulate import limits
from berth_planner_py.studies.cases import case_request
from berth_planner_py.tracking import (
    EQUILIBRIUM_TOLERANCE,
    IntegralAction,
    PlanTracker,
    _accelerations,
    equilibrium,
    predict_tracked,
    to_command,
    to_law_variable,
    track,
)
from berth_planner_py.trajectory import SolverReport, Trajectory, WarmStart

DT = 0.05
HOLD = 300.0  # s after the plan's end


@pytest.fixture(scope="module")
def case6():
    """Paper case 6 planned for ship A, its tracking law, and a simulated ship whose hull
    coefficients are 10 % larger than the planner's."""
    pl = Planner("A")
    req = case_request(pl, 6)
    res = pl.plan(req)
    assert res.ok, res.reason
    truth = build_model("A", pl.options.saturation_profile, {"hull": 1.1})
    law = PlanTracker(pl.model, pl.limits).law(res.trajectory)
    return pl, req, res.trajectory, truth, law


def _runs(case6):
    pl, req, plan, truth, law = case6
    lim = limits(truth)
    wind = (req.wind_speed, req.wind_direction)
    x0, a0 = np.array(req.start), pl.start_actuators(req)
    n = round((plan.tf + HOLD) / DT)

    def fallback(x):
        return safe_command(truth, lim, x, wind, plan)

    tracked = track(truth, lim, law, x0, a0, plan.stamp, n, DT, wind, 2, fallback)
    open_loop = follow_then_stop(truth, lim, x0, a0, plan, plan.stamp, n, DT, wind)
    return tracked, open_loop, round(plan.tf / DT)


@pytest.fixture(scope="module")
def runs(case6):
    return _runs(case6)


def test_a_ship_unlike_the_model_ends_its_plan_berthed_only_when_tracked(case6, runs):
    """Hull +10 %: applied open loop the plan's commands leave the ship 0.77 m from the
    berth at tf; tracked it is berthed there."""
    goal = case6[1].goal
    tracked, open_loop, k = runs
    assert is_berthed(tracked.states[k], goal)
    assert not is_berthed(open_loop.states[k], goal)


def test_station_keeping_holds_the_ship_at_its_berth_for_five_minutes(case6, runs):
    """After the plan's end, in the plan's wind (0.75 m/s): the tracked ship stays berthed
    for all 300 s and its ship domain inside the water; open loop (the safe state) it
    drifts metres and onto the quay."""
    pl, req = case6[0], case6[1]
    tracked, open_loop, k = runs
    err = terminal_error(tracked.states[k:], req.goal)
    assert np.all(err["position"] <= DOCKING_ACCEPTANCE.position)
    assert np.all(err["heading"] <= DOCKING_ACCEPTANCE.heading)
    assert np.all(err["speed"] <= DOCKING_ACCEPTANCE.speed)
    assert min_clearance(pl.port, domain_polygons(pl.dom, tracked.states[k::10])) > 0.0
    drift = terminal_error(open_loop.states[-1], req.goal)["position"]
    assert drift > 2.0


def test_the_hold_is_an_equilibrium_at_the_berth(case6):
    """The station-keeping reference is the berth at rest with actuators that balance the
    plan's wind there (zero accelerations), the bow thruster working against it."""
    pl, req, plan, _, law = case6
    z = law.Z[-1]
    assert (z[0], z[2], z[4]) == pytest.approx((req.goal.x, req.goal.y, req.goal.psi))
    assert np.all(z[[IU, IV, IR]] == 0.0)
    acc = np.asarray(_accelerations(pl.model)(z[:6], z[6:], plan.environment)[0])
    assert np.max(np.abs(acc)) <= EQUILIBRIUM_TOLERANCE
    assert abs(z[6 + pl.limits.names.index("n_bt")]) > 1.0


def test_no_equilibrium_for_two_actuators_and_three_equations():
    """Ship B (rudder and propeller) cannot be held at rest in a cross wind."""
    m = build_model("B")
    lim = limits(m)
    from berth_planner_py.port import DockingPose

    pose = DockingPose(-3.0, -1.0, np.pi)
    assert equilibrium(m, lim, pose, (0.5, np.pi / 2), lim.neutral()) is None


def test_outside_the_berth_zone_after_the_plan_the_law_stops_the_ship_where_it_is(case6):
    """A ship whose plan ran out two ship lengths before its berth, still at 0.15 m/s and
    0.8 rad off the docking heading: the law brakes it and holds it at rest there for
    200 s in the plan's wind (the safe state, which does not hold sway and yaw, lets it
    drift and turn); without a station-keeping gain, or with a hold that is no
    equilibrium, the law gives no command there."""
    pl, req, plan, _, law = case6
    wind = (req.wind_speed, req.wind_direction)
    a_end = plan.actuators_for(pl.limits.names)[:, -1]
    x0 = plan.X[:, -1].copy()
    x0[IX] += 2.0 * pl.L
    x0[IPSI] -= 0.8
    x0[IU] = 0.15
    no_gain = dataclasses.replace(law, K_end=None)

    def run(fallback_only: bool):
        held = no_gain if fallback_only else law
        n = round(200.0 / DT)
        return track(
            pl.model,
            pl.limits,
            held,
            x0,
            a_end,
            plan.end + 1.0,
            n,
            DT,
            wind,
            every=2,
            fallback=lambda x: safe_command(pl.model, pl.limits, x, wind, plan),
        ).states

    stopped, drifted = run(False), run(True)
    travelled = np.hypot(stopped[:, IX] - x0[IX], stopped[:, IY] - x0[IY])
    assert travelled.max() < 2.5  # its braking distance, then at rest
    assert travelled[-1] - travelled[len(travelled) // 2] < 0.1
    assert np.hypot(stopped[-1, IU], stopped[-1, IV]) < 0.01
    assert abs(stopped[-1, IPSI] - stopped[0, IPSI]) < 0.3
    # the safe state turns with the wind
    assert abs(drifted[-1, IPSI] - drifted[0, IPSI]) > 1.0
    assert no_gain.command(plan.end + 1.0, x0, a_end) is None
    # a hold that is no equilibrium (a lost actuator, ship B) holds at the berth only
    unbalanced = dataclasses.replace(law, balanced=False)
    assert unbalanced.command(plan.end + 1.0, x0, a_end) is None
    assert unbalanced.command(plan.end + 1.0, plan.X[:, -1], a_end) is not None


def test_commands_stay_in_the_physical_ranges_and_fixed_actuators_keep_their_value(case6):
    pl, _, plan, _, law = case6
    lim = pl.limits
    x = plan.X[:, 10].copy()
    x[2] += 5.0  # a large error saturates the feedback
    c = law.command(plan.stamp + plan.t[10], x, plan.actuators_for(lim.names)[:, 10])
    assert np.all(c >= lim.phys_lo) and np.all(c <= lim.phys_hi)
    assert c[lim.names.index("n_prop")] == 10.0


def test_signed_square_variable_round_trips():
    square = np.array([False, True])
    scale = np.array([0.5, 6.75])
    c = np.array([[-0.3, -12.0], [0.2, 0.0], [0.0, 4.0]])
    assert to_command(to_law_variable(c, square, scale), square, scale) == pytest.approx(c)


def test_a_tracked_prediction_follows_the_plan(case6):
    """What the planner node predicts for a ship whose tracker follows the plan: 60 s on
    from the plan's start, within 5 cm of the plan's own state."""
    pl, req, plan, _, law = case6
    wind = (req.wind_speed, req.wind_direction)
    a0 = pl.start_actuators(req)
    x, _ = predict_tracked(
        pl.model, pl.limits, np.array(req.start), a0, plan.stamp, 60.0, [plan], [law], wind
    )
    ref = [np.interp(plan.stamp + 60.0, law.t, law.Z[:, i]) for i in (0, 2)]
    assert np.hypot(x[0] - ref[0], x[2] - ref[1]) < 0.05


def test_a_law_at_rest_for_the_underactuated_ship_is_finite():
    """A plan of ship B that holds still: the law exists and its commands are finite."""
    m = build_model("B")
    lim = limits(m)
    t = np.linspace(0.0, 30.0, 7)
    X = np.tile(np.array([[-3.0, 0.0, -1.0, 0.0, np.pi, 0.0]]).T, (1, 7))
    A = np.tile(lim.neutral()[:, None], (1, 7))
    plan = Trajectory(
        "still",
        0.0,
        "B",
        "feasible",
        "",
        (0.5, 1.0),
        t,
        X,
        A,
        lim.names,
        SolverReport("test", 0, 0.0, 0.0, "test"),
        {},
        {"goal": {"x": -3.0, "y": -1.0, "psi": np.pi}},
    )
    law = PlanTracker(m, lim).law(plan)
    c = law.command(10.0, X[:, 0] + 0.01, lim.neutral())
    assert c is not None and np.all(np.isfinite(c))


def test_a_tracked_ship_in_its_berth_zone_gets_the_equilibrium_plan(case6):
    """From 0.4 m off the berth, drifting: the plan for a tracked ship is the berth at
    rest with the wind balanced, verified; for an untracked one a station-keeping solve."""
    pl, req = case6[0], case6[1]
    g = req.goal
    start = [g.x + 0.3, 0.01, g.y - 0.25, 0.005, g.psi + 0.02, 0.0]
    near = pl.request(start, req.wind_speed, req.wind_direction)
    held = pl.plan(near, tracked=True)
    assert held.ok and held.stats["init"] == "equilibrium", held.reason
    X = held.trajectory.X
    assert np.allclose(X, X[:, :1]) and X[0, 0] == g.x and X[2, 0] == g.y
    assert held.checks.passed and held.tf == pytest.approx(pl.hold_horizon()[0])
    A = held.trajectory.A
    acc = np.asarray(_accelerations(pl.model)(X[:, 0], A[:, 0], held.trajectory.environment)[0])
    assert np.max(np.abs(acc)) <= EQUILIBRIUM_TOLERANCE
    assert np.all(A[:, 0] >= pl.limits.lo) and np.all(A[:, 0] <= pl.limits.hi)
    solved = pl.plan(near)
    assert solved.stats.get("init") != "equilibrium"


def test_a_tracked_ship_at_rest_on_its_plan_keeps_it_to_the_berth(case6):
    """At rest in its berth zone on the plan it follows, which still runs: the plan for a
    tracked ship is the rest of that plan, re-simulated from the request, still ending at
    the berth; off that plan, or once it is the equilibrium, the equilibrium."""
    pl, req, plan, _, _ = case6
    warm = WarmStart(plan.t, plan.X, plan.actuators_for(pl.limits.names), plan.stamp)
    tk = plan.knot_times()
    resting = [k for k in range(len(tk)) if at_berth(plan.X[:, k], req.goal, pl.L)]
    k = resting[0]
    assert k < len(tk) - 2, "the plan comes to rest in its berth zone before its end"
    t = float(tk[k])
    acts = plan.A[:, k]
    on = pl.request(plan.X[:, k], req.wind_speed, req.wind_direction, t, start_actuators=acts)
    kept = pl.plan(on, warm, tracked=True)
    assert kept.ok and kept.stats["init"] == "kept", kept.reason
    assert kept.tf == pytest.approx(plan.end - t)
    assert kept.checks.passed and kept.checks.terminal_ok
    rest = kept.trajectory
    for name in ("x", "y"):  # the same path as the rest of the plan
        there = np.interp(rest.knot_times(), tk, plan.state(name))
        assert np.max(np.abs(rest.state(name) - there)) < 0.02
    off = np.array(plan.X[:, k])
    off[IY] += 0.7  # 0.7 m beside its plan, still in the zone and at rest
    beside = pl.request(off, req.wind_speed, req.wind_direction, t, start_actuators=acts)
    assert at_berth(off, req.goal, pl.L)
    assert pl.plan(beside, warm, tracked=True).stats["init"] == "equilibrium"
    held = pl.plan(on, kept.warm_start, tracked=True)
    assert held.stats["init"] == "kept"  # on the kept plan: kept again
    at_rest = pl.plan(on, pl.equilibrium_plan(on, 0.0).warm_start, tracked=True)
    assert at_rest.stats["init"] == "equilibrium"
    lost = dataclasses.replace(on, lost_actuators=("n_bt",))
    assert pl.kept_plan(lost, warm, 0.0) is None


def test_integral_action_holds_the_berth_in_a_current_the_plans_do_not_know(case6):
    """After the plan's end, at the berth in a 0.05 m/s current on the beam (the planner
    knows no current; holding needs about 21 of the thruster's 27 rps): with the
    tracker's integral the ship stays within 0.1 m of its berth; with the law's
    proportional part alone the current holds it off 0.28 m."""
    pl, req, plan, _, law = case6
    truth = pl.model
    lim = limits(truth)
    g = req.goal
    beam = Current(0.05, g.psi + np.pi / 2, variation=0.0, swing=0.0)
    x0 = np.array([g.x, 0.0, g.y, 0.0, g.psi, 0.0])
    wind = (req.wind_speed, req.wind_direction)
    ends = []
    for integrate in (True, False):
        plant = Plant(truth, lim, x0, law.Z[-1, 6:], Disturbances(current=beam), wind, plan.end)
        integral = IntegralAction()
        for _ in range(1200):  # 120 s, commands every 0.1 s
            if integrate:
                c = integral.command(law, plant.t, plant.x, plant.a, 0.1)
            else:
                c = law.command(plant.t, plant.x, plant.a)
            plant.advance(np.tile(c, (2, 1)))
        ends.append(terminal_error(plant.x, g)["position"])
    assert ends[0] < 0.1 and ends[1] > 3.0 * ends[0]


def test_the_laws_sub_steps_give_the_jacobians_of_the_simulators_step(case6):
    """The law linearises over sub-steps of up to 0.1 s (MAX_SUBSTEP); halved to the
    simulator's 0.05 s the step matrices change by under 1e-3 (entries of order 1)."""
    pl, _, plan, _, law = case6
    tracker = PlanTracker(pl.model, pl.limits)
    Z = law.Z[:-1:20]
    C = to_command(law.V[::20], law.square, law.scale)
    h = np.full(len(Z), tracker.step)
    assert tracker._substeps == 5
    A5, B5 = tracker._jacobians(Z, C, plan.wind, h)
    tracker._substeps = 10
    A10, B10 = tracker._jacobians(Z, C, plan.wind, h)
    assert np.max(np.abs(A5 - A10)) < 1e-3 and np.max(np.abs(B5 - B10)) < 1e-3
    assert np.max(np.abs(A10)) > 0.5  # not a comparison of zeros


def test_a_braking_plan_is_tracked_without_drifting_off():
    """Paper case 6's third plan in a run over ROS (``data/plan_case6_braking.json``, made
    at 26 s; the VecTwin blades brake at up to about +-1.4 rad), tracked from where that
    run's ship was 0.19 s after the plan's stamp (0.03 m off it, its blades 0.16 rad off
    the plan's), in the planner's own model, with a command every 0.5 s (the odometry
    interval on the ship's clock in the ROS fault tests, time scale 5) and no replans:
    the ship stays within 0.1 m and 0.05 rad of the plan. With the blades' trust region
    at a quarter of their range it was 2.3 m and 0.6 rad off after 60 s (docs/tracking.md,
    "Commands")."""
    from pathlib import Path

    from berth_msgs_json import Plan, decode
    from berth_planner_py.frames import wrap_angle
    from berth_planner_py.plan_message import from_message

    text = (Path(__file__).parent / "data" / "plan_case6_braking.json").read_text()
    plan = from_message(decode(text, Plan))
    model = build_model("A")
    lim = limits(model)
    law = PlanTracker(model, lim).law(plan)
    x0 = [18.459, 0.3995, -0.6273, 0.005, -2.9969, -0.0087]  # the run's odometry
    a0 = [-0.7203, 0.6762, 10.0, 0.0084]  # and actuator report, 0.19 s on
    n = round((plan.tf - 0.19) / DT)
    sim = track(model, lim, law, x0, a0, plan.stamp + 0.19, n, DT, plan.wind, every=10)
    t = np.minimum(0.19 + DT * np.arange(n + 1), plan.tf)
    ref = np.stack([np.interp(t, plan.t, row) for row in plan.X])
    off = np.hypot(sim.states[:, IX] - ref[IX], sim.states[:, IY] - ref[IY])
    assert np.max(off) < 0.1, f"{np.max(off):.2f} m off at {t[np.argmax(off)]:.0f} s"
    assert np.max(np.abs(wrap_angle(sim.states[:, IPSI] - ref[IPSI]))) < 0.05


def test_a_ship_ahead_of_a_plan_braking_at_the_blades_peak_is_not_given_ahead_thrust():
    """Closed-loop study case 108 (seed 2026), the plan made at 316 s
    (``data/plan_following_current_braking.json``), 7.7 s on: the ship 0.37 m ahead of
    its plan and 0.055 m/s faster in a following current of 0.04 m/s, its blades where
    the plan has them, near +-1.5 rad, where ship A's VecTwin brakes hardest at rest in
    the water. The law's linear correction opened the blades to +-1.26 rad, ahead
    thrust, and the ship ran onto the quay; checked on the model (``CORRECTION_SCALES``)
    the command brakes at least as hard as the plan's."""
    from pathlib import Path

    from berth_msgs_json import Plan, decode
    from berth_planner_py.plan_message import from_message

    text = (Path(__file__).parent / "data" / "plan_following_current_braking.json").read_text()
    plan = from_message(decode(text, Plan))
    model = build_model("A")
    law = PlanTracker(model, limits(model)).law(plan)
    t = plan.stamp + 7.7
    x = [-12.5329, 0.0936, -2.1135, 0.0087, 3.1506, -0.0059]  # the run's ship then
    a = law._reference(t, x)[0][6:]  # actuators at the plan's

    def surge_force(actuators) -> float:
        F = model.forces(x=x, a=actuators, w=plan.environment)
        return float(F["X_P"] + F["X_R"])

    c = law.command(t, x, a)
    assert surge_force(c) <= surge_force(a) + 1e-3, (c, surge_force(c), surge_force(a))
    assert surge_force(c) < 0.0


def test_the_integral_holds_only_where_it_would_push_a_saturated_command_further(case6):
    """Conditional integration: at the berth, a heading error large enough to drive one
    command beyond its range; a step of the integral that pushes that command further out
    is not taken, the opposite step is."""
    _, req, plan, _, law = case6
    g = req.goal
    t = plan.end + 1.0
    a = law.Z[-1, 6:]
    for err in (0.3, -0.3, 0.6, -0.6):
        x = np.array([g.x, 0.0, g.y, 0.0, g.psi + err, 0.0])
        raw = law._law_command(t, x, a, np.zeros(3))[0]
        out = np.flatnonzero((raw > law.hi + 1e-6) | (raw < law.lo - 1e-6))
        if out.size:
            break
    assert out.size, "no heading error drove a command beyond its range"
    j = int(out[0])
    above = raw[j] > law.hi[j]
    xi0 = np.zeros(3)
    grads = []
    for k in range(3):  # the command's change per unit of each integral component
        d = np.zeros(3)
        d[k] = 1e-3
        grads.append(law._law_command(t, x, a, d)[0][j] - raw[j])
    k = int(np.argmax(np.abs(grads)))
    further = np.zeros(3)
    further[k] = 1e-3 * np.sign(grads[k]) * (1.0 if above else -1.0)
    assert law.winds_up(t, x, a, xi0, further)
    assert not law.winds_up(t, x, a, xi0, -further)
