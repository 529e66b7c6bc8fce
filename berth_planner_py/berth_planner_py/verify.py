"""Independent checks of a plan: re-simulation, speed band and exact inside-port test on a
fine time grid, terminal pose. Nothing here uses the NLP's own constraint functions."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely

from .acceptance import (
    domain_polygons,
    hull_polygons,
    min_clearance,
    path_quality,
    plan_end_tolerance,
    terminal_error,
    vertex_depths,
    within,
)
from .actuators import ActuatorLimits, plan_command
from .domain import DomainParams
from .port import Port
from .problem import (
    GoalTolerance,
    PlanRequest,
    SpeedBand,
    band_allowance,
    domain_allowance,
    turns_round,
)
from .problem.options import MAX_VERIFY_STEP
from .ships.model import IU, IX, IY, ShipModel
from .simulate import knot_steps, replay, simulate

#: Largest spacing of the checks' fine time grid [s] (also the longest ``verify_step``) and
#: the tolerance of the band check [m/s].
FINE_DT = MAX_VERIFY_STEP
BAND_TOL = 2e-3
#: A plan passes when each re-simulated segment ends within this of the next knot [m].
DEFECT_TOL = 0.01
#: Tolerance of the ship-domain recovery check [m] (domain_allowance).
RECOVERY_TOL = 1e-3
#: Step [s] of the re-simulation with the lagged physical actuators (the 0.1 s actuator lag
#: needs it). The exact-ramp re-simulations take ``PlannerOptions.verify_step`` (default
#: 0.25 s, knot-aligned, about 6x finer than the NLP's RK4 sub-steps: on the six paper
#: cases 0.05 s changed the defects by < 2e-6 m and the clearance by < 0.4 mm,
#: docs/decisions.md "Verification").
LAG_DT = 0.05


@dataclass
class Checks:
    """Verification results (all distances in m, speeds in m/s, angles in rad)."""

    max_defect: float
    open_loop_drift: float
    open_loop_drift_lagged: float
    speed_band: bool
    band_violation: float
    inside_port: bool
    hull_inside: bool
    min_clearance: float
    terminal_error: dict
    terminal_ok: bool
    finite: bool
    collision_required: bool = True
    #: ``acceptance.path_quality`` of the re-simulated path (reported, not judged)
    quality: dict = field(default_factory=dict)
    #: Scale of the defect tolerance: lambda for a plan scaled up from the reference copy
    #: it was verified for (docs/scaling.md), else 1.
    length_unit: float = 1.0

    @property
    def passed(self) -> bool:
        return (
            self.finite
            and self.max_defect < DEFECT_TOL * self.length_unit
            and self.speed_band
            and (self.inside_port or not self.collision_required)
            and self.hull_inside
            and self.terminal_ok
        )

    def failures(self) -> list[str]:
        """Which checks failed, each with its measured value."""
        out = []
        if not self.finite:
            return ["non-finite values in the plan or its re-simulation"]
        tol = DEFECT_TOL * self.length_unit
        if self.max_defect >= tol:
            out.append(f"segment re-simulation defect {self.max_defect:.4f} m >= {tol:.4g} m")
        if not self.speed_band:
            out.append(f"speed band violated by {self.band_violation:.4f} m/s")
        if self.collision_required and not self.inside_port:
            out.append(f"ship domain leaves the water (clearance {self.min_clearance:.3f} m)")
        if not self.hull_inside:
            out.append("hull leaves the water")
        if not self.terminal_ok:
            e = self.terminal_error
            out.append(
                f"terminal error position {e['position']:.3f} m, heading "
                f"{e['heading']:.3f} rad, speed {e['speed']:.3f} m/s"
            )
        return out

    def to_dict(self) -> dict:
        return {
            "speed_band": self.speed_band,
            "inside_port": self.inside_port,
            "min_clearance": self.min_clearance,
            "max_defect": self.max_defect,
            "open_loop_drift": self.open_loop_drift,
            "open_loop_drift_lagged": self.open_loop_drift_lagged,
            "band_violation": self.band_violation,
            "hull_inside": self.hull_inside,
            "terminal_error": self.terminal_error,
            **self.quality,
            "terminal_ok": self.terminal_ok,
            "finite": self.finite,
            "passed": self.passed,
        }


def verify(
    model: ShipModel,
    limits: ActuatorLimits,
    port: Port,
    dom: DomainParams,
    band: SpeedBand,
    tol: GoalTolerance,
    req: PlanRequest,
    t: np.ndarray,
    X: np.ndarray,
    A: np.ndarray,
    collision: bool = True,
    domain_excess: float = 0.0,
    drifts: bool = True,
    step: float = FINE_DT,
) -> Checks:
    """Check a plan (knot times t (N+1,), states X (6, N+1), actuators A (n_act, N+1)).
    ``domain_excess`` [m]: the plan's recovery allowance (a start whose domain reaches past
    the water may keep doing so, less and less, for ``DOMAIN_RECOVERY_TIME``); a domain
    polygon then passes when none of its vertices is farther than the allowance from the
    water. ``drifts``: also the open-loop drifts (:func:`open_loop_drifts`, reported, not
    pass criteria; NaN when skipped). ``step`` [s]: of the segment re-simulation (at most
    FINE_DT)."""
    finite = bool(np.all(np.isfinite(X)) and np.all(np.isfinite(A)) and np.isfinite(t[-1]))
    if not finite:
        return Checks(
            np.inf,
            np.inf,
            np.inf,
            False,
            np.inf,
            False,
            False,
            -np.inf,
            {},
            False,
            False,
            collision,
        )
    env = req.environment
    # 1. the plan against the simulator, segment by segment: each segment re-integrated
    #    from its knot with a fine step (the multiple-shooting continuity defect)
    n_k = knot_steps(t, step)
    ends = np.cumsum(n_k)  # index of each segment's last step in the replay
    tt, Xs = replay(model, X[:, 0], t, A.T, step, env, restarts=X)
    max_defect = float(np.max(np.hypot(Xs[ends, IX] - X[IX, 1:], Xs[ends, IY] - X[IY, 1:])))
    # fine grid: every few steps inside each segment and its end, the start (data) skipped
    local = np.arange(1, ends[-1] + 1) - np.repeat(ends - n_k, n_k)  # 1..n_k per segment
    stride = np.maximum(1, np.floor(FINE_DT / np.repeat(np.diff(t) / n_k, n_k))).astype(int)
    fine = np.flatnonzero((local % stride == 0) | (local == np.repeat(n_k, n_k))) + 1
    G, tg = Xs[fine], tt[fine]  # fine grid states and times [s]
    if not np.all(np.isfinite(G)):
        return Checks(
            np.inf,
            np.inf,
            np.inf,
            False,
            np.inf,
            False,
            False,
            -np.inf,
            {},
            False,
            False,
            collision,
        )
    drift, drift_lagged = (
        open_loop_drifts(model, limits, req, t, X, A, step) if drifts else (np.nan, np.nan)
    )
    L = model.params["principal"]["L"]
    B = model.params["principal"]["B"]
    if band.enabled:
        D = np.hypot(G[:, IX] - req.goal.x, G[:, IY] - req.goal.y)
        lo, hi = band.limits(D, L)
        # a start outside the band (data) may recover over BAND_RECOVERY_TIME (problem/bounds.py)
        s0 = req.start
        lo0, hi0 = band.limits(np.hypot(s0[IX] - req.goal.x, s0[IY] - req.goal.y), L)
        above = np.max(G[:, IU] - hi - band_allowance(s0[IU] - hi0, tg))
        below = np.max(lo - G[:, IU] - band_allowance(lo0 - s0[IU], tg))
        if turns_round(s0, req.goal, band, L):  # no lower limit (docs/nlp.md, "Speed band")
            below = 0.0
        viol = float(max(above, below, 0.0))
    else:
        viol = 0.0
    polys = domain_polygons(dom, G)
    hulls = hull_polygons(L, B, G)
    water = port.water
    contained = shapely.contains(water, polys)
    inside = bool(np.all(contained))
    hull_inside = bool(np.all(shapely.contains(water, hulls)))
    min_clear = min_clearance(port, polys)
    if not inside and domain_excess > 0.0:
        out = np.flatnonzero(~contained)
        reach = vertex_depths(water, polys[out])
        inside = bool(np.all(reach <= domain_allowance(domain_excess, tg[out]) + RECOVERY_TOL))
    err = terminal_error(G[-1], req.goal)
    term_ok = within(err, plan_end_tolerance(tol))
    return Checks(
        max_defect,
        drift,
        drift_lagged,
        viol <= BAND_TOL,
        viol,
        inside,
        hull_inside,
        min_clear,
        err,
        bool(term_ok),
        True,
        collision,
        path_quality(port, np.vstack([X[:, 0], G])),
    )


def open_loop_drifts(
    model: ShipModel,
    limits: ActuatorLimits,
    req: PlanRequest,
    t: np.ndarray,
    X: np.ndarray,
    A: np.ndarray,
    step: float = FINE_DT,
) -> tuple[float, float]:
    """Largest distance [m] of the knots from the plan's actuators integrated open loop from
    the start over the whole horizon: with the exact ramps, and with the physical (lagged)
    actuators driven by the lead command. Reported, not pass criteria: the ship's weak yaw
    stability amplifies tiny differences over minutes. ``step`` [s]: of the exact-ramp
    re-simulation."""
    env = req.environment
    _, Xf = replay(model, X[:, 0], t, A.T, step, env)
    Xk = Xf[np.concatenate([[0], np.cumsum(knot_steps(t, step))])].T
    drift = float(np.max(np.hypot(Xk[IX] - X[IX], Xk[IY] - X[IY])))
    n = max(1, int(np.ceil(t[-1] / LAG_DT)))
    C = plan_command(t, A.T, limits.lag, LAG_DT * np.arange(n))
    sim = simulate(model, X[:, 0], A[:, 0], C, LAG_DT, env)
    Xl = np.stack([np.interp(t, sim.t, sim.states[:, i]) for i in range(6)])
    return drift, float(np.max(np.hypot(Xl[IX] - X[IX], Xl[IY] - X[IY])))
