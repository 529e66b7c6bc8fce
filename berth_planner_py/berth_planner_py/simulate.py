"""Forward simulation of a ship: the CasADi model plus the physical actuator lag, RK4 with a
fixed step, evaluated in chunks with ``mapaccum`` (the step function is built once per
model and step count; no Python loop per step).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from .actuators import ActuatorLimits, lag_rate
from .ships.model import ShipModel

CHUNK = 400  # steps per mapaccum call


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


@lru_cache(maxsize=32)
def _step_function(model: ShipModel, n_steps: int) -> ca.Function:
    """z_{k+1} = RK4 step of [x; a] under command c, wind w, step dt; accumulated n times."""
    lim = limits(model)
    na = model.n_act
    z = ca.SX.sym("z", 6 + na)
    c = ca.SX.sym("c", na)
    w = ca.SX.sym("w", 2)
    dt = ca.SX.sym("dt")
    rate = ca.DM(lim.rate)
    lag = ca.DM(lim.lag)

    def zdot(zz):
        return ca.vertcat(model.f(zz[:6], zz[6:], w), lag_rate(zz[6:], c, rate, lag))

    k1 = zdot(z)
    k2 = zdot(z + dt / 2 * k1)
    k3 = zdot(z + dt / 2 * k2)
    k4 = zdot(z + dt * k3)
    znext = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    step = ca.Function("step", [z, c, w, dt], [znext]).expand()
    return step.mapaccum("sim", n_steps)


def simulate(model: ShipModel, x0, a0, commands: np.ndarray, dt: float,
             wind=(0.0, 0.0)) -> SimResult:
    """Integrate from state ``x0`` (lab order) and actuator positions ``a0`` under per-step
    commands ``commands`` (n, n_act) with step ``dt`` [s] and frozen wind (U_T, psi_T)."""
    commands = np.atleast_2d(np.asarray(commands, dtype=float))
    n = commands.shape[0]
    z = np.concatenate([np.asarray(x0, float), np.asarray(a0, float)])
    w = np.asarray(wind, float)
    out = np.empty((n + 1, z.size))
    out[0] = z
    k = 0
    while k < n:
        m = min(CHUNK, n - k)
        F = _step_function(model, m)
        Z = np.asarray(F(z, commands[k:k + m].T, w, dt))
        out[k + 1:k + m + 1] = Z.T
        z = Z[:, -1]
        k += m
    t = dt * np.arange(n + 1)
    return SimResult(t, out[:, :6], out[:, 6:], commands)


@lru_cache(maxsize=32)
def _replay_function(model: ShipModel, n_steps: int) -> ca.Function:
    """x_{k+1} = RK4 step with actuator positions ramping linearly from a0 to a1."""
    na = model.n_act
    x = ca.SX.sym("x", 6)
    a0 = ca.SX.sym("a0", na)
    a1 = ca.SX.sym("a1", na)
    w = ca.SX.sym("w", 2)
    dt = ca.SX.sym("dt")
    am = 0.5 * (a0 + a1)
    k1 = model.f(x, a0, w)
    k2 = model.f(x + dt / 2 * k1, am, w)
    k3 = model.f(x + dt / 2 * k2, am, w)
    k4 = model.f(x + dt * k3, a1, w)
    step = ca.Function("replay_step", [x, a0, a1, w, dt],
                       [x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)]).expand()
    return step.mapaccum("replay", n_steps)


def replay_function(model: ShipModel, n_steps: int) -> ca.Function:
    """(x0, A0 (n_act, n), A1 (n_act, n), w, dt) -> states (6, n): n RK4 steps with
    actuators ramping from A0[:, k] to A1[:, k] in step k (fixed size: fast to reuse)."""
    return _replay_function(model, n_steps)


def replay(model: ShipModel, x0, t_knots: np.ndarray, a_knots: np.ndarray, dt: float,
           wind=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Integrate the planned actuator positions (linear between knots, (N+1, n_act)) exactly
    as planned, with a fine fixed step close to ``dt``. Returns (t (n+1,), states (n+1, 6))."""
    T = float(t_knots[-1])
    n = max(1, int(np.ceil(T / dt)))
    t = np.linspace(0.0, T, n + 1)
    A = np.stack([np.interp(t, t_knots, a_knots[:, j]) for j in range(a_knots.shape[1])], 1)
    out = np.empty((n + 1, 6))
    out[0] = x = np.asarray(x0, float)
    w = np.asarray(wind, float)
    h = T / n
    k = 0
    while k < n:
        m = min(CHUNK, n - k)
        F = _replay_function(model, m)
        Z = np.asarray(F(x, A[k:k + m].T, A[k + 1:k + m + 1].T, w, h))
        out[k + 1:k + m + 1] = Z.T
        x = Z[:, -1]
        k += m
    return t, out
