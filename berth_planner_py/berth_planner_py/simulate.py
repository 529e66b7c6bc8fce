"""Forward simulation of a ship: the CasADi model plus the physical actuator lag, RK4 with a
fixed step. The step functions are built once per model, accumulated over a few fixed
numbers of steps with ``mapaccum`` and compiled to C when a compiler exists
(``compiled.compiled_functions``; about 5x faster than CasADi's VM, same results), so a run
is a handful of calls, never a Python loop per step.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from .actuators import ActuatorLimits, lag_rate
from .compiled import compiled_functions
from .ships.model import ERROR_GROUPS, N_DISTURBANCE, N_ENVIRONMENT, ShipModel, environment

#: Steps per integrator call: a run is cut into calls of the largest size that fits, except
#: that a remainder goes to the next larger size (the extra steps computed and dropped)
#: when that wastes at most PAD_WASTE of it (a 780-step replay: 512 + 64 x 4 + 8 + 2 x 2
#: steps in 8 calls instead of 2 x 512).
CHUNKS = (1, 2, 8, 64, 512)
PAD_WASTE = 0.25


@dataclass
class SimResult:
    """Simulated trajectory: t (n+1,), states (n+1, 6) in lab order [x,u,y,v,psi,r],
    actuators (n+1, n_act) actual positions, commands (n, n_act) per step."""

    t: np.ndarray
    states: np.ndarray
    actuators: np.ndarray
    commands: np.ndarray


def limits(model: ShipModel) -> ActuatorLimits:
    return ActuatorLimits.from_specs(model.params.actuators)


def step_functions(model: ShipModel) -> tuple[ca.Function, ca.Function]:
    """One RK4 step of ``model`` (SX):

    - ``sim_step``: (z = [x; a], command c, disturbance d, dt) -> z: states and physical
      (lagged, rate-limited) actuator positions of the ship under ``d``
      (``ShipModel.f_disturbed``: wind, current, model errors; :func:`disturbance_columns`);
    - ``ramp_step``: (x, a0, a1, w, dt, reset, xr) -> x: the planner's model in the
      environment w (``ships.model.ENVIRONMENT_NAMES``), actuator positions ramping
      linearly from a0 to a1 over the step; with reset = 1 the step starts from xr
      instead of x.
    """
    lim = limits(model)
    na = model.n_act
    sym = ca.SX.sym
    z, c, d, dt = sym("z", 6 + na), sym("c", na), sym("d", N_DISTURBANCE), sym("dt")
    rate, lag = ca.DM(lim.rate), ca.DM(lim.lag)

    def zdot(zz, _frac):
        return ca.vertcat(model.f_disturbed(zz[:6], zz[6:], d), lag_rate(zz[6:], c, rate, lag))

    sim = ca.Function("sim_step", [z, c, d, dt], [rk4_step(zdot, z, dt)]).expand()
    w = sym("w", N_ENVIRONMENT)
    x, a0, a1 = sym("x", 6), sym("a0", na), sym("a1", na)
    reset, xr = sym("reset"), sym("xr", 6)
    am = 0.5 * (a0 + a1)
    acts = {0.0: a0, 0.5: am, 1.0: a1}  # actuator positions at the RK4 stages

    def xdot(xx, frac):
        return model.f(xx, acts[frac], w)

    ramp = ca.Function(
        "ramp_step", [x, a0, a1, w, dt, reset, xr], [rk4_step(xdot, x + reset * (xr - x), dt)]
    ).expand()
    return sim, ramp


def rk4_step(deriv, x, dt):
    """One classical RK4 step of dx/dt = deriv(x, frac), frac the stage's fraction of the
    step (0, 0.5, 0.5, 1)."""
    k1 = deriv(x, 0.0)
    k2 = deriv(x + dt / 2 * k1, 0.5)
    k3 = deriv(x + dt / 2 * k2, 0.5)
    k4 = deriv(x + dt * k3, 1.0)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def accumulated(model: ShipModel) -> list[ca.Function]:
    """The step functions accumulated over each size K of CHUNKS (``sim_K``, ``ramp_K``):
    inputs after the state are one column per step; outputs the state after each step."""
    out = []
    for f in step_functions(model):
        kind = f.name().split("_")[0]
        for K in CHUNKS:
            if K == 1:  # mapaccum over one step returns the step itself: rename it
                x = f.sx_in()
                out.append(ca.Function(f"{kind}_1", x, f.call(x), f.name_in(), f.name_out()))
            else:
                out.append(f.mapaccum(f"{kind}_{K}", K))
    return out


@lru_cache(maxsize=32)
def _integrators(model: ShipModel) -> dict[str, ca.Function]:
    """:func:`accumulated`, compiled when possible, by name."""
    funcs = accumulated(model)
    return compiled_functions(funcs, "sim") or {f.name(): f for f in funcs}


def simulation_step(model: ShipModel) -> ca.Function:
    """``sim_step`` of :func:`step_functions` as the simulator runs it (compiled when a C
    compiler exists)."""
    return _integrators(model)["sim_1"]


def _run(model: ShipModel, kind: str, z0: np.ndarray, per_step: list[np.ndarray]) -> np.ndarray:
    """Accumulate integrator ``kind`` ("sim" or "ramp") from ``z0`` over the columns of
    ``per_step`` (its inputs after the state, each (rows, n)); returns the state after each
    step (n, nz)."""
    funcs = _integrators(model)
    n = per_step[0].shape[1]
    out = np.empty((n, z0.size))
    z = z0
    k = 0
    while k < n:
        m = min(CHUNKS[-1], n - k)
        K = next(c for c in CHUNKS if c >= m)
        if K > (1.0 + PAD_WASTE) * m:
            K = m = max(c for c in CHUNKS if c <= m)
        args = [a[:, k : k + m] for a in per_step]
        if K > m:  # pad by repeating the last step; the extra columns are dropped
            args = [np.hstack([a, np.repeat(a[:, -1:], K - m, axis=1)]) for a in args]
        Z = np.asarray(funcs[f"{kind}_{K}"](z, *args))
        out[k : k + m] = Z[:, :m].T
        z = Z[:, m - 1]
        k += m
    return out


def disturbance_columns(
    n: int, wind=(0.0, 0.0), current=(0.0, 0.0), errors: dict[str, float] | None = None
) -> np.ndarray:
    """The disturbance vector of each of ``n`` steps (N_DISTURBANCE, n) (``sim_step``):
    ``wind`` (U_T [m/s], psi_T [rad]) and ``current`` (c_x, c_y [m/s], earth frame), each
    one pair or one row per step (n, 2), or ``wind`` one whole environment
    (``ships.model.environment``) with ``current`` left out; ``errors`` the model-error
    factors by group (``ships.model.ERROR_GROUPS``; missing groups 1)."""
    if np.ndim(wind) == 1 and np.size(wind) == N_ENVIRONMENT:
        wind, current = np.asarray(wind, float)[:2], np.asarray(wind, float)[2:]
    unknown = set(errors or {}) - set(ERROR_GROUPS)
    if unknown:
        raise ValueError(f"errors: unknown groups {sorted(unknown)}")
    d = np.empty((N_DISTURBANCE, n))
    d[0:2] = np.broadcast_to(np.asarray(wind, float).reshape(-1, 2), (n, 2)).T
    d[2:4] = np.broadcast_to(np.asarray(current, float).reshape(-1, 2), (n, 2)).T
    d[4:] = np.array([(errors or {}).get(g, 1.0) for g in ERROR_GROUPS])[:, None]
    return d


def simulate(
    model: ShipModel,
    x0,
    a0,
    commands: np.ndarray,
    dt: float,
    wind=(0.0, 0.0),
    disturbance: np.ndarray | None = None,
) -> SimResult:
    """Integrate from state ``x0`` (lab order) and actuator positions ``a0`` under per-step
    commands ``commands`` (n, n_act) with step ``dt`` [s] in a frozen ``wind`` (U_T,
    psi_T) or environment (``ships.model.environment``), or under per-step
    ``disturbance`` (N_DISTURBANCE, n) (:func:`disturbance_columns`) instead."""
    commands = np.atleast_2d(np.asarray(commands, dtype=float))
    n = commands.shape[0]
    z = np.concatenate([np.asarray(x0, float), np.asarray(a0, float)])
    d = disturbance_columns(n, wind) if disturbance is None else np.asarray(disturbance, float)
    if d.shape != (N_DISTURBANCE, n):
        raise ValueError(f"disturbance: expected shape {(N_DISTURBANCE, n)}, got {d.shape}")
    out = np.vstack([z, _run(model, "sim", z, [commands.T, d, np.full((1, n), float(dt))])])
    t = dt * np.arange(n + 1)
    return SimResult(t, out[:, :6], out[:, 6:], commands)


def joined(parts: list[SimResult], dt: float) -> SimResult:
    """Consecutive runs of step ``dt`` [s] (each starting where the last ended) as one."""
    n = sum(p.commands.shape[0] for p in parts)
    return SimResult(
        dt * np.arange(n + 1),
        np.vstack([parts[0].states[:1], *(p.states[1:] for p in parts)]),
        np.vstack([parts[0].actuators[:1], *(p.actuators[1:] for p in parts)]),
        np.vstack([p.commands for p in parts]),
    )


def knot_steps(t_knots: np.ndarray, dt: float) -> np.ndarray:
    """Number of equal RK4 steps in each knot interval: the fewest with a step <= dt."""
    return np.maximum(1, np.ceil(np.diff(np.asarray(t_knots, float)) / dt - 1e-9)).astype(int)


def replay(
    model: ShipModel,
    x0,
    t_knots: np.ndarray,
    a_knots: np.ndarray,
    dt: float,
    wind=(0.0, 0.0),
    restarts: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Integrate the planned actuator positions (linear between the knots, ``a_knots``
    (N+1, n_act)) exactly as planned, in the frozen ``wind`` or environment
    (``ships.model.environment``): each knot interval in :func:`knot_steps` equal RK4
    steps (step ends on the knots, so no actuator kink falls inside a step). ``restarts``
    (6, N+1): start every interval k from ``restarts[:, k]`` (the continuity check of
    multiple shooting) instead of from where the previous one ended. Returns (t (n+1,),
    states (n+1, 6)): the start, then the state after each step."""
    t_knots = np.asarray(t_knots, float)
    a_knots = np.asarray(a_knots, float)
    n_k = knot_steps(t_knots, dt)
    n = int(n_k.sum())
    seg = np.repeat(np.arange(n_k.size), n_k)  # knot interval of each step
    j = np.arange(n) - np.repeat(np.cumsum(n_k) - n_k, n_k)  # step index inside it
    h = np.diff(t_knots)[seg] / n_k[seg]
    t = np.concatenate([[t_knots[0]], t_knots[seg] + (j + 1) * h])
    f0, f1 = j / n_k[seg], (j + 1) / n_k[seg]
    a_lo, a_hi = a_knots[seg], a_knots[seg + 1]
    A0 = (a_lo + (a_hi - a_lo) * f0[:, None]).T
    A1 = (a_lo + (a_hi - a_lo) * f1[:, None]).T
    w = np.repeat(environment(wind)[:, None], n, axis=1)
    x0 = np.asarray(x0 if restarts is None else restarts[:, 0], float)
    if restarts is None:
        reset, xr = np.zeros((1, n)), np.zeros((6, n))
    else:
        reset = (j == 0).astype(float)[None, :]
        xr = np.asarray(restarts, float)[:, seg]
    states = _run(model, "ramp", x0, [A0, A1, w, h[None, :], reset, xr])
    return t, np.vstack([x0, states])
