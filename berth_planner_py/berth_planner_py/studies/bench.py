"""Benchmark of the planner on the paper's cases: cold (linear guess) and warm (replan 1 s
later from a perturbed state) solve times on the same NLP, and solve time against N.
Timings belong here, not in tests."""

from __future__ import annotations

import os
import platform
import time

import numpy as np

from ..planner import Planner
from ..problem import PlannerOptions
from ..ships.model import STATE_NAMES
from .cases import PAPER_CASES, case_request

#: Perturbation of the replan start (1 sigma): x, u, y, v, psi, r.
PERTURB = np.array([0.05, 0.005, 0.05, 0.002, 0.01, 0.0005])


def stats(times: list[float], ok: list[bool]) -> dict:
    t = np.array(times) if times else np.array([np.nan])
    return {
        "n": len(times),
        "success": float(np.mean(ok)) if ok else 0.0,
        "median": float(np.median(t)),
        "p95": float(np.percentile(t, 95)),
        "max": float(np.max(t)),
    }


def machine() -> dict:
    import casadi

    return {
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "processor": platform.processor() or platform.machine(),
        "casadi": casadi.__version__,
    }


def _ok(row: dict) -> bool:
    return row["status"] in ("optimal", "feasible")


def _case_row(planner: Planner, exact: Planner | None, c: int, rng, log) -> dict:
    """Case ``c``: a cold plan, a warm replan 1 s later from a perturbed state, and (with
    ``exact``) a cold plan with the exact Hessian."""
    req = case_request(planner, c)
    res = planner.plan(req)
    row = {
        "case": c,
        "cold": {"status": res.status, "time": res.solve_time, "iterations": res.iterations},
    }
    if res.ok:
        p = res.trajectory
        s = np.array([np.interp(1.0, p.t, p.state(n)) for n in STATE_NAMES])
        s += rng.normal(size=6) * PERTURB
        a = [np.interp(1.0, p.t, p.actuator(n)) for n in planner.limits.names]
        req2 = planner.request(s, req.wind_speed, req.wind_direction, stamp=1.0, start_actuators=a)
        r2 = planner.plan(req2, warm_start=res.warm_start)
        row["warm"] = {"status": r2.status, "time": r2.solve_time, "iterations": r2.iterations}
    if exact is not None:
        rx = exact.plan(case_request(exact, c))
        row["cold_exact_hessian"] = {
            "status": rx.status,
            "time": rx.solve_time,
            "iterations": rx.iterations,
            "tf": rx.tf,
        }
    row["cold"]["tf"] = res.tf
    w = row.get("warm")
    warm = f", warm {w['status']} {w['time']:.2f} s ({w['iterations']} it)" if w else ""
    log(f"case {c}: cold {res.status} {res.solve_time:.2f} s ({res.iterations} it){warm}")
    return row


def _baselines(ship, rows, baseline_cases, baseline_cap, hessian, log) -> tuple[dict, dict]:
    """SLSQP on the same NLP, and the paper's literal collision test (winding number at
    the knots) in the same transcription, solver and verification (docs/nlp.md, "Ship
    domain and collision avoidance"); each plan call bounded by ``baseline_cap`` [s]."""
    cold = {r["case"]: r["cold"] for r in rows}
    p_t = [cold[c]["time"] for c in baseline_cases]
    p_ok = [_ok(cold[c]) for c in baseline_cases]
    slsqp = Planner(ship, options=PlannerOptions(solver="slsqp", max_solve_time=baseline_cap))
    winding = PlannerOptions(
        collision_formulation="winding", max_solve_time=baseline_cap, hessian=hessian
    )
    wp = Planner(ship, options=winding)
    wp.prepare()
    baselines, ratios = {}, {}
    for name, bp in (("slsqp", slsqp), ("winding", wp)):
        b_t, b_ok = [], []
        for c in baseline_cases:
            res = bp.plan(case_request(bp, c))
            b_t.append(res.solve_time)
            b_ok.append(res.ok)
            log(
                f"case {c}: {name} baseline {res.status} {res.solve_time:.1f} s "
                f"({res.iterations} it): {res.reason[:120]}"
            )
        baselines[name] = stats(b_t, b_ok) | {
            "cases": list(baseline_cases),
            "time_cap": baseline_cap,
        }
        ratios[f"{name}_cold_median_over_planner_cold_median"] = float(
            np.median(b_t) / np.median(p_t)
        )
        # a failed baseline solve ran until its cap (or gave up): its time is a lower
        # bound of what success would have cost, so the ratio is one too
        ratios[f"{name}_ratio_is_lower_bound"] = not all(b_ok)
        ratios[f"planner_success_over_{name}_success"] = (
            float(np.mean(p_ok) / np.mean(b_ok)) if any(b_ok) else None
        )
    return baselines, ratios


def _scaling(ship, scaling, scaling_case, hessian, log) -> list[dict]:
    """Solve time of one case against N (a longer budget: the point is how the time grows,
    not the online bound)."""
    scale = []
    for n in scaling:
        opts = PlannerOptions(n_segments=n, max_solve_time=600.0, hessian=hessian)
        pl = Planner(ship, options=opts)
        t_build = pl.prepare()
        res = pl.plan(case_request(pl, scaling_case))
        nlp = res.stats.get("nlp_time", res.solve_time)
        per_it = nlp / max(res.iterations, 1)
        scale.append(
            {
                "n_segments": n,
                "median": res.solve_time,
                "status": res.status,
                "iterations": res.iterations,
                "nlp_time": nlp,
                "time_per_iteration": per_it,
                "tf": res.tf,
                "build_time": t_build,
            }
        )
        log(
            f"N={n}: {res.status} {res.solve_time:.2f} s ({res.iterations} it, "
            f"{1e3 * per_it:.1f} ms/it, tf {res.tf:.1f} s; build {t_build:.0f} s)"
        )
    return scale


def run_bench(
    ship: str = "A",
    cases=tuple(PAPER_CASES),
    scaling=(25, 50),
    scaling_case: int = 6,
    seed: int = 0,
    baseline_cases=tuple(PAPER_CASES),
    baseline_cap: float = 120.0,
    hessian: str = "limited-memory",
    exact_reference: bool = True,
    log=print,
) -> dict:
    """Cold and warm solves on every case (and, with ``exact_reference``, cold solves with
    IPOPT's exact Hessian for comparison), the SLSQP and winding-number baselines (same
    NLP, each plan call capped at ``baseline_cap`` s) on ``baseline_cases``, then solve
    time against N."""
    rng = np.random.default_rng(seed)
    planner = Planner(ship, options=PlannerOptions(hessian=hessian))
    exact = None
    if exact_reference and hessian != "exact":
        exact = Planner(ship, options=PlannerOptions(hessian="exact"))
    t0 = time.perf_counter()
    planner.prepare()
    build = time.perf_counter() - t0
    if exact is not None:
        exact.prepare()  # its build (or cache load) is not a solve time
    rows = [_case_row(planner, exact, c, rng, log) for c in cases]
    baselines, ratios = {}, {}
    if baseline_cases:
        baselines, ratios = _baselines(ship, rows, baseline_cases, baseline_cap, hessian, log)
    scale = _scaling(ship, scaling, scaling_case, hessian, log)

    def of(key: str) -> dict:
        runs = [r[key] for r in rows if key in r]
        return stats([r["time"] for r in runs], [_ok(r) for r in runs])

    planner_stats = {"cold": of("cold"), "warm": of("warm")}
    if exact is not None:
        planner_stats["cold_exact_hessian"] = of("cold_exact_hessian")
    return {
        "machine": machine(),
        "ship": ship,
        "build_time": build,
        "hessian": hessian,
        "planner": planner_stats,
        "baselines": baselines,
        "ratios": ratios,
        "cases": rows,
        "scaling": scale,
        "paper": {"solve_time_range": [69.0, 274.0]},
        "notes": "SLSQP and winding-number plan calls are capped at time_cap (a capped run "
        "counts as a failure unless its iterate passes verification); the "
        "winding-number baseline is the paper's inside test at every knot as "
        "an inequality (as an equality IPOPT refuses it: more equalities "
        "than free variables)",
    }
