"""The solver backends: the same problem through IPOPT and SLSQP, the shared stop rules,
and the table from (how a solve ended, verification) to a plan's status."""

from __future__ import annotations

import math
import time
from types import SimpleNamespace

import numpy as np
import pytest

from berth_planner_py.planner import Planner, plan_status
from berth_planner_py.problem import PlannerOptions
from berth_planner_py.solvers import SolveKind, SolveOutcome, early_stop_rule
from berth_planner_py.solvers.ipopt import STATUS_KINDS
from berth_planner_py.solvers.monitor import StopMonitor

#: 3 m ahead of the default berth, slowly: a small problem SLSQP solves in seconds
NEAR_START = (0.0, 0.05, -1.0, 0.0, math.pi, 0.0)


@pytest.fixture(scope="module")
def both():
    out = {}
    for solver in ("ipopt", "slsqp"):
        opts = PlannerOptions(n_segments=8, solver=solver, codegen="off", max_solve_time=120)
        pl = Planner("A", options=opts)
        out[solver] = pl.plan(pl.request(NEAR_START))
    return out


def test_both_backends_solve_the_same_problem_to_the_same_plan(both):
    ip, sq = both["ipopt"], both["slsqp"]
    assert ip.ok, ip.reason
    assert sq.ok, sq.reason
    assert ip.trajectory.solver.name == "ipopt" and sq.trajectory.solver.name == "slsqp"
    # one NLP, one optimum: minimum time within 2 %, the end at the same berth
    assert sq.tf == pytest.approx(ip.tf, rel=0.02)
    for res in (ip, sq):
        np.testing.assert_allclose(res.trajectory.X[:, 0], NEAR_START, atol=1e-9)
        assert res.checks.passed and res.warm_start is not None
    np.testing.assert_allclose(ip.trajectory.X[[0, 2], -1], sq.trajectory.X[[0, 2], -1], atol=0.2)


def test_the_solver_option_names_the_field():
    from berth_planner_py.errors import InputError

    with pytest.raises(InputError, match=r"options\.solver"):
        PlannerOptions(solver="snopt").validated()


def test_the_deadline_stops_a_solve():
    m = StopMonitor(deadline=time.perf_counter() - 1.0)
    assert m.step(1.0, lambda: np.zeros(1), lambda: np.zeros(1)) and m.reason == "deadline"


def test_an_iteration_limit_stops_a_solve_after_that_many_iterations():
    m = StopMonitor(max_iter=3)
    steps = [m.step(1.0, lambda: np.zeros(1), lambda: np.zeros(1)) for _ in range(5)]
    assert steps == [False, False, False, True, True] and m.reason == "iterations"


def test_a_cold_solve_stopped_at_the_stage_limit_goes_on_without_the_band():
    """The staged cold solve (docs/nlp.md): a first solve cut at ``cold_stage_iter``
    iterations is followed by the band-free problem and the full one from its solution,
    and the plan says so."""
    pl = Planner("A", options=PlannerOptions(n_segments=8, codegen="off", cold_stage_iter=2))
    res = pl.plan(pl.request(NEAR_START))
    assert res.ok, res.reason
    assert "from the band-free solution" in res.reason and "after 2 iterations" in res.reason
    assert res.trajectory.solver.init.endswith("+band_free") and res.checks.speed_band
    with pytest.raises(Exception, match=r"options\.cold_stage_iter"):
        PlannerOptions(cold_stage_iter=-1).validated()


def test_early_stop_verifies_only_a_settled_feasible_iterate():
    tried = []

    def accept(x):
        tried.append(x.copy())
        return SimpleNamespace(passed=len(tried) >= 2)

    rule = early_stop_rule(accept, lambda x: 100.0 * x[-1], warm=True, tf_max=300, tf_ref=90)
    lbg, ubg = np.zeros(1), np.zeros(1)
    m = StopMonitor(math.inf, rule, lbg, ubg)
    x = np.array([0.5])  # tf = 50 s, below the cap min(0.98 * 300, 1.05 * 90)

    def step(f, g=0.0):
        return m.step(f, lambda: x, lambda: np.array([g]))

    # the objective still falls fast: nothing is verified
    assert not any(step(10.0 - k) for k in range(8)) and not tried
    # settled but the constraints are violated: still nothing
    assert not any(step(2.0, g=0.1) for _ in range(8)) and not tried
    # settled and feasible: verified every EARLY_STOP_SPACING iterations until one passes
    k = next(k for k in range(20) if step(2.0))  # the solve stops at the first True
    assert len(tried) == 2 and m.reason == "settled" and k >= 5
    assert m.verified_for(x).passed and m.verified_for(x + 1.0) is None


def test_an_objective_rising_back_to_feasibility_has_not_settled():
    """In a cold solve settled means flat over the window: an objective that rises (IPOPT
    restoring feasibility lengthens tf) did not fall, but is not verified; once it stays
    within the tolerance for a whole window it is. A warm solve's rise, which its tf cap
    bounds, settles."""
    tried = []

    def accept(x):
        tried.append(x.copy())
        return SimpleNamespace(passed=True)

    rule = early_stop_rule(accept, lambda v: 100 * v[-1], False, 300, math.inf, dual_tol=0)
    m = StopMonitor(math.inf, rule, np.zeros(1), np.zeros(1))
    x = np.array([0.5])

    def step(f):
        return m.step(f, lambda: x, lambda: np.zeros(1))

    window, tol, min_iter = rule.window, rule.tol, rule.min_iter
    assert not any(step(1.0 + 0.01 * k) for k in range(min_iter + window)) and not tried
    flat = 1.0 + 0.01 * (min_iter + window)
    stops = [step(flat * (1 + 0.1 * tol * (k % 2))) for k in range(window + 1)]
    assert stops[-1] and not any(stops[:-1]) and m.reason == "settled" and len(tried) == 1
    warm = early_stop_rule(accept, lambda v: 100 * v[-1], True, 300, 90.0, dual_tol=0)
    m = StopMonitor(math.inf, warm, np.zeros(1), np.zeros(1))
    rising = [step(1.0 + 0.01 * k) for k in range(warm.min_iter + warm.window)]
    assert rising.index(True) == max(warm.window, warm.min_iter) and m.reason == "settled"


def test_a_nearly_stationary_feasible_iterate_is_verified_before_the_objective_settles():
    """The stationarity test (docs/nlp.md, "Early stop"): while the objective still falls,
    an iterate is verified only when its scaled dual infeasibility is at most the
    threshold; 0 turns the test off."""
    tried = []

    def accept(x):
        tried.append(x.copy())
        return SimpleNamespace(passed=True)

    lbg, ubg = np.zeros(1), np.zeros(1)
    x = np.array([0.5])

    def run(dual_tol: float, duals: list[float]) -> tuple[list[bool], StopMonitor]:
        rule = early_stop_rule(
            accept, lambda v: 100 * v[-1], False, 300, math.inf, dual_tol=dual_tol
        )
        m = StopMonitor(math.inf, rule, lbg, ubg)
        stops = [
            m.step(10.0 - k, lambda: x, lambda: np.zeros(1), lambda d=d: d)
            for k, d in enumerate(duals)
        ]
        return stops, m

    stops, m = run(0.2, [50.0, 3.0, 0.7, 0.15])
    assert stops == [False, False, False, True] and m.reason == "stationary" and len(tried) == 1
    tried.clear()
    stops, m = run(0.0, [50.0, 3.0, 0.7, 0.15])
    assert not any(stops) and not tried and m.reason == ""


def test_a_warm_solve_in_verified_mode_stops_at_its_first_feasible_verified_iterate():
    """``warm_stop = "verified"``: from iteration 0 on, every feasible iterate within the
    tf caps is verified, the first that passes ends the solve ("verified"); one longer
    than 1.05 x the previous plan's remaining time is not tried."""
    tried = []

    def accept(x):
        tried.append(float(x[-1]))
        return SimpleNamespace(passed=len(tried) >= 2)

    rule = early_stop_rule(accept, lambda v: 100 * v[-1], True, 300, 90.0, first_verified=True)
    m = StopMonitor(math.inf, rule, np.zeros(1), np.zeros(1))
    iterates = [(0.9, 0.5), (0.99, 0.0), (0.9, 0.0), (0.91, 0.0)]  # (tf / 100 s, g)
    stops = [
        m.step(10.0 - k, lambda v=v: np.array([v]), lambda g=g: np.array([g]))
        for k, (v, g) in enumerate(iterates)
    ]
    # 0: infeasible; 1: tf 99 s > 94.5 s; 2: tried, fails; 3: tried, passes
    assert stops == [False, False, False, True] and tried == [0.9, 0.91]
    assert m.reason == "verified" and m.verified_for(np.array([0.91])).passed


def test_ipopt_statuses_map_to_kinds():
    assert STATUS_KINDS["Solve_Succeeded"] is SolveKind.CONVERGED
    assert STATUS_KINDS["Maximum_WallTime_Exceeded"] is SolveKind.LIMIT
    assert STATUS_KINDS["Infeasible_Problem_Detected"] is SolveKind.INFEASIBLE
    assert "User_Requested_Stop" not in STATUS_KINDS  # renamed by the monitor's reason


def _outcome(kind: SolveKind, status: str) -> SolveOutcome:
    return SolveOutcome(np.zeros(1), status, kind, 10, 0.1)


class _Checks:
    def __init__(self, passed: bool) -> None:
        self.passed = passed

    def failures(self) -> list[str]:
        return [] if self.passed else ["hull leaves the water"]


@pytest.mark.parametrize(
    "kind, passed, status",
    [
        (SolveKind.CONVERGED, True, "optimal"),
        (SolveKind.CONVERGED, False, "infeasible"),
        (SolveKind.ACCEPTABLE, True, "feasible"),
        (SolveKind.ACCEPTABLE, False, "infeasible"),
        (SolveKind.SETTLED, True, "feasible"),
        (SolveKind.LIMIT, True, "feasible"),
        (SolveKind.LIMIT, False, "failed"),
        (SolveKind.INFEASIBLE, True, "infeasible"),
        (SolveKind.INFEASIBLE, False, "infeasible"),
        (SolveKind.ERROR, True, "failed"),
        (SolveKind.ERROR, False, "failed"),
    ],
)
def test_plan_status_table(kind, passed, status):
    got, reason = plan_status(_outcome(kind, "X_Status"), _Checks(passed), "dynamics (0.1)")
    assert got == status
    if not passed and kind is not SolveKind.INFEASIBLE:
        assert "hull leaves the water" in reason and "dynamics (0.1)" in reason


def test_the_stationarity_gradient_is_that_of_the_lagrangian():
    # the early stop's dual infeasibility uses grad_x (f + lam_g' g) from a function of its
    # own; IPOPT's nlp_grad oracle (x, p, lam_f, lam_g) computes the same in output 2
    pl = Planner("A", options=PlannerOptions(n_segments=8, codegen="off"))
    pl.plan(pl.request(NEAR_START))
    backend, tr = pl._backend, pl.transcription
    rng = np.random.default_rng(0)
    x = rng.uniform(-1.0, 1.0, tr.variables.nv)
    p = rng.uniform(-1.0, 1.0, tr.params.size)
    lam = rng.normal(size=tr.constraints.size)
    ours = np.asarray(backend._lagrangian_gradient()(x, p, lam)).ravel()
    ipopt = backend._solver("cold").get_function("nlp_grad")(x, p, 1.0, lam)[2]
    np.testing.assert_allclose(ours, np.asarray(ipopt).ravel(), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("first_verified, tried_g", [(True, [5e-3]), (False, [])])
def test_a_replan_in_verified_mode_tries_iterates_a_settled_one_would_not(first_verified, tried_g):
    """A warm solve stopping at its first verified iterate hands iterates violating the
    constraints by up to 1e-2 (NLP units) to the verification, which decides; the settled
    mode waits for 1e-3, even for a stationary iterate (scaled dual infeasibility 0 here)."""
    tried = []

    def accept(x):
        tried.append(float(x[0]))
        return SimpleNamespace(passed=False)

    rule = early_stop_rule(accept, lambda v: 50.0, True, 300, 90.0, first_verified=first_verified)
    m = StopMonitor(math.inf, rule, np.zeros(1), np.zeros(1))
    for g in (2e-2, 5e-3):  # the iterate's x[0] is its violation here
        m.step(1.0, lambda g=g: np.array([g]), lambda g=g: np.array([g]), lambda: 0.0)
    assert tried == tried_g
