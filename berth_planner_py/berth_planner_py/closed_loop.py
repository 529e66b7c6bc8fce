"""Receding-horizon closed loop without ROS: the planner replans periodically from the
simulated ship's state (wind frozen at each request) while the simulated ship follows the
latest plan through its physical (lagged, rate-limited) actuators, with the plan-tracking
feedback of ``tracking.py`` (the default) or the plan's commands in open loop, and takes
the safe state (``following.safe_command``) when a plan ends before the next one and the
tracker cannot hold it at the plan's end. The ROS demo runs the
same loop across processes; this one is for studies, tests and a quick look.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .acceptance import (
    docking_acceptance,
    domain_polygons,
    min_clearance,
    terminal_error,
    within,
)
from .following import follow_then_stop, safe_command
from .planner import Planner
from .problem import PlannerOptions
from .ships.model import STATE_NAMES, build_model
from .simulate import limits
from .studies.harbour_cases import scenario
from .tracking import PlanTracker, track
from .trajectory import Trajectory

#: Period [s] at which the tracking law's commands are recomputed from the state.
TRACK_PERIOD = 0.1


@dataclass
class LoopResult:
    """Executed trajectory, the plans followed, the loop's summary (``summary`` has the
    demo's keys), and the port and ship domain the planner used."""

    t: np.ndarray
    states: np.ndarray
    plans: list = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    port: object = None
    dom: object = None


def run_closed_loop(
    ship: str = "A",
    case: int = 6,
    replan_period: float = 10.0,
    max_time: float = 600.0,
    dt: float = 0.05,
    mismatch: dict | None = None,
    options: PlannerOptions | None = None,
    log=print,
    harbour: str | None = None,
    tracking: bool = True,
) -> LoopResult:
    """Berth from a paper case, or from the scenario of a built-in ``harbour``
    (docs/harbours.md); the simulated ship may differ from the planner's model
    (``mismatch`` scales its coefficients). ``tracking``: the ship tracks its plan with
    feedback (``tracking.PlanTracker``, commands every TRACK_PERIOD) instead of applying
    the plan's commands open loop. Stops when berthed or at ``max_time`` [s]."""
    wall0 = time.perf_counter()
    port, start, wind0 = scenario(case, harbour)
    planner = Planner(ship, port=port, options=options)
    req0 = planner.request(start, *wind0)
    truth = build_model(ship, planner.options.saturation_profile, mismatch)
    lim = limits(truth)
    tol = docking_acceptance(planner.model.params.froude_ratio)
    goal, wind = req0.goal, (req0.wind_speed, req0.wind_direction)
    x = np.array(req0.start)
    a = planner.start_actuators(req0)
    t_sim = 0.0
    T, S = [0.0], [x.copy()]
    plans: list[Trajectory] = []
    solve_times = []
    plan = warm = law = None
    tracker = PlanTracker(planner.model, planner.limits) if tracking else None
    berthed = False
    err = {}
    while t_sim < max_time:
        req = planner.request(x, *wind, stamp=t_sim, start_actuators=a)
        remaining = (plan.end - t_sim) if plan else math.inf
        # replan while the horizon is long, and again whenever a plan ran out unberthed
        if remaining > planner.options.tf_min + 1.0 or remaining <= 0.0:
            res = planner.plan(req, warm_start=warm, tracked=tracking)
            solve_times.append(res.solve_time)
            log(
                f"t={t_sim:6.1f} s replan {len(solve_times)}: {res.status} "
                f"tf={res.tf or 0:.1f} s solve={res.solve_time:.2f} s "
                f"({res.stats.get('init', '-')})"
            )
            if res.ok:
                plan, warm = res.trajectory, res.warm_start
                plans.append(plan)
                law = tracker.law(plan) if tracker is not None else None
        if plan is None:
            log("no valid plan: stopping")
            break
        n = max(1, round(min(replan_period, max_time - t_sim) / dt))
        if law is None:
            sim = follow_then_stop(truth, lim, x, a, plan, t_sim, n, dt, wind)
        else:
            every = max(1, round(TRACK_PERIOD / dt))

            def fallback(xs, ended=plan):
                return safe_command(truth, lim, xs, wind, ended)

            sim = track(truth, lim, law, x, a, t_sim, n, dt, wind, every, fallback)
        errors = terminal_error(sim.states, goal)
        ok = within(errors, tol)
        j = int(np.argmax(ok)) if ok[1:].any() else len(sim.states) - 1
        j = max(j, 1)
        x, a = sim.states[j].copy(), sim.actuators[j].copy()
        T.extend((t_sim + sim.t[1 : j + 1]).tolist())
        S.extend(sim.states[1 : j + 1])
        t_sim += j * dt
        err = {k: float(v[j]) for k, v in errors.items()}
        if ok[j]:
            berthed = True
            log(f"t={t_sim:6.1f} s berthed: {err}")
            break
    S = np.array(S)
    T = np.array(T)
    dom = planner.dom
    step = max(1, round(0.5 / dt))
    clear = min_clearance(planner.port, domain_polygons(dom, S[::step]))
    st = np.array(solve_times) if solve_times else np.array([np.nan])
    summary = {
        "berthed": berthed,
        "case": case if harbour is None else None,
        "harbour": harbour,
        "ship": ship,
        "final_error": err,
        "tolerance": {
            "position": tol.position,
            "heading": tol.heading,
            "speed": tol.speed,
            "yaw_rate": tol.yaw_rate,
        },
        "replans": len(solve_times),
        "solve_time": {
            "median": float(np.median(st)),
            "p95": float(np.percentile(st, 95)),
            "max": float(np.max(st)),
        },
        "min_clearance": clear,
        "wall_time": time.perf_counter() - wall0,
        "sim_time": float(t_sim),
        "model_mismatch": mismatch or {},
        "tracking": tracking,
    }
    return LoopResult(T, S, plans, summary, planner.port, dom)


def trajectory_doc(res: LoopResult, ship: str) -> dict:
    """The executed trajectory as named columns (like a simulation file)."""
    return {
        "ship": ship,
        "t": res.t.tolist(),
        "states": {n: res.states[:, i].tolist() for i, n in enumerate(STATE_NAMES)},
    }
