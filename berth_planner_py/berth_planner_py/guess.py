"""Initial guesses: the paper's linear guess (along the shortest water route when the straight
line crosses land) and the warm start from a previous plan shifted to the request time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .frames import mmg_earth_velocity_to_ship, wrap_angle
from .problem import PlanRequest, SpeedBand
from .ships.model import IPSI, IR, IU, IV, IX, IY
from .surge import surge_actuators


@dataclass
class Guess:
    """Knot values (X (6, N+1) lab order, A (n_act, N+1)), tf [s] and how it was made
    (``linear``/``route``: the linear guess; ``previous``: a plan shifted in time; a
    ``+reassign`` suffix: a failed iterate retried in a re-assigned corridor). ``warm``:
    close to a solution of this same problem (the planner's own last plan, or its
    iterate), so the warm-start solver applies."""

    X: np.ndarray
    A: np.ndarray
    tf: float
    init: str
    warm: bool = False


def _speed_profile(D: np.ndarray, u0: float, band: SpeedBand, L: float) -> np.ndarray:
    """Guessed surge speed against remaining distance D [m]: the middle of the band (or a
    gentle deceleration without it), blended from the start speed over the first ship
    length."""
    if band.enabled:
        lo, hi = band.limits(D, L)
        u = 0.5 * (lo + hi)
    else:
        # without the band: brake over the last 10 ship lengths (VecTwin braking is weak)
        u = np.maximum(0.25, u0) * np.minimum(1.0, np.sqrt(D / (10 * L)))
    s = D[0] - D
    return np.maximum(u + (u0 - u[0]) * np.exp(-s / L), 1e-3)


def linear_guess(
    req: PlanRequest,
    route: np.ndarray,
    N: int,
    neutral: np.ndarray,
    band: SpeedBand,
    L: float,
    tf_bounds: tuple[float, float],
    stop_distance: float,
) -> Guess:
    """States along the route (straight line if it has two points), speed from the band,
    heading blended from the start heading to the route tangent to the goal heading;
    actuators neutral. Knots are uniform in time."""
    seg = np.diff(route, axis=0)
    ds = np.hypot(seg[:, 0], seg[:, 1])
    arc = np.concatenate([[0.0], np.cumsum(ds)])
    total = float(arc[-1])
    s_fine = np.linspace(0.0, max(total - stop_distance, 0.0), 400)
    D = np.maximum(total - s_fine, 1e-3)
    u = _speed_profile(D, max(req.start[IU], 0.0), band, L)
    t_fine = np.concatenate([[0.0], np.cumsum(np.diff(s_fine) / (0.5 * (u[1:] + u[:-1])))])
    tf = float(np.clip(t_fine[-1] if total > 1e-6 else tf_bounds[0], *tf_bounds))
    tk = np.linspace(0.0, tf, N + 1)
    sk = np.interp(tk, t_fine * (tf / max(t_fine[-1], 1e-9)), s_fine)
    sk[-1] = total
    xk = np.interp(sk, arc, route[:, 0])
    yk = np.interp(sk, arc, route[:, 1])
    # heading: tangent of the route, blended with the start/goal headings near the ends
    seg_idx = np.clip(np.searchsorted(arc, sk, side="right") - 1, 0, len(ds) - 1)
    tangent = (
        np.arctan2(seg[seg_idx, 1], seg[seg_idx, 0])
        if total > 1e-6
        else np.full(N + 1, req.goal.psi)
    )
    psi0, psig = req.start[IPSI], req.goal.psi
    w0 = np.exp(-sk / L)
    wg = np.exp(-(total - sk) / L)
    psi = tangent + w0 * wrap_angle(psi0 - tangent) + (1 - w0) * wg * wrap_angle(psig - tangent)
    psi = np.unwrap(psi)
    psi += psi0 - psi[0]
    X = np.zeros((6, N + 1))
    X[IX], X[IY], X[IPSI] = xk, yk, psi
    X[IU] = np.interp(sk, s_fine, u) if total > 1e-6 else 0.0
    X[IU, 0] = req.start[IU]
    X[IU, -1] = 0.0
    X[IR] = np.gradient(psi, tk)
    X[:, 0] = req.start
    A = np.tile(neutral[:, None], (1, N + 1))
    init = "linear" if len(route) == 2 else "route"  # straight line, or a polyline around
    return Guess(X, A, tf, init)


def hold_guess(req: PlanRequest, N: int, tf: float, neutral: np.ndarray) -> Guess:
    """Station keeping over ``tf`` [s]: from the start to the docking pose along a
    smoothstep in time (at rest at both ends of the blend), heading on the start's branch;
    body velocities from the blend's rates; actuators neutral."""
    g = req.goal
    x0 = np.asarray(req.start, float)
    psi_g = g.psi + np.round((x0[IPSI] - g.psi) / (2 * np.pi)) * 2 * np.pi
    t = np.linspace(0.0, tf, N + 1)
    tau = t / tf
    w, dw = 3 * tau**2 - 2 * tau**3, (6 * tau - 6 * tau**2) / tf
    X = np.zeros((6, N + 1))
    X[IX] = x0[IX] + w * (g.x - x0[IX])
    X[IY] = x0[IY] + w * (g.y - x0[IY])
    X[IPSI] = x0[IPSI] + w * (psi_g - x0[IPSI])
    dx, dy = dw * (g.x - x0[IX]), dw * (g.y - x0[IY])
    X[IU], X[IV] = mmg_earth_velocity_to_ship(dx, dy, X[IPSI])
    X[IR] = dw * (psi_g - x0[IPSI])
    X[:, 0] = x0
    A = np.tile(neutral[:, None], (1, N + 1))
    return Guess(X, A, tf, "hold")


def shifted_guess(
    prev_t: np.ndarray,
    prev_X: np.ndarray,
    prev_A: np.ndarray,
    dt: float,
    req: PlanRequest,
    a0: np.ndarray,
    tf_bounds: tuple[float, float],
) -> Guess:
    """The previous plan (knot times prev_t from its own stamp) shifted by dt [s] to the new
    request time, re-sampled on a uniform grid; knot 0 replaced by the current state."""
    N = prev_X.shape[1] - 1
    tf_prev = float(prev_t[-1])
    tf = float(np.clip(tf_prev - dt, *tf_bounds))
    tk = dt + np.linspace(0.0, tf, N + 1)
    X = np.stack([np.interp(tk, prev_t, prev_X[i]) for i in range(6)])
    A = np.stack([np.interp(tk, prev_t, prev_A[i]) for i in range(prev_A.shape[0])])
    # keep the heading branch of the current state
    X[IPSI] += np.round((req.start[IPSI] - X[IPSI, 0]) / (2 * np.pi)) * 2 * np.pi
    X[:, 0] = req.start
    A[:, 0] = a0
    return Guess(X, A, tf, "previous")


def surge_balanced_actuators(model, limits, X: np.ndarray, tf: float, wind) -> np.ndarray:
    """Actuator guess (n_act, N+1) whose surge force matches the guessed surge acceleration
    at every knot (``surge.surge_actuators``); at rest at the end: hover (ship A) or the
    propeller stopped (ship B)."""
    N = X.shape[1] - 1
    m = model.masses
    udot = np.gradient(X[IU], np.linspace(0.0, tf, N + 1))
    need = (m["m"] + m["mx"]) * udot
    need[-1] = 0.0
    return surge_actuators(model, limits, X, need, wind)
