"""Validation against CMA-ES (paper: "Algorithm Validation"; CMA-ES after Maki et al. 2021).

Setting: no speed band and no wind (the paper's validation figure: "Wind disturbances and
speed reduction are not considered"; a wind can be given), the same start and goal for
every method. CMA-ES (pycma)
searches a control parameterisation: K actuator knots per free actuator (linear in between,
as the planner's actuator ramps) and the final time, with penalties for the terminal pose
and rest, actuator slew rates and the ship domain leaving the water. Our planner solves the
same problem from (a) its linear guess and (b) the CMA-ES solution. All results are scored
by the same function :func:`score` (re-simulation of the actuator knots), so costs compare.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

from ..acceptance import DOCKING_ACCEPTANCE, domain_polygons, terminal_error, within
from ..planner import Planner
from ..problem import PlannerOptions, SpeedBand
from ..ships.model import IU, IV, IX, IY, STATE_NAMES
from ..simulate import replay
from ..trajectory import WarmStart
from .cases import case_request

#: Validation start: paper case 6's start, calm by default, band off (paper: wind and speed
#: reduction not considered in the validation).
VALIDATION_CASE = 6
K_KNOTS = 12  # actuator knots of the CMA-ES parameterisation (over the whole horizon)
N_STEPS = 240  # RK4 steps of a re-simulation inside CMA-ES's loop
REPORT_DT = 0.1  # [s] RK4 step of the re-simulation that scores the reported results
#: Penalty weights of the score: position [1/m^2], heading [1/rad^2], speed [s^2/m^2], yaw
#: rate [s^2/rad^2], rate excess [per unit of the rate bound], outside water [1/m].
W_POS, W_HEAD, W_SPEED, W_YAW, W_RATE, W_OUT = 50.0, 50.0, 2000.0, 2e4, 20.0, 200.0


@dataclass
class Scored:
    cost: float  # tf [s] + penalties [s]
    tf: float
    penalty: float
    t: np.ndarray
    states: np.ndarray
    #: at tf: ``acceptance.terminal_error`` (position m, heading rad, speed m/s, yaw rate
    #: rad/s); domain area outside the water summed over the checked instants [m^2]
    terminal: dict = field(default_factory=dict)

    @property
    def berthed(self) -> bool:
        """A berthing, not just a low cost: the end berthed (``acceptance``) and the ship
        domain never outside the water."""
        e = self.terminal
        return bool(e) and bool(within(e, DOCKING_ACCEPTANCE)) and e["outside_area"] == 0.0


def score(planner: Planner, req, tf: float, A: np.ndarray, fine: bool = False) -> Scored:
    """Cost of actuator knots ``A`` (n_act, K+1), uniform over [0, tf]: tf plus penalties,
    by re-simulating them (linear ramps, RK4 in N_STEPS steps, or ``fine``: steps of at
    most REPORT_DT, as every reported result is scored)."""
    lim = planner.limits
    tk = np.linspace(0.0, tf, A.shape[1])
    steps = max(N_STEPS, math.ceil(tf / REPORT_DT)) if fine else N_STEPS
    t, X = replay(
        planner.model, req.start, tk, A.T, tf / steps, (req.wind_speed, req.wind_direction)
    )
    if not np.all(np.isfinite(X)):
        return Scored(1e6, tf, 1e6, t, X)
    g = req.goal
    xN = X[-1]
    terminal = terminal_error(xN, g)
    pen = (
        W_POS * terminal["position"] ** 2
        + W_HEAD * terminal["heading"] ** 2
        + W_SPEED * (xN[IU] ** 2 + xN[IV] ** 2)
        + W_YAW * terminal["yaw_rate"] ** 2
    )
    dA = np.abs(np.diff(A, axis=1)) / (tf / (A.shape[1] - 1))
    free = np.array([f is None for f in lim.fixed])
    excess = np.maximum(dA[free] / lim.plan_rate[free, None] - 1.0, 0.0)
    pen += W_RATE * float(np.sum(excess))
    polys = domain_polygons(planner.dom, X[::4])
    water = planner.port.water
    outside = ~shapely.contains(water, polys)
    terminal["outside_area"] = 0.0
    if np.any(outside):
        d = shapely.area(shapely.difference(polys[outside], water))
        pen += W_OUT * float(np.sum(np.sqrt(d)))
        terminal["outside_area"] = float(np.sum(d))
    return Scored(tf + pen, tf, pen, t, X, terminal)


def _berthing(sc: Scored) -> str:
    e = sc.terminal
    if not e:
        return "not berthed (the re-simulation diverged)"
    return (
        ("berthed" if sc.berthed else "not berthed") + f" (ends {e['position']:.2f} m, "
        f"{e['heading']:.3f} rad, {e['speed']:.3f} m/s off; domain outside "
        f"{e['outside_area']:.2f} m^2)"
    )


def _decode(z: np.ndarray, planner: Planner, tf_bounds) -> tuple[float, np.ndarray]:
    """CMA-ES vector in [0, 1]^d -> (tf, knots (n_act, K+1)); fixed actuators stay fixed."""
    lim = planner.limits
    free = [i for i, f in enumerate(lim.fixed) if f is None]
    z = np.clip(z, 0.0, 1.0)
    tf = tf_bounds[0] + z[0] * (tf_bounds[1] - tf_bounds[0])
    A = np.tile(planner.default_actuators()[:, None], (1, K_KNOTS + 1))
    body = z[1:].reshape(len(free), K_KNOTS)
    for r, i in enumerate(free):
        A[i, 1:] = lim.lo[i] + body[r] * (lim.hi[i] - lim.lo[i])
    return tf, A


def run_cmaes(planner: Planner, req, time_cap: float, seed: int, x0=None) -> dict:
    import cma

    free = [i for i, f in enumerate(planner.limits.fixed) if f is None]
    dim = 1 + len(free) * K_KNOTS
    tf_bounds = (60.0, 400.0)
    if x0 is None:
        x0 = np.full(dim, 0.5)
        x0[0] = (150.0 - tf_bounds[0]) / (tf_bounds[1] - tf_bounds[0])
    es = cma.CMAEvolutionStrategy(
        list(x0), 0.25, {"bounds": [0.0, 1.0], "seed": seed, "verbose": -9, "maxfevals": 200_000}
    )
    t0 = time.perf_counter()
    evals = 0
    while not es.stop() and time.perf_counter() - t0 < time_cap:
        Z = es.ask()
        es.tell(
            Z, [score(planner, req, *_decode(np.asarray(z), planner, tf_bounds)).cost for z in Z]
        )
        evals += len(Z)
    tf, A = _decode(np.asarray(es.result.xbest), planner, tf_bounds)
    return {
        "tf": tf,
        "A": A,
        "time": time.perf_counter() - t0,
        "evaluations": evals,
        "generations": int(es.countiter),
    }


def _warm_start_from_knots(planner: Planner, req, tf: float, A: np.ndarray, sc: Scored):
    """A warm start on the planner's grid from CMA-ES knots (handed in: the cold solver)."""
    N = planner.options.n_segments
    t = np.linspace(0.0, tf, N + 1)
    tk = np.linspace(0.0, tf, A.shape[1])
    X = np.stack([np.interp(t, sc.t, sc.states[:, i]) for i in range(len(STATE_NAMES))])
    Ak = np.stack([np.interp(t, tk, A[j]) for j in range(A.shape[0])])
    return WarmStart(t, X, Ak, req.stamp, None, own=False)


def run_validation(
    ship: str,
    out: Path,
    time_cap: float = 120.0,
    seed: int = 1,
    log=print,
    n_segments: int = 30,
    wind: tuple[float, float] = (0.0, 0.0),
) -> dict:
    """CMA-ES vs the planner (linear guess, and started from CMA-ES), one figure + JSON;
    ``n_segments``: the planner's N (ship B needs 40 for its longer manoeuvres); ``wind``:
    (speed [m/s], direction it comes from [rad]), frozen, for every method."""
    opts = PlannerOptions(speed_band=SpeedBand(enabled=False), n_segments=n_segments).validated()
    planner = Planner(ship, options=opts)
    planner.prepare()
    start = case_request(planner, VALIDATION_CASE).start
    req = planner.request(start, wind[0], wind[1])
    out.mkdir(parents=True, exist_ok=True)

    cm = run_cmaes(planner, req, time_cap, seed)
    sc_cm = score(planner, req, cm["tf"], cm["A"], fine=True)
    log(
        f"CMA-ES: cost {sc_cm.cost:.1f} (tf {sc_cm.tf:.1f} s + penalty {sc_cm.penalty:.2f}), "
        f"{cm['evaluations']} evaluations, {cm['time']:.1f} s; {_berthing(sc_cm)}"
    )

    def ours(previous: WarmStart | None, label):
        res = planner.plan(req, warm_start=previous)
        if res.trajectory is None:
            return {"status": res.status, "time": res.solve_time, "cost": math.inf}, None
        A = res.trajectory.actuators_for(planner.limits.names)
        sc = score(planner, req, res.tf, A, fine=True)
        log(
            f"planner ({label}): {res.status}, cost {sc.cost:.1f} (tf {res.tf:.1f} s + "
            f"penalty {sc.penalty:.3f}), {res.solve_time:.2f} s, {res.iterations} it; "
            f"{_berthing(sc)}"
        )
        return {
            "status": res.status,
            "time": res.solve_time,
            "cost": sc.cost,
            "tf": res.tf,
            "penalty": sc.penalty,
            "iterations": res.iterations,
            "terminal": sc.terminal,
            "berthed": sc.berthed,
        }, sc

    lin, sc_lin = ours(None, "linear guess")
    warm, sc_warm = ours(
        _warm_start_from_knots(planner, req, cm["tf"], cm["A"], sc_cm), "from CMA-ES"
    )
    diff = None
    if sc_warm is not None:
        t = np.linspace(0, 1, 400)
        p1 = np.stack([np.interp(t, sc_cm.t / sc_cm.t[-1], sc_cm.states[:, i]) for i in (IX, IY)])
        p2 = np.stack(
            [np.interp(t, sc_warm.t / sc_warm.t[-1], sc_warm.states[:, i]) for i in (IX, IY)]
        )
        diff = float(np.max(np.hypot(*(p1 - p2))))
    # a speed-up only counts for a verified plan of ours (a failed run is no result)
    ok = [r for r in (lin, warm) if r["status"] in ("optimal", "feasible")]
    best_ours = min((r["time"] for r in ok), default=math.inf)
    rep = {
        "ship": ship,
        "case": VALIDATION_CASE,
        "speed_band": False,
        "seed": seed,
        "wind": {"speed": req.wind_speed, "direction": req.wind_direction},
        "cmaes": {
            "cost": sc_cm.cost,
            "tf": sc_cm.tf,
            "penalty": sc_cm.penalty,
            "terminal": sc_cm.terminal,
            "berthed": sc_cm.berthed,
            "time": cm["time"],
            "evaluations": cm["evaluations"],
            "time_cap": time_cap,
        },
        "planner_linear": lin,
        "planner_from_cmaes": warm,
        "max_position_difference": diff,
        "speedup": cm["time"] / best_ours if 0 < best_ours < math.inf else None,
        "planner_cost_not_above_cmaes": any(r["cost"] <= sc_cm.cost for r in ok),
        # the fair comparison when CMA-ES found no berthing: ours berthed, CMA-ES not
        "planner_berthed_where_cmaes_did_not": (
            not sc_cm.berthed and any(r.get("berthed") for r in ok)
        ),
        "score": "tf + penalties of the re-simulated actuator knots (validate.score)",
    }
    (out / "report.json").write_text(json.dumps(rep, indent=1, default=float))
    _figure(
        planner,
        [("CMA-ES", sc_cm), ("planner (linear guess)", sc_lin), ("planner (from CMA-ES)", sc_warm)],
        out / "validation.png",
    )
    return rep


def _figure(planner: Planner, runs, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(12, 5))
    x, y = planner.port.water.exterior.xy
    ax[0].plot(y, x, "k-", lw=1)
    for (label, sc), style in zip(runs, ("r-", "b--", "g:"), strict=True):
        if sc is None:
            continue
        ax[0].plot(sc.states[:, IY], sc.states[:, IX], style, label=label)
        ax[1].plot(sc.t, sc.states[:, IU], style, label=label)
    ax[0].set_aspect("equal")
    ax[0].set_xlabel("y0 [m]")
    ax[0].set_ylabel("x0 [m]")
    ax[0].legend()
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("u [m/s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
