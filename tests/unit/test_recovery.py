"""Recomputations of a failed plan (recovery.py): each plans the same request with the
planner's variant it names; the closed loop tries them while its first plan fails."""

from __future__ import annotations

import pytest

from berth_planner_py import closed_loop, recovery
from berth_planner_py.errors import InputError
from berth_planner_py.planner import Planner
from berth_planner_py.problem import PlannerOptions
from berth_planner_py.trajectory import PlanResult


def test_the_exact_hessian_recomputation_plans_with_it_in_a_longer_bound(monkeypatch):
    seen = []

    def plan(self, req, *args, **kw):
        seen.append(self.options)
        return PlanResult("feasible", "planned")

    monkeypatch.setattr(Planner, "plan", plan)
    pl = Planner("B", options=PlannerOptions(max_solve_time=20.0))
    assert recovery.recompute(pl, "request", "exact_hessian").status == "feasible"
    (opts,) = seen
    assert opts.hessian == "exact"
    assert opts.max_solve_time == recovery.EXACT_HESSIAN_TIME * 20.0
    assert pl.options.hessian != "exact" and pl.options.max_solve_time == 20.0
    # the variant is built once and kept
    assert pl.variant(hessian="exact") is pl.variant(hessian="exact")


def test_a_homotopy_plans_the_full_problem_from_the_relaxed_plan(monkeypatch):
    calls = []
    relaxed_plan = object()

    def plan(self, req, warm_start=None, *args, **kw):
        calls.append((self.options.speed_band.enabled, warm_start))
        if not self.options.speed_band.enabled:
            return PlanResult("feasible", "relaxed", trajectory=relaxed_plan)
        return PlanResult("feasible", "full")

    monkeypatch.setattr(Planner, "plan", plan)
    monkeypatch.setattr(
        recovery.WarmStart, "from_trajectory", staticmethod(lambda traj, names: ("warm", traj))
    )
    res = recovery.recompute(Planner("A"), "request", "relaxed_then_full")
    assert res.reason == "full"
    assert calls == [(False, None), (True, ("warm", relaxed_plan))]


def test_unknown_or_repeated_recomputations_are_refused_by_name():
    with pytest.raises(InputError, match=r"^recomputation: 'guess_harder'"):
        recovery.recompute(Planner("A"), "request", "guess_harder")
    with pytest.raises(InputError, match=r"^recomputations: .*unknown: bogus"):
        recovery.check_recomputations(["other_n", "bogus"])
    with pytest.raises(InputError, match=r"^strategies: expected distinct"):
        recovery.check_recomputations(["other_n", "other_n"], "strategies")
    assert recovery.check_recomputations(["other_n"]) == ("other_n",)


def _first_cold_plan_fails(monkeypatch) -> list[str]:
    """Planner.plan fails its first call; closed_loop.recompute records the names it is
    asked for, fails relaxed_then_full and plans the others as the cold plan would."""
    real = Planner.plan
    calls = {"n": 0}

    def plan(self, req, *args, **kw):
        calls["n"] += 1
        if calls["n"] == 1:
            return PlanResult("failed", "forced: the first cold plan fails")
        return real(self, req, *args, **kw)

    tried: list[str] = []

    def recompute(planner, req, name):
        tried.append(name)
        if name == "relaxed_then_full":
            return PlanResult("failed", "forced")
        return planner.plan(req)

    monkeypatch.setattr(Planner, "plan", plan)
    monkeypatch.setattr(closed_loop, "recompute", recompute)
    return tried


def test_a_failed_first_plan_is_recomputed_and_the_ship_gets_under_way(monkeypatch):
    tried = _first_cold_plan_fails(monkeypatch)
    res = closed_loop.run_closed_loop("A", case=6, max_time=12.0, log=lambda *_: None)
    assert tried == ["relaxed_then_full", "stretched_corridor"]
    assert res.summary["first_plan_recomputation"] == "stretched_corridor"
    assert res.plans and res.summary["outcome"] != "no valid plan"


def test_without_recomputations_a_failed_first_plan_ends_the_run(monkeypatch):
    tried = _first_cold_plan_fails(monkeypatch)
    res = closed_loop.run_closed_loop(
        "A", case=6, max_time=12.0, recomputations=(), log=lambda *_: None
    )
    assert tried == [] and not res.plans
    assert res.summary["outcome"] == "no valid plan"
    assert res.summary["first_plan_recomputation"] is None
