"""Plan tracking: feedback between replans (docs/tracking.md).

A plan's commands applied open loop drift off it (the plans are open-loop unstable, and
the real ship is not the model). :class:`PlanTracker` turns a plan into a
:class:`TrackingLaw`: a time-varying LQR along the plan, from the Jacobians of the same
CasADi RK4 step the simulator integrates (``simulate.step_functions``: ship model plus the
lagged, rate-limited actuators), and, once the plan has ended, a station-keeping LQR
about the berth at rest (the infinite-horizon gain at the equilibrium that balances the
plan's wind there), where the ship otherwise drifts with the wind; a ship past the end
outside the berth zone is stopped where it is by the same gain. The law maps a
measured state and the actuator positions at a time on the plan's clock to actuator
commands, within a trust region about the reference commands and the actuators'
physical ranges; fixed actuators (ship A's propeller) keep their value.

Rotating actuators (propellers, thrusters: unit rps) push with about n|n|, so their
Jacobian vanishes at rest, where a station-keeping ship needs its bow thruster. For them
the law works in the signed-square variable w = n|n| / s (s = COMMAND_FRACTION of the
range, so w = n at |n| = s), linearised by a central difference of +-s in w; the command
is n = sign(w) sqrt(|w| s): a thrust linear in the law's output.

Weights: a state error costs as much as the actuator moves below when it equals the
ship's docking acceptance (``acceptance.docking_acceptance``, scaled with the ship); a
command deviation of COMMAND_FRACTION of an actuator's physical range costs one unit.

Commands checked on the model: the correction of each command's rudder angles is
scaled back (by CORRECTION_SCALES) to the one whose step to the law's next grid time,
taken on the law's own model from the measured state, ends with the lowest cost-to-go
of the Riccati recursion. A time-optimal plan brakes where ship A's VecTwin brakes
hardest, and there the linear law's correction for a ship ahead of its plan can open the
blades past that peak, into ahead thrust (docs/tracking.md).

Integral action: the law's state is augmented with the time integral of the position
and heading errors in the earth frame (x0, y0, psi), weighted as the docking acceptance
held for INTEGRAL_TIME. It removes the steady offset a steady force the plans do not
know of leaves (a current, a wrong coefficient, a mean wind the estimate misses).
:class:`IntegralAction` carries the integral from command to command and from plan to
plan, with anti-windup: it does not integrate where that would push a command already
beyond its range further out (conditional integration), and it is bounded by
INTEGRAL_LIMIT times the acceptance-weighted integral.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache, partial

import casadi as ca
import numpy as np
import scipy.linalg

from .acceptance import docking_acceptance, in_berth_zone
from .actuators import ActuatorLimits, plan_command
from .compiled import compiled_functions
from .frames import wrap_angle
from .port import DockingPose
from .ships.model import IPSI, IR, IU, IV, IX, IY, N_ENVIRONMENT, ShipModel, environment
from .simulate import (
    SimResult,
    disturbance_columns,
    joined,
    replay,
    simulate,
    simulation_step,
    step_functions,
)
from .trajectory import Trajectory

#: Step of the tracking law's discretisation [s, plan clock] at the 3 m model scale.
TRACK_STEP = 0.5
#: A command deviation of this fraction of an actuator's physical range costs as much as
#: a state error of the docking acceptance.
COMMAND_FRACTION = 0.25
#: Half-width of the trust region about the reference commands, fraction of an
#: actuator's physical range: angles (rudders) stay near where the law was linearised
#: (ship A's blades within 0.24 rad, 14 deg; docs/tracking.md, "Commands"); rotating
#: actuators, linear in the law's signed-square variable, may use their range (a bow
#: thruster holding a ship on the beam of a 0.05 m/s current needs 21 of 27 rps from a
#: reference at rest near 0).
TRUST_FRACTION = {"rad": 0.1, "rps": 1.0}
#: Range of the tracker's commands by unit: rudder angles within the planner's (the
#: artificial saturation), rotating actuators within their physical range. Beyond the
#: planner's range ship A's VecTwin brakes less, not more: X_P + X_R at 0.04 m/s is
#: -0.76 N at 1.56 rad and -0.46 N at 1.83 rad, so a law pushed to the physical limit
#: lost its braking (a ship overran its berth in a closed-loop study case).
COMMAND_RANGE = {"rad": "planned", "rps": "physical"}
#: Weight of actuator-position errors relative to a command deviation of the same size.
ACTUATOR_WEIGHT = 0.01
#: Scalings of the law's correction of the rudder angles (its command minus the
#: reference command) tried on the model for each command, largest first
#: (docs/tracking.md, "Commands checked on the model"): the linearisation holds near the
#: reference only, and where a blade's force peaks the linear correction can pass the
#: peak and reverse the force.
CORRECTION_SCALES = (1.0, 0.5, 0.25, 0.0)
#: Longest RK4 step [s] inside one step of the law's discretisation: RK4 is stable for
#: the actuators' 0.1 s lag up to about 0.28 s, and the step matrices agree with those of
#: the simulator's 0.05 s steps to 1e-3 (entries of order 1; tests/unit/test_tracking.py).
MAX_SUBSTEP = 0.1
#: Step [s] of the fine re-simulation the reference states are sampled from.
REFERENCE_STEP = 0.1
#: Integral action: an error of the docking acceptance held this long [s, 3 m scale]
#: costs as much as the error itself; the integral is bounded by INTEGRAL_LIMIT times
#: the acceptance times INTEGRAL_TIME.
INTEGRAL_TIME = 20.0
INTEGRAL_LIMIT = 5.0
#: The integrated states: earth-frame position and heading.
INTEGRATED = (IX, IY, IPSI)


@lru_cache(maxsize=32)
def _linearisation(model: ShipModel) -> ca.Function:
    """(z, c, d, dt) -> (z_next, dz_next/dz, dz_next/dc) of one RK4 step of the ship and
    its actuators (the simulator's step, disturbance d), z = [x; a]; compiled when a C
    compiler exists (a few seconds, once per ship: ``compiled.compiled_functions``)."""
    sim, _ = step_functions(model)
    z, c, w, dt = sim.sx_in()
    zn = sim(z, c, w, dt)
    f = ca.Function("track_lin", [z, c, w, dt], [zn, ca.jacobian(zn, z), ca.jacobian(zn, c)])
    compiled = compiled_functions([f], "track")
    return compiled["track_lin"] if compiled else f


@lru_cache(maxsize=32)
def _accelerations(model: ShipModel) -> ca.Function:
    """(x, a, w) -> (du, dv, dr) and its Jacobian in a: the equilibrium equations."""
    x, a, w = (ca.SX.sym(n, k) for n, k in (("x", 6), ("a", model.n_act), ("w", N_ENVIRONMENT)))
    acc = model.f(x, a, w)[[IU, IV, IR]]
    return ca.Function("acc", [x, a, w], [acc, ca.jacobian(acc, a)])


#: Largest |du|, |dv| [m/s^2] and |dr| [rad/s^2] left by an equilibrium (3 m scale).
EQUILIBRIUM_TOLERANCE = 1e-6
#: Start of a rotating actuator at rest in the equilibrium search, fraction of its range.
EQUILIBRIUM_NUDGE = 0.02


def _rotating(model: ShipModel, lim: ActuatorLimits) -> np.ndarray:
    """Mask of the actuators in rps (propellers, thrusters: thrust ~ n|n|)."""
    units = {a.name: a.unit for a in model.params.actuators}
    return np.array([units[nm] == "rps" for nm in lim.names])


def equilibrium(
    model: ShipModel,
    lim: ActuatorLimits,
    pose: DockingPose,
    wind,
    a0,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
):
    """Actuator positions (n_act,) that hold a ship at rest at ``pose`` in ``wind`` (or a
    whole environment, ``ships.model.environment``) with zero accelerations, by
    Gauss-Newton on the free actuators from ``a0`` within ``bounds`` (lo, hi; None: their
    physical ranges); None when there are none (e.g. an underactuated ship). A rotating
    actuator at rest (no gradient: thrust ~ n|n|) starts at EQUILIBRIUM_NUDGE of its
    range."""
    acc = _accelerations(model)
    x = np.array([pose.x, 0.0, pose.y, 0.0, pose.psi, 0.0])
    free = np.array([f is None for f in lim.fixed])
    lo, hi = (lim.phys_lo, lim.phys_hi) if bounds is None else bounds
    a = np.clip(np.asarray(a0, float), lo, hi)
    nudge = EQUILIBRIUM_NUDGE * (lim.phys_hi - lim.phys_lo)
    still = free & _rotating(model, lim) & (np.abs(a) < nudge)
    a[still] = nudge[still]
    w = environment(wind)
    for _ in range(30):
        r, J = (np.asarray(v) for v in acc(x, a, w))
        r = r.ravel()
        if np.max(np.abs(r)) <= EQUILIBRIUM_TOLERANCE:
            return a
        step = np.linalg.lstsq(J[:, free], -r, rcond=None)[0]
        a[free] = np.clip(a[free] + step, lo[free], hi[free])
    return None


def plan_goal(plan: Trajectory) -> DockingPose:
    """The berth a plan goes to (its problem's goal; its end pose if it has none)."""
    g = plan.problem.get("goal") if plan.problem else None
    if g:
        return DockingPose(float(g["x"]), float(g["y"]), float(g["psi"]))
    end = plan.X[:, -1]
    return DockingPose(float(end[IX]), float(end[IY]), float(end[IPSI]))


@dataclass(frozen=True, eq=False)
class TrackingLaw:
    """Feedback along one plan: reference states ``Z`` (n+1, 6+n_act) [x; a] on the grid
    ``t`` (n+1,) [s, plan clock], reference law variables ``V`` (n, n_act) and gains ``K``
    (n, n_act, 6+n_act+3) on the error [x - x_ref; a - a_ref; integral] (integral of
    the errors in INTEGRATED, bounded by ``integral_limit``); after the plan's end
    ``K_end`` (None: no station keeping, the ship takes the safe state) about ``Z[-1]``,
    the berth at rest (``V_end`` its equilibrium actuators), or the plan's end at rest
    where there is no equilibrium. ``square``: actuators in the signed-square variable,
    ``scale`` its s, ``trust`` the half-width of the trust region about the reference
    commands; ``lo``/``hi``: command bounds; ``fixed``: mask of fixed actuators, held at
    the reference; ``balanced``: ``Z[-1]`` is an equilibrium (the berth at rest), so that
    the ship can be stopped anywhere with the same gain (``_stop_reference``). ``P``
    (n+1, nz, nz): the cost-to-go at the grid times (the last the station keeping's);
    ``stepper``: the law's model, (z (nz, m), commands (n_act, m), dt [s]) -> z after
    dt, for the check of each command (None: commands not checked); ``step``: the grid
    step [s], the check's horizon after the plan's end."""

    plan_id: str
    t: np.ndarray
    Z: np.ndarray
    V: np.ndarray
    K: np.ndarray
    V_end: np.ndarray
    K_end: np.ndarray | None
    square: np.ndarray
    scale: np.ndarray
    trust: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    fixed: np.ndarray
    goal: DockingPose
    L: float
    integral_limit: np.ndarray
    balanced: bool = True
    P: np.ndarray | None = None
    stepper: Callable | None = None
    step: float = TRACK_STEP

    @property
    def end(self) -> float:
        return float(self.t[-1])

    def _reference(self, t: float, x):
        """(z_ref, v_ref, K) at ``t``; None after the end when the ship is not held."""
        if t >= self.end:
            if self.K_end is None:
                return None
            if in_berth_zone(x, self.goal, self.L):
                return self.Z[-1], self.V_end, self.K_end
            if not self.balanced:  # its actuators would not hold the ship anywhere
                return None
            return self._stop_reference(x), self.V_end, self.K_end
        k = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.V) - 1))
        f = float(np.clip((t - self.t[k]) / (self.t[k + 1] - self.t[k]), 0.0, 1.0))
        return (1.0 - f) * self.Z[k] + f * self.Z[k + 1], self.V[k], self.K[k]

    def _stop_reference(self, x) -> np.ndarray:
        """Past the end outside the berth zone: the end's rest state (speeds zero, the
        actuators of the hold) at the ship's own position and heading. About it the
        station-keeping gain is a velocity hold: it brakes the ship to rest where it is and
        keeps it there against the wind, while the planner plans again."""
        z = self.Z[-1].copy()
        pose = [IX, IY, IPSI]
        z[pose] = np.asarray(x, float)[pose]
        return z

    def error(self, t: float, x) -> np.ndarray | None:
        """The integrand: errors of INTEGRATED (x0 [m], y0 [m], psi [rad]) of state ``x``
        from the reference at ``t``; None where the law gives no command."""
        ref = self._reference(t, x)
        if ref is None:
            return None
        e = np.asarray(x, float)[list(INTEGRATED)] - ref[0][list(INTEGRATED)]
        e[2] = wrap_angle(e[2])
        return e

    def command(self, t: float, x, a, integral=None) -> np.ndarray | None:
        """Commands (n_act,) at time ``t`` [s] for a ship in state ``x`` (lab order) with
        actuator positions ``a`` and the error ``integral`` (:class:`IntegralAction`;
        None: zero); after the plan's end, the station keeping at its berth, or outside
        the berth zone the stop where the ship is (``_stop_reference``); None when no
        station-keeping gain exists, or outside the berth zone when the hold is no
        equilibrium (``balanced``)."""
        return self._command(t, x, a, integral)

    def _command(self, t: float, x, a, integral=None) -> np.ndarray | None:
        """The commands of :meth:`command`: the law's (:meth:`_law_command`) within the
        trust region and the command range, then checked on the model."""
        law = self._law_command(t, x, a, integral)
        if law is None:
            return None
        raw, c_ref, z, target, e, xi = law
        c = np.clip(np.clip(raw, c_ref - self.trust, c_ref + self.trust), self.lo, self.hi)
        if self.stepper is not None and self.P is not None:
            h, z_next, P = self._next(t)
            xi_next = xi + h * e[list(INTEGRATED)]
            target = target if z_next is None else z_next
            c = self._checked(h, z, target, P, xi_next, np.clip(c_ref, self.lo, self.hi), c)
        return c

    def _law_command(self, t: float, x, a, integral=None):
        """(the law's commands before any limit, the reference commands, [x; a], the
        reference [x; a], the error, the integral) at ``t``; None where the law gives
        no command."""
        ref = self._reference(t, x)
        if ref is None:
            return None
        z_ref, v_ref, K = ref
        z = np.concatenate([np.asarray(x, float), np.asarray(a, float)])
        e = z - z_ref
        e[IPSI] = wrap_angle(e[IPSI])
        xi = np.zeros(len(INTEGRATED)) if integral is None else np.asarray(integral, float)
        v = v_ref - K @ np.concatenate([e, xi])
        v[self.fixed] = v_ref[self.fixed]
        c_ref = to_command(v_ref, self.square, self.scale)
        return to_command(v, self.square, self.scale), c_ref, z, z_ref, e, xi

    def winds_up(self, t: float, x, a, integral, stepped) -> bool:
        """Whether moving the integral from ``integral`` to ``stepped`` pushes a command
        that is already beyond the command range (``lo``, ``hi``) further beyond it: the
        anti-windup's test (conditional integration)."""
        now = self._law_command(t, x, a, integral)
        after = self._law_command(t, x, a, stepped)
        if now is None or after is None:
            return False
        c0, c1 = now[0], after[0]
        high = (c0 > self.hi + 1e-9) & (c1 > c0)
        low = (c0 < self.lo - 1e-9) & (c1 < c0)
        return bool(np.any(high | low))

    def _next(self, t: float) -> tuple[float, np.ndarray | None, np.ndarray]:
        """(time [s] to the next grid time, its reference [x; a] (None: the one at ``t``,
        past the end), its cost-to-go) for the check of a command at ``t``."""
        if t >= self.end:
            return self.step, None, self.P[-1]
        k = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.V) - 1))
        return float(self.t[k + 1] - t), self.Z[k + 1], self.P[k + 1]

    def _checked(self, h: float, z, target, P, xi_next, c_ref, c) -> np.ndarray:
        """The command ``c`` with the correction of its angles (rudders) from ``c_ref``
        scaled back to the CORRECTION_SCALES entry whose step of ``h`` [s] on the law's
        model from ``z`` (the measured [x; a]) ends with the lowest cost-to-go ``P``
        about ``target`` (the reference [x; a] at the next grid time) and the integral
        ``xi_next`` (the first of equals: the whole correction where the model agrees
        with the linearisation). Rotating actuators keep their whole correction: their
        thrust is linear in the law's variable."""
        if h <= 1e-9:
            return c
        scales = np.where(self.square, 1.0, np.array(CORRECTION_SCALES)[:, None])
        C = c_ref[None, :] + scales * (c - c_ref)[None, :]
        Zn = self.stepper(np.tile(z[:, None], (1, len(scales))), C.T, h)
        E = Zn.T - target[None, :]
        E[:, IPSI] = wrap_angle(E[:, IPSI])
        E = np.hstack([E, np.tile(xi_next, (len(scales), 1))])
        cost = np.einsum("ij,jk,ik->i", E, P, E)
        return C[int(np.argmin(cost))]


class IntegralAction:
    """The tracker's integral of the errors (TrackingLaw.error), carried across commands
    and plans (a steady disturbance outlives a plan). ``command`` returns the law's
    command with it and integrates over ``dt`` [s], except where that would push a
    command already beyond its range further out (``TrackingLaw.winds_up``: conditional
    integration); the integral stays within the law's ``integral_limit``."""

    def __init__(self) -> None:
        self.value = np.zeros(len(INTEGRATED))

    def reset(self) -> None:
        self.value[:] = 0.0

    def command(self, law: TrackingLaw, t: float, x, a, dt: float) -> np.ndarray | None:
        c = law._command(t, x, a, self.value)
        if c is not None and dt > 0.0:
            lim = law.integral_limit
            stepped = np.clip(self.value + dt * law.error(t, x), -lim, lim)
            if not law.winds_up(t, x, a, self.value, stepped):
                self.value = stepped
        return c


def to_law_variable(c, square, scale) -> np.ndarray:
    """Commands (..., n_act) -> law variables: n|n|/s where ``square``, else c."""
    c = np.asarray(c, float)
    return np.where(square, c * np.abs(c) / scale, c)


def to_command(v, square, scale) -> np.ndarray:
    """Law variables (..., n_act) -> commands: sign(w) sqrt(|w| s) where ``square``."""
    v = np.asarray(v, float)
    return np.where(square, np.sign(v) * np.sqrt(np.abs(v) * scale), v)


class PlanTracker:
    """Builds :class:`TrackingLaw` s for one ship (``model``, ActuatorLimits ``lim``)."""

    def __init__(self, model: ShipModel, lim: ActuatorLimits, step: float | None = None):
        ratio = float(model.params.froude_ratio)
        self.model, self.lim = model, lim
        self.step = float(step) if step is not None else TRACK_STEP * math.sqrt(ratio)
        self.L = float(model.params["principal"]["L"])
        self._lin = _linearisation(model)
        self._step = simulation_step(model)
        self._steps: dict[int, ca.Function] = {}  # the step mapped over m states
        self._substeps = max(1, math.ceil(self.step / MAX_SUBSTEP - 1e-9))
        tol = docking_acceptance(ratio)
        na = len(lim.names)
        span = lim.phys_hi - lim.phys_lo
        self.square = _rotating(model, lim)
        self.scale = COMMAND_FRACTION * span
        units = {a.name: a.unit for a in model.params.actuators}
        self.trust = np.array([TRUST_FRACTION.get(units[nm], COMMAND_FRACTION) for nm in lim.names])
        self.trust = self.trust * span
        planned = np.array([COMMAND_RANGE.get(units[nm]) == "planned" for nm in lim.names])
        self.lo = np.where(planned, lim.lo, lim.phys_lo)
        self.hi = np.where(planned, lim.hi, lim.phys_hi)
        q = np.zeros(6 + na)
        q[[IX, IY]] = 1.0 / tol.position**2
        q[[IU, IV]] = 1.0 / tol.speed**2
        q[IPSI] = 1.0 / tol.heading**2
        q[IR] = 1.0 / tol.yaw_rate**2
        q[6:] = ACTUATOR_WEIGHT / self.scale**2
        t_int = INTEGRAL_TIME * math.sqrt(ratio)
        acceptance = np.array([tol.position, tol.position, tol.heading])
        self.integral_limit = INTEGRAL_LIMIT * acceptance * t_int
        self.Q = np.diag(np.concatenate([q, 1.0 / (acceptance * t_int) ** 2]))
        self.fixed = np.array([f is not None for f in lim.fixed])
        self.free = ~self.fixed
        self.R = np.diag(1.0 / self.scale[self.free] ** 2)

    def law(self, plan: Trajectory) -> TrackingLaw:
        """The tracking law of ``plan`` (its own wind and current; a valid plan of this
        ship)."""
        names, lag = self.lim.names, self.lim.lag
        tk = plan.knot_times()
        A_knots = plan.actuators_for(names)
        n = max(1, math.ceil(plan.tf / self.step - 1e-9))
        t = plan.stamp + np.minimum(self.step * np.arange(n + 1), plan.tf)
        t_fine, S = replay(
            self.model, plan.X[:, 0], tk, A_knots.T, REFERENCE_STEP, plan.environment, plan.X
        )
        X = np.stack([np.interp(t, t_fine, s) for s in S.T])
        A = np.stack([np.interp(t, tk, A_knots[j]) for j in range(len(names))])
        Z = np.vstack([X, A]).T
        C = plan_command(tk, A_knots.T, lag, t[:-1])
        C[:, self.fixed] = A[self.fixed, :-1].T
        goal = plan_goal(plan)
        z_end, balanced = self._hold_state(goal, plan.environment, Z[-1])
        Z[-1] = z_end
        Zs = np.vstack([Z[:-1], z_end])  # the last row linearises station keeping
        Cs = np.vstack([C, z_end[6:]])
        h = np.append(np.diff(t), self.step)
        Ak, Bk = _with_integral(*self._jacobians(Zs, Cs, plan.environment, h), h)
        K_end, P = self._station_keeping(Ak[-1], Bk[-1])
        K = np.zeros((n, len(names), Ak.shape[1]))
        costs = np.empty((n + 1, *P.shape))
        costs[n] = P
        for k in range(n - 1, -1, -1):
            Kk, P = _riccati_step(Ak[k], Bk[k], self.Q, self.R, P)
            K[k][self.free] = Kk
            costs[k] = P
        return TrackingLaw(
            plan_id=plan.plan_id,
            t=t,
            Z=Z,
            V=to_law_variable(C, self.square, self.scale),
            K=K,
            V_end=to_law_variable(z_end[6:], self.square, self.scale),
            K_end=K_end,
            square=self.square,
            scale=self.scale,
            trust=self.trust,
            lo=self.lo.copy(),
            hi=self.hi.copy(),
            fixed=self.fixed,
            goal=goal,
            L=self.L,
            integral_limit=self.integral_limit,
            balanced=balanced,
            P=costs,
            stepper=partial(self._predict, disturbance_columns(1, plan.environment)),
            step=self.step,
        )

    def _predict(self, w: np.ndarray, z: np.ndarray, c: np.ndarray, h: float) -> np.ndarray:
        """States [x; a] (nz, m) after ``h`` [s] from ``z`` (nz, m) under commands ``c``
        (n_act, m) held, in the disturbance column ``w`` (the plan's environment), in
        RK4 steps of at most MAX_SUBSTEP."""
        m = z.shape[1]
        n = max(1, math.ceil(h / MAX_SUBSTEP - 1e-9))
        if m not in self._steps:
            self._steps[m] = self._step.map(m)
        step = self._steps[m]
        W, dt = np.tile(w, (1, m)), np.full((1, m), h / n)
        for _ in range(n):
            z = np.asarray(step(z, c, W, dt))
        return z

    def _hold_state(self, goal: DockingPose, env, z_end: np.ndarray) -> tuple[np.ndarray, bool]:
        """([x; a] the ship is held at after its plan, whether it is an equilibrium): at
        rest at ``goal`` with the actuators of equilibrium there, else at rest where the
        plan ends (``z_end``) with its final actuators."""
        a = equilibrium(self.model, self.lim, goal, env, z_end[6:], bounds=(self.lo, self.hi))
        z = z_end.copy()
        z[[IU, IV, IR]] = 0.0
        if a is not None:
            z[[IX, IY, IPSI]] = goal.x, goal.y, goal.psi
            z[6:] = a
        return z, a is not None

    def _jacobians(self, Z, C, env, h) -> tuple[np.ndarray, np.ndarray]:
        """Per row of ``Z`` (m, nz) and commands ``C`` (m, n_act) over steps ``h`` (m,),
        each in ``_substeps`` RK4 steps (one RK4 step over a whole grid step would be
        unstable for the actuators' 0.1 s lag): dz_next/dz (m, nz, nz) and dz_next/dv of
        the free actuators' law variables (m, nz, n_free), signed-square ones by a central
        difference of +-s."""
        m, nz = Z.shape
        lin = self._lin.map(m)
        w = disturbance_columns(m, env)  # the plan's environment, the planner's model
        dt = (h / self._substeps)[None, :]

        z = Z.T
        Ak = np.broadcast_to(np.eye(nz), (m, nz, nz)).copy()
        Bk = np.zeros((m, nz, C.shape[1]))
        for _ in range(self._substeps):  # the chain rule over the sub-steps
            zn, A, B = lin(z, C.T, w, dt)
            A = np.asarray(A).reshape(nz, m, nz).transpose(1, 0, 2)
            B = np.asarray(B).reshape(nz, m, -1).transpose(1, 0, 2)
            Ak, Bk = A @ Ak, A @ Bk + B
            z = np.asarray(zn)
        step = self._step.map(m)
        V = to_law_variable(C, self.square, self.scale)
        for j in np.flatnonzero(self.square & self.free):
            ends = []
            for d in (1.0, -1.0):
                Vd = V.copy()
                Vd[:, j] += d * self.scale[j]
                Cd = to_command(Vd, self.square, self.scale).T
                z = Z.T
                for _ in range(self._substeps):
                    z = np.asarray(step(z, Cd, w, dt))
                ends.append(z.T)
            Bk[:, :, j] = (ends[0] - ends[1]) / (2.0 * self.scale[j])
        return Ak, Bk[:, :, self.free]

    def _station_keeping(self, A, B) -> tuple[np.ndarray | None, np.ndarray]:
        """The infinite-horizon gain (n_act, nz) of the end's linearisation ``A``, ``B``
        (None when the ship cannot be stabilised there) and the cost-to-go matrix the
        time-varying gains start from."""
        try:
            P = scipy.linalg.solve_discrete_are(A, B, self.Q, self.R)
        except (np.linalg.LinAlgError, ValueError):
            return None, 10.0 * self.Q
        Kf, _ = _riccati_step(A, B, self.Q, self.R, P)
        if np.max(np.abs(np.linalg.eigvals(A - B @ Kf))) >= 1.0 - 1e-9:
            return None, 10.0 * self.Q
        K = np.zeros((len(self.lim.names), A.shape[0]))
        K[self.free] = Kf
        return K, P


def _with_integral(A, B, h) -> tuple[np.ndarray, np.ndarray]:
    """The step matrices (m, nz, nz), (m, nz, nu) over steps ``h`` (m,) augmented with
    the integral of the INTEGRATED errors: integral_next = integral + h * error."""
    m, nz, _ = A.shape
    ni = len(INTEGRATED)
    Aa = np.zeros((m, nz + ni, nz + ni))
    Aa[:, :nz, :nz] = A
    Aa[:, nz:, nz:] = np.eye(ni)
    for i, j in enumerate(INTEGRATED):
        Aa[:, nz + i, j] = h
    Ba = np.concatenate([B, np.zeros((m, ni, B.shape[2]))], axis=1)
    return Aa, Ba


def _riccati_step(A, B, Q, R, P) -> tuple[np.ndarray, np.ndarray]:
    """One backward step of the discrete Riccati recursion: gain K and cost-to-go P."""
    BtP = B.T @ P
    K = np.linalg.solve(R + BtP @ B, BtP @ A)
    P = Q + A.T @ P @ (A - B @ K)
    return K, 0.5 * (P + P.T)


def track(
    model: ShipModel,
    lim: ActuatorLimits,
    law: TrackingLaw,
    x0,
    a0,
    t0: float,
    n: int,
    dt: float,
    wind,
    every: int = 1,
    fallback=None,
) -> SimResult:
    """Simulate ``n`` (>= 1) steps of ``dt`` [s] from ``t0`` of a ship at ``x0`` (actuator
    positions ``a0``) under ``law`` with integral action, its commands recomputed from
    the true state every ``every`` steps (zero-order hold); where the law gives none,
    ``fallback(x)`` (e.g. ``following.safe_command``) does."""
    if n < 1:
        raise ValueError(f"n: at least one step, got {n}")
    x, a = np.asarray(x0, float), np.asarray(a0, float)
    integral = IntegralAction()
    parts = []
    for j in range(0, n, every):
        m = min(every, n - j)
        c = integral.command(law, t0 + j * dt, x, a, m * dt)
        if c is None:
            if fallback is None:
                raise ValueError("the law gives no command and there is no fallback")
            c = fallback(x)
        parts.append(simulate(model, x, a, np.tile(c, (m, 1)), dt, wind))
        x, a = parts[-1].states[-1], parts[-1].actuators[-1]
    return joined(parts, dt)


def predict_tracked(
    model: ShipModel,
    lim: ActuatorLimits,
    x0,
    a0,
    t0: float,
    lead: float,
    plans: list[Trajectory],
    laws: list[TrackingLaw],
    wind,
    dt: float = 0.1,
) -> tuple[np.ndarray, np.ndarray]:
    """State and actuator positions ``lead`` seconds after ``t0`` [s] of a ship at ``x0``
    (actuators ``a0``) whose tracker follows ``plans`` (ascending stamps, each from its
    stamp on) with their ``laws``, commands every ``dt``; where a law gives none, the safe
    state (``following.safe_command``). The tracked counterpart of ``following.predict``."""
    from .following import active_plan, safe_command

    n = max(1, round(lead / dt))
    h = lead / n
    x, a = np.asarray(x0, float), np.asarray(a0, float)
    for j in range(n):
        t = t0 + j * h
        i = active_plan(plans, t)
        c = laws[i].command(t, x, a)
        if c is None:
            c = safe_command(model, lim, x, wind, plans[i])
        sim = simulate(model, x, a, c[None, :], h, wind)
        x, a = sim.states[-1], sim.actuators[-1]
    return x, a
