"""Benchmark of the planner on the paper's cases, per set of solver settings
(``problem.SETTINGS``; "baseline" next to "default" in one run): cold (linear guess) and
warm (replans 1 s later from perturbed states) solve times, iterations, time per
iteration, verification time and tf against the first settings'; optionally the 200-case
study's first-attempt times per settings; then solve time against N. Timings belong here,
not in tests (docs/studies.md, "Benchmark")."""

from __future__ import annotations

import os
import platform
import time
from dataclasses import replace

import numpy as np

from ..planner import Planner
from ..problem import SETTINGS, PlannerOptions, settings_options
from ..ships.model import STATE_NAMES
from .cases import PAPER_CASES, case_request
from .study_runner import distribution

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


def _timed_verification(planner: Planner, req, res) -> float:
    """Wall time [s] of one verification (no drifts) of the plan of ``res``, run again."""
    t0 = time.perf_counter()
    planner.verify(req, res.trajectory)
    return time.perf_counter() - t0


def _solve_row(planner: Planner, req, res) -> dict:
    nlp = res.stats.get("nlp_time", res.solve_time)
    row = {
        "status": res.status,
        "time": res.solve_time,
        "iterations": res.iterations,
        "time_per_iteration": nlp / max(res.iterations, 1),
        "tf": res.tf,
        "stop": res.stats.get("return_status"),
    }
    if res.trajectory is not None:
        row["verification_time"] = _timed_verification(planner, req, res)
    return row


def _case_row(planner: Planner, exact: Planner | None, c: int, rng, draws: int, log) -> dict:
    """Case ``c``: a cold plan, ``draws`` warm replans 1 s later from perturbed states,
    and (with ``exact``) a cold plan with the exact Hessian."""
    req = case_request(planner, c)
    res = planner.plan(req)
    row = {"case": c, "cold": _solve_row(planner, req, res), "warm": []}
    if res.ok:
        p = res.trajectory
        for _ in range(draws):
            s = np.array([np.interp(1.0, p.t, p.state(n)) for n in STATE_NAMES])
            s += rng.normal(size=6) * PERTURB
            a = [np.interp(1.0, p.t, p.actuator(n)) for n in planner.limits.names]
            req2 = planner.request(
                s, req.wind_speed, req.wind_direction, stamp=1.0, start_actuators=a
            )
            r2 = planner.plan(req2, warm_start=res.warm_start)
            row["warm"].append(_solve_row(planner, req2, r2))
    if exact is not None:
        rx = exact.plan(case_request(exact, c))
        row["cold_exact_hessian"] = {
            "status": rx.status,
            "time": rx.solve_time,
            "iterations": rx.iterations,
            "tf": rx.tf,
        }
    w = [f"{r['time']:.3f} s ({r['iterations']} it)" for r in row["warm"]]
    log(
        f"case {c}: cold {res.status} {res.solve_time:.2f} s ({res.iterations} it), "
        f"warm {', '.join(w)}"
    )
    return row


def _settings_summary(rows: list[dict], ref_rows: list[dict] | None) -> dict:
    """Statistics of one settings' case rows; tf against ``ref_rows`` (the first
    settings') on the cases both planned."""
    cold = [r["cold"] for r in rows]
    warm = [w for r in rows for w in r["warm"]]

    def block(runs: list[dict]) -> dict:
        ok = [_ok(r) for r in runs]
        return stats([r["time"] for r in runs], ok) | {
            "iterations": distribution(r["iterations"] for r in runs),
            "time_per_iteration": distribution(r["time_per_iteration"] for r in runs),
            "verification_time": distribution(r.get("verification_time") for r in runs),
        }

    out = {"cold": block(cold), "warm": block(warm)}
    if ref_rows is not None:
        ref = {r["case"]: r["cold"] for r in ref_rows}
        diff = {
            r["case"]: 100.0 * (r["cold"]["tf"] / ref[r["case"]]["tf"] - 1.0)
            for r in rows
            if r["cold"]["tf"] is not None and ref.get(r["case"], {}).get("tf") is not None
        }
        out["cold_tf_vs_first_percent"] = diff
        out["cold_tf_vs_first_max_abs_percent"] = max(map(abs, diff.values()), default=None)
    return out


def _study(ship: str, settings: str, n: int, seed: int, log) -> dict:
    """The feasibility study (``n`` cases from ``seed``, 3 retries, one worker so that a
    plan has the machine as it would online): shares and the first-attempt times."""
    from .feasibility import StudyConfig
    from .study_runner import run_study

    rep = run_study(n, 3, seed, 1, cfg=StudyConfig(ship=ship, settings=settings), progress=False)
    shares = rep["feasible_share_after_attempt"]
    log(
        f"{settings}: study of {n} (seed {seed}): {shares[0]:.1f} % first attempt, "
        f"{shares[-1]:.1f} % after retries; first-attempt p95 "
        f"{rep['timing']['first_attempt']['p95']:.2f} s"
    )
    return {
        "n": n,
        "seed": seed,
        "feasible_share_after_attempt": shares,
        "first_attempt": rep["timing"]["first_attempt"],
        "all_attempts": rep["timing"]["all_attempts"],
        "wall_time": rep["wall_time"],
        "quality": rep["quality"],
        "feasible_cases": [c["id"] for c in rep["cases"] if c["outcome"] == "feasible"],
    }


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


def _scaling(ship, scaling, scaling_case, hessian, log, base: PlannerOptions) -> list[dict]:
    """Solve time of one case against N with the settings ``base`` (a longer budget: the
    point is how the time grows, not the online bound)."""
    scale = []
    for n in scaling:
        opts = replace(base, n_segments=n, max_solve_time=600.0, hessian=hessian).validated()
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
    scaling=(25, 50, 100, 200),
    scaling_case: int = 6,
    seed: int = 0,
    settings=("baseline", "default"),
    warm_draws: int = 3,
    study_n: int = 0,
    study_seed: int = 2026,
    baseline_cases=tuple(PAPER_CASES),
    baseline_cap: float = 120.0,
    hessian: str = "limited-memory",
    exact_reference: bool = True,
    log=print,
) -> dict:
    """Per settings (``problem.SETTINGS``, the first one the reference of tf): cold and
    ``warm_draws`` warm solves on every case, and with ``study_n`` > 0 the feasibility
    study's first attempts. With the last settings: cold solves with IPOPT's exact Hessian
    (``exact_reference``), the SLSQP and winding-number baselines (same NLP, each plan call
    capped at ``baseline_cap`` s) on ``baseline_cases``, then solve time against N."""
    per: dict[str, dict] = {}
    ref_rows = None
    rows: list[dict] = []
    build = 0.0
    for name in settings:
        opts = settings_options(name, hessian=hessian)
        planner = Planner(ship, options=opts)
        exact = None
        if exact_reference and hessian != "exact" and name == settings[-1]:
            exact = Planner(ship, options=replace(opts, hessian="exact"))
            exact.prepare()  # its build (or cache load) is not a solve time
        t0 = time.perf_counter()
        planner.prepare()
        build = time.perf_counter() - t0
        rng = np.random.default_rng(seed)  # the same perturbations for every settings
        log(f"settings {name}: {SETTINGS[name] or 'PlannerOptions defaults'}")
        rows = [_case_row(planner, exact, c, rng, warm_draws, log) for c in cases]
        per[name] = {"summary": _settings_summary(rows, ref_rows), "cases": rows}
        if exact is not None:
            runs = [r["cold_exact_hessian"] for r in rows]
            per[name]["summary"]["cold_exact_hessian"] = stats(
                [r["time"] for r in runs], [_ok(r) for r in runs]
            )
        if study_n > 0:
            per[name]["study"] = _study(ship, name, study_n, study_seed, log)
        ref_rows = ref_rows or rows
    last = settings[-1]
    baselines, ratios = {}, {}
    if baseline_cases:
        baselines, ratios = _baselines(ship, rows, baseline_cases, baseline_cap, hessian, log)
    scale = _scaling(ship, scaling, scaling_case, hessian, log, settings_options(last))
    summary = per[last]["summary"]
    return {
        "machine": machine(),
        "ship": ship,
        "build_time": build,
        "hessian": hessian,
        "settings": {name: settings_options(name).to_dict() for name in settings},
        "per_settings": per,
        "planner": {k: summary[k] for k in ("cold", "warm", "cold_exact_hessian") if k in summary},
        "baselines": baselines,
        "ratios": ratios,
        "cases": per[last]["cases"],
        "scaling": scale,
        "paper": {"solve_time_range": [69.0, 274.0]},
        "notes": "planner, cases, baselines and scaling are of the last settings; "
        "verification_time is one verification (no drifts) of the returned plan, run "
        "again; SLSQP and winding-number plan calls are capped at time_cap (a capped run "
        "counts as a failure unless its iterate passes verification); the "
        "winding-number baseline is the paper's inside test at every knot as "
        "an inequality (as an equality IPOPT refuses it: more equalities "
        "than free variables)",
    }
