"""Receding-horizon closed loop without ROS (docs/disturbances.md, "The ROS-free closed
loop"): the planner replans periodically from the measured state with the wind it
estimates (``disturbances.WindEstimator``, frozen at each request) while the simulated
ship (``plant.Plant``: gusts, current, model errors, sensing, actuator faults) follows the
latest plan through its physical actuators, with the plan-tracking feedback of
``tracking.py`` (the default) or the plan's commands in open loop, and takes the safe
state (``following.safe_command``) when a plan ends before the next one and the tracker
cannot hold it at the plan's end. The ROS demo runs the same loop across processes; this
one is for studies, tests and a quick look. Replans are taken as instantaneous: the
loop's clock does not wait for the solver.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .acceptance import (
    docking_acceptance,
    domain_polygons,
    hull_polygons,
    min_clearance,
    terminal_error,
    within,
)
from .actuators import WATCH_WINDOW, ActuatorWatch
from .disturbances import ActuatorFault, CurrentEstimator, Disturbances, WindEstimator
from .errors import InputError
from .following import follow_plan, safe_command, stitched_start
from .observer import StateObserver
from .planner import Planner
from .plant import Plant
from .problem import PlannerOptions
from .recovery import APPROACH_RECOMPUTATIONS, recompute
from .ships.model import IU, IV, STATE_NAMES, build_model, environment
from .simulate import limits
from .studies.harbour_cases import scenario
from .tracking import IntegralAction, PlanTracker
from .trajectory import Trajectory

#: Bound [s, wall] of a replan once there is a plan (the planner node's
#: ``replan_solve_time`` default, which it applies while its ship follows a valid plan).
REPLAN_SOLVE_TIME = 15.0
#: Bound on the iterations of each solve of a replan once there is a plan (the planner
#: node's ``replan_iterations`` default and the closed-loop study's): warm replans
#: converge in 5-60 iterations; one that does not in 60 needed up to 490 (10-15 s) and
#: left the ship on an ageing plan meanwhile (docs/studies.md, "Replan bound").
REPLAN_ITERATIONS = 60
#: Period [s] of the loop's ticks: odometry read, commands recomputed (3 m model scale).
TRACK_PERIOD = 0.1
#: Window [s] of the planner's wind estimate at the 3 m model scale (docs/disturbances.md,
#: "What the planner freezes"); times scale with the sqrt of the Froude ratio.
WIND_WINDOW = 30.0
#: Window [s] of the planner's current estimate at the 3 m model scale (the same
#: section); the current varies over minutes (``disturbances.CURRENT_PERIOD``).
CURRENT_WINDOW = 30.0
#: A ship not berthed at the end of a run has *stopped* when its speed over ground is
#: below this [m/s, 3 m scale] (it is then at rest somewhere, not under way).
STOPPED_SPEED = 0.02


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
    disturbances: Disturbances | None = None,
    start=None,
    wind=None,
    fault_halfway: str | None = None,
    replan_solve_time: float = REPLAN_SOLVE_TIME,
    plan_current: bool = True,
    replan_iterations: int | None = None,
    recomputations: tuple[str, ...] = APPROACH_RECOMPUTATIONS,
    planner: Planner | None = None,
    observer: bool = True,
) -> LoopResult:
    """Berth from a paper case, or from the scenario of a built-in ``harbour``
    (docs/harbours.md), or from ``start`` (lab order) in ``wind`` (speed m/s, direction
    rad: the mean wind of the gusts, else the steady wind). The simulated ship may differ
    from the planner's model: ``mismatch`` scales its coefficients (``build_model``),
    ``disturbances`` adds gusts, current, per-group errors, sensing and actuator faults;
    ``fault_halfway`` (a kind of ``disturbances.ACTUATOR_FAULTS``) sets in at half the
    first plan's tf; ``replan_solve_time`` [s, wall] bounds every replan after the first
    plan (the first has the planner's ``max_solve_time``). ``tracking``: the ship tracks
    its plan with feedback (``tracking.PlanTracker``, commands every TRACK_PERIOD from
    the measured state) instead of applying the plan's commands open loop.
    ``replan_iterations`` bounds the iterations of every solve of those replans
    (``Planner.plan(iteration_budget=...)``: the same runs on any machine and under any
    load). ``plan_current``: requests carry the current sensor's estimate (``CurrentEstimator``);
    False plans in still water whatever the current. ``recomputations``: tried in order
    (``recovery.recompute``) while the first plan fails, as the feasibility study does.
    ``planner``: one built before for ``ship`` in the scenario's port (a study worker
    keeps one for all its cases: a ``Planner`` keeps nothing of a run but its recent
    verification costs, which only a wall-time bound uses), instead of one built here
    from ``options``. ``observer``: a tracked ship's commands come from its odometry
    filtered on the model (``observer.StateObserver``), not from the raw odometry; the
    planner's requests take the raw odometry either way, as over ROS. Stops when berthed
    or at ``max_time`` [s]."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    port, start0, wind0 = scenario(case, harbour)
    start = start0 if start is None else start
    wind = wind0 if wind is None else wind
    dist = disturbances or Disturbances()
    if planner is None:
        planner = Planner(ship, port=port, options=options)
    elif options is not None:
        raise InputError("options", "give a planner or the options to build one, not both")
    elif planner.ship != ship:
        raise InputError("planner", f"plans for ship {planner.ship!r}, not {ship!r}")
    truth = build_model(ship, planner.options.saturation_profile, mismatch)
    lim = limits(truth)
    ratio = planner.model.params.froude_ratio
    tol = docking_acceptance(ratio)
    req0 = planner.request(start, *wind)
    goal = req0.goal
    plant = Plant(truth, lim, req0.start, planner.start_actuators(req0), dist, wind, 0.0, dt)
    estimator = WindEstimator(WIND_WINDOW * math.sqrt(ratio))
    current_meter = CurrentEstimator(CURRENT_WINDOW * math.sqrt(ratio))
    period = dist.sensing.period
    for tw in np.arange(-estimator.window, 0.0, period):  # it listened before the start
        estimator.add(float(tw), *plant.wind_reading(float(tw)))
        current_meter.add(float(tw), *plant.current_reading(float(tw)))
    tracker = PlanTracker(planner.model, planner.limits) if tracking else None
    filt = None  # the tracker's observer of the odometry
    if tracker is not None and observer:
        filt = StateObserver(planner.model, dist.sensing.state_noise())
    integral = IntegralAction()
    watch = ActuatorWatch(lim, WATCH_WINDOW * math.sqrt(ratio))
    every = max(1, round(TRACK_PERIOD * math.sqrt(ratio) / dt))
    plans: list[Trajectory] = []
    solve_times: list[float] = []
    lost: tuple[str, ...] = ()  # actuators found not to follow their commands
    plan = warm = law = None
    next_replan = 0.0
    berthed = False
    stop_reason = "max_time"
    first_tf = None
    first_recomputation = None  # the recomputation that gave the first plan
    while plant.t < max_time - 1e-9:
        t = plant.t
        estimator.add(t, *plant.wind_reading(t))
        current_meter.add(t, *plant.current_reading(t))
        meas = plant.odometry(t)
        if filt is not None:
            filt.actuators(t, plant.a)
        if meas is None:  # nothing measured yet: hold the actuators
            plant.advance(np.tile(plant.a, (every, 1)))
            continue
        stamp, xm = meas
        wind_est = estimator.estimate()
        current_est = current_meter.estimate() if plan_current else (0.0, 0.0)
        env_est = environment(wind_est, current_est)
        remaining = (plan.end - t) if plan else math.inf
        # replan on schedule while the horizon is long, and whenever a plan ran out
        if t >= next_replan - 1e-9 and (
            remaining > planner.options.tf_min + 1.0 or remaining <= 0.0
        ):
            x_start, a_start = xm, plant.a
            if tracking:  # a tracked ship is on its plan: small deviations stay with it
                x_start, a_start, _ = stitched_start(plan, lim.names, stamp, xm, plant.a, ratio)
            req = planner.request(
                x_start,
                *wind_est,
                stamp=stamp,
                start_actuators=a_start,
                current=current_est,
                lost_actuators=lost,
            )
            budget = replan_solve_time if plans else None
            iterations = replan_iterations if plans else None
            res = planner.plan(
                req, warm, time_budget=budget, tracked=tracking, iteration_budget=iterations
            )
            solve_times.append(res.solve_time)
            next_replan = t + replan_period
            _log_replan(log, t, len(solve_times), res)
            if not plans and not res.ok and res.status != "rejected":
                for name in recomputations:  # no plan yet: as the feasibility study does
                    res = recompute(planner, req, name)
                    solve_times[-1] += res.solve_time
                    _log_replan(log, t, len(solve_times), res, name)
                    if res.ok:
                        first_recomputation = name
                        break
            if res.ok:
                plan, warm = res.trajectory, res.warm_start
                plans.append(plan)
                law = tracker.law(plan) if tracker is not None else None
                if first_tf is None:
                    first_tf = float(plan.tf)
                    if fault_halfway is not None:
                        plant.add_fault(ActuatorFault(fault_halfway, at=0.5 * first_tf))
        if plan is None:
            stop_reason = "no valid plan"
            log("no valid plan: stopping")
            break
        n = max(1, min(every, round((max_time - t) / dt)))
        xc = xm if filt is None else filt.update(stamp, xm, env_est)
        C = _commands(planner, lim, plan, law, integral, stamp, xc, plant, n, env_est)
        sim = plant.advance(C)
        for name in watch.update(plant.t, plant.a, C, dt):
            log(f"t={plant.t:6.1f} s actuator {name} does not follow its commands: lost")
            lost = (*lost, name)
            if tracker is not None:  # the law no longer uses it, from now on
                tracker = PlanTracker(planner.model, planner.limits.pinned(lost))
                law = tracker.law(plan)
            next_replan = plant.t
        ok = within(terminal_error(sim.states[1:], goal), tol)
        if ok.any():
            berthed, stop_reason = True, "berthed"
            log(f"t={plant.t:6.1f} s berthed")
            break
    T, S = (v.copy() for v in plant.history())
    err = {k: float(v[-1]) for k, v in terminal_error(S[-1:], goal).items()}
    L = float(planner.model.params["principal"]["L"])
    B = float(planner.model.params["principal"]["B"])
    clear = min_clearance(planner.port, domain_polygons(planner.dom, S[:: max(1, every)]))
    hull = min_clearance(planner.port, hull_polygons(L, B, S))
    if not berthed and stop_reason == "max_time":
        moving = math.hypot(S[-1, IU], S[-1, IV]) >= STOPPED_SPEED * math.sqrt(ratio)
        stop_reason = "under way at max_time" if moving else "stopped before the berth"
    st = np.array(solve_times) if solve_times else np.array([np.nan])
    summary = {
        "berthed": berthed,
        "outcome": stop_reason,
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
        "hull_clearance": hull,
        "contact": bool(hull < 0.0),
        "first_plan_tf": first_tf,
        "first_plan_recomputation": first_recomputation,
        "time_to_berth": float(plant.t) if berthed else None,
        "wall_time": time.perf_counter() - wall0,
        "cpu_time": time.process_time() - cpu0,
        "sim_time": float(plant.t),
        "model_mismatch": mismatch or {},
        "tracking": tracking,
        "observer": filt is not None,
        "observer_restarts": filt.restarts if filt is not None else 0,
        "plan_current": plan_current,
        "actuator_faults": dict(watch.flagged),  # name -> s it was detected
        "lost_actuators": list(lost),  # planned without from their detection on
    }
    return LoopResult(T, S, plans, summary, planner.port, planner.dom)


def _log_replan(log, t: float, k: int, res, recomputation: str | None = None) -> None:
    how = f" (recomputation {recomputation})" if recomputation else ""
    log(
        f"t={t:6.1f} s replan {k}{how}: {res.status} "
        f"tf={res.tf or 0:.1f} s solve={res.solve_time:.2f} s it={res.iterations} "
        f"({res.stats.get('init', '-')}) {'' if res.ok else res.reason}"
    )


def _commands(planner, lim, plan, law, integral, stamp, xm, plant, n, env_est) -> np.ndarray:
    """Commands (n, n_act) for the next ``n`` steps: the tracking law's with its
    ``integral`` (from the state ``xm`` measured at ``stamp``) or the plan's own, and the
    safe state (in the estimated environment ``env_est``) after the plan where neither
    gives one."""
    if law is not None:
        c = integral.command(law, stamp, xm, plant.a, n * plant.dt)
        if c is None:
            c = safe_command(planner.model, lim, xm, env_est, plan)
        return np.tile(c, (n, 1))
    t = plant.t + plant.dt * np.arange(n)
    C = follow_plan(plan, lim.names, lim.lag, t)
    after = t >= plan.end
    if after.any():
        C[after] = safe_command(planner.model, lim, xm, env_est, plan)
    return C


def trajectory_doc(res: LoopResult, ship: str) -> dict:
    """The executed trajectory as named columns (like a simulation file)."""
    return {
        "ship": ship,
        "t": res.t.tolist(),
        "states": {n: res.states[:, i].tolist() for i, n in enumerate(STATE_NAMES)},
    }
