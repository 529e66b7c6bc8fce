"""Receding-horizon closed loop without ROS: the planner replans periodically from the
simulated ship's state (wind frozen at each request) while the simulated ship follows the
latest plan through its physical (lagged, rate-limited) actuators. The ROS demo runs the
same loop across processes; this one is for studies, tests and a quick look.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import shapely

from .actuators import plan_command
from .domain import domain_vertices
from .frames import wrap_angle
from .planner import Planner
from .problem import DOCKING_ACCEPTANCE, PlannerOptions
from .ships.model import IPSI, IU, IV, IX, IY, STATE_NAMES, build_model
from .simulate import limits, simulate
from .studies.cases import case_request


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


def follow_plan(plan: dict, names, lag, t_abs: np.ndarray) -> np.ndarray:
    """Actuator commands (len(t_abs), n_act) that make a ship follow a Plan dict at absolute
    times ``t_abs`` [s, same clock as the plan's ``stamp``]; held after the plan ends."""
    tk = np.asarray(plan["t"]) + plan["stamp"]
    A = np.stack([np.asarray(plan["actuators"][n]) for n in names], axis=1)
    return plan_command(tk, A, lag, t_abs)


def active_plan_index(stamps, t_abs) -> np.ndarray:
    """For each time in ``t_abs``, the index of the plan a ship follows then: the latest
    stamp (ascending ``stamps``) not after it, the first plan before all of them."""
    return np.maximum(np.searchsorted(np.asarray(stamps, float), t_abs, side="right") - 1, 0)


def follow_plans(plans: list[dict], names, lag, t_abs: np.ndarray) -> np.ndarray:
    """Commands of a ship that switches to each plan (ascending ``stamp``) at its stamp."""
    t_abs = np.atleast_1d(np.asarray(t_abs, float))
    idx = active_plan_index([p["stamp"] for p in plans], t_abs)
    C = np.empty((t_abs.size, len(names)))
    for i in np.unique(idx):
        C[idx == i] = follow_plan(plans[i], names, lag, t_abs[idx == i])
    return C


def schedule(plans: list[dict], plan: dict) -> list[dict]:
    """The plans a ship will follow after receiving ``plan``: those that start before it
    (each followed until the next one starts), then ``plan``; the ones it supersedes (that
    start at or after its stamp) are dropped. Stamps ascend."""
    return [p for p in plans if p["stamp"] < plan["stamp"]] + [plan]


def predict(
    model, lim, x0, t0: float, lead: float, plans: list[dict], hold, wind, dt: float = 0.1
) -> tuple[np.ndarray, np.ndarray]:
    """State and actuator positions ``lead`` seconds after ``t0`` [s, the plans' clock] of
    a ship at ``x0`` that follows ``plans`` (ascending stamps; each from its stamp on, as
    the mock ship does), or holds the commands ``hold`` when there is none. A planner
    requests its plan for that future instant, so the solve time is not lost (the ship
    keeps following its current plan meanwhile)."""
    n = max(1, round(lead / dt))
    t = t0 + dt * np.arange(n)
    if plans:
        C = follow_plans(plans, lim.names, lim.lag, t)
        p = plans[int(active_plan_index([q["stamp"] for q in plans], [t0])[0])]
        tk = np.asarray(p["t"]) + p["stamp"]
        a0 = np.array([np.interp(t0, tk, p["actuators"][nm]) for nm in lim.names])
    else:
        C = np.tile(np.asarray(hold, float), (n, 1))
        a0 = np.asarray(hold, float)
    sim = simulate(model, np.asarray(x0, float), a0, C, lead / n, wind)
    return sim.states[-1], sim.actuators[-1]


def run_closed_loop(
    ship: str = "A",
    case: int = 6,
    replan_period: float = 10.0,
    max_time: float = 600.0,
    dt: float = 0.05,
    mismatch: dict | None = None,
    options: PlannerOptions | None = None,
    log=print,
) -> LoopResult:
    """Berth from a paper case; the simulated ship may differ from the planner's model
    (``mismatch`` scales its coefficients). Stops when berthed or at ``max_time`` [s]."""
    wall0 = time.perf_counter()
    planner = Planner(ship, options=options)
    truth = build_model(ship, planner.options.saturation_profile, mismatch)
    lim = limits(truth)
    tol = DOCKING_ACCEPTANCE
    req0 = case_request(planner, case)
    x = np.array(req0.start)
    a = planner._start_actuators(req0)
    t_sim = 0.0
    T, S = [0.0], [x.copy()]
    plans, solve_times = [], []
    plan = None
    berthed = False
    err = {}
    while t_sim < max_time:
        req = planner.request(
            x, req0.wind_speed, req0.wind_direction, stamp=t_sim, start_actuators=a
        )
        remaining = (plan["stamp"] + plan["tf"] - t_sim) if plan else math.inf
        # replan while the horizon is long, and again whenever a plan ran out unberthed
        if remaining > planner.options.tf_min + 1.0 or remaining <= 0.0:
            res = planner.plan(req)
            solve_times.append(res.solve_time)
            log(
                f"t={t_sim:6.1f} s replan {len(solve_times)}: {res.status} "
                f"tf={res.tf or 0:.1f} s solve={res.solve_time:.2f} s "
                f"({res.stats.get('init', '-')})"
            )
            if res.ok:
                plan = res.plan
                plans.append(plan)
        if plan is None:
            log("no valid plan: stopping")
            break
        n = max(1, round(replan_period / dt))
        C = follow_plan(plan, lim.names, lim.lag, t_sim + dt * np.arange(n))
        sim = simulate(truth, x, a, C, dt, (req0.wind_speed, req0.wind_direction))
        g = req0.goal
        Xs = sim.states
        pos = np.hypot(Xs[:, IX] - g.x, Xs[:, IY] - g.y)
        head = np.abs(wrap_angle(Xs[:, IPSI] - g.psi))
        spd = np.hypot(Xs[:, IU], Xs[:, IV])
        ok = (pos <= tol.position) & (head <= tol.heading) & (spd <= tol.speed)
        j = int(np.argmax(ok)) if ok[1:].any() else len(Xs) - 1
        j = max(j, 1)
        x, a = Xs[j].copy(), sim.actuators[j].copy()
        T.extend((t_sim + sim.t[1 : j + 1]).tolist())
        S.extend(Xs[1 : j + 1])
        t_sim += j * dt
        err = {"position": float(pos[j]), "heading": float(head[j]), "speed": float(spd[j])}
        if ok[j]:
            berthed = True
            log(f"t={t_sim:6.1f} s berthed: {err}")
            break
    S = np.array(S)
    T = np.array(T)
    dom = planner.dom
    step = max(1, round(0.5 / dt))
    G = S[::step]
    polys = [
        shapely.Polygon(p)
        for p in domain_vertices(dom, G[:, IX], G[:, IY], G[:, IPSI], G[:, IU], G[:, IV])
    ]
    water = planner.port.water
    clear = shapely.distance(water.boundary, polys) * np.where(
        shapely.contains(water, polys), 1.0, -1.0
    )
    st = np.array(solve_times) if solve_times else np.array([np.nan])
    summary = {
        "berthed": berthed,
        "case": case,
        "ship": ship,
        "final_error": err,
        "tolerance": {"position": tol.position, "heading": tol.heading, "speed": tol.speed},
        "replans": len(solve_times),
        "solve_time": {
            "median": float(np.median(st)),
            "p95": float(np.percentile(st, 95)),
            "max": float(np.max(st)),
        },
        "min_clearance": float(np.min(clear)),
        "wall_time": time.perf_counter() - wall0,
        "sim_time": float(t_sim),
        "model_mismatch": mismatch or {},
    }
    return LoopResult(T, S, plans, summary, planner.port, dom)


def trajectory_doc(res: LoopResult, ship: str) -> dict:
    """The executed trajectory as named columns (like a simulation file)."""
    return {
        "ship": ship,
        "t": res.t.tolist(),
        "states": {n: res.states[:, i].tolist() for i, n in enumerate(STATE_NAMES)},
    }
