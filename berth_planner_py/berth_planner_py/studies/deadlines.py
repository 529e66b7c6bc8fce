"""Benchmark of the solve-time bound: how long a plan call takes, from the caller's side,
when its budget is short (docs/studies.md, "Deadlines"). Cold plans and warm replans on
the paper's cases, each with ``Planner.plan(..., time_budget=b)`` for several budgets b;
the overshoot is the call's wall time minus b. Timings belong here, not in tests."""

from __future__ import annotations

import time

import numpy as np

from ..planner import Planner
from ..problem import PlannerOptions
from ..ships.model import STATE_NAMES
from .bench import machine
from .cases import PAPER_CASES, case_request

#: Budgets [s]: the node's shortest useful replan bound up to its default replan bound.
BUDGETS = (0.1, 0.3, 2.0, 15.0)


def _timed(planner: Planner, req, budget: float, warm=None) -> dict:
    t0 = time.perf_counter()
    res = planner.plan(req, warm_start=warm, time_budget=budget)
    wall = time.perf_counter() - t0
    return {"status": res.status, "wall": wall, "overshoot": wall - budget, "res": res}


def _replan_request(planner: Planner, req, plan):
    """The request 1 s along ``plan`` (its state and actuators there)."""
    s = [float(np.interp(1.0, plan.t, plan.state(n))) for n in STATE_NAMES]
    a = [float(np.interp(1.0, plan.t, plan.actuator(n))) for n in planner.limits.names]
    return planner.request(s, req.wind_speed, req.wind_direction, stamp=1.0, start_actuators=a)


def _summary(rows: list[dict], budget: float) -> dict:
    walls = np.array([r["wall"] for r in rows])
    over = walls - budget
    return {
        "budget": budget,
        "n": len(rows),
        "wall_median": float(np.median(walls)),
        "wall_max": float(np.max(walls)),
        "overshoot_max": float(np.max(over)),
        "overshoot_max_fraction": float(np.max(over) / budget),
        "within_10_percent": float(np.mean(over <= 0.1 * budget)),
        "statuses": sorted({r["status"] for r in rows}),
    }


def run_deadlines(ship: str = "A", budgets=BUDGETS, cases=tuple(PAPER_CASES), log=print) -> dict:
    """Cold plans and warm replans (1 s along a full-budget plan, warm-started from it) of
    every case under each budget [s]; per budget and kind the wall times and overshoots."""
    planner = Planner(ship, options=PlannerOptions())
    planner.prepare()
    full = {c: planner.plan(case_request(planner, c)) for c in cases}  # warm-start sources
    out: dict = {
        "machine": machine(),
        "ship": ship,
        "budgets": list(budgets),
        "cold": [],
        "warm": [],
    }
    for b in budgets:
        cold, warm = [], []
        for c in cases:
            req = case_request(planner, c)
            cold.append(_timed(planner, req, b))
            if full[c].ok:
                req2 = _replan_request(planner, req, full[c].trajectory)
                warm.append(_timed(planner, req2, b, full[c].warm_start))
            log(
                f"budget {b:g} s, case {c}: cold {cold[-1]['wall']:.3f} s ({cold[-1]['status']})"
                + (f", warm {warm[-1]['wall']:.3f} s ({warm[-1]['status']})" if full[c].ok else "")
            )
        out["cold"].append(_summary(cold, b))
        if warm:
            out["warm"].append(_summary(warm, b))
    return out
