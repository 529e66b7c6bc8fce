"""Initial guesses: the paper's linear guess (along the shortest water route when the straight
line crosses land), the astern-first guess for a start that must back out before it turns,
and the warm start from a previous plan shifted to the request time."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import shapely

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


#: Room [ship lengths] a ship backing out needs before it turns: the radius of a circle
#: tangent to the route that must lie in the water. Ship B's steady turn at full rudder
#: (35 deg, 10 rps: 0.187 m/s at 2.33 deg/s, docs/results/fidelity_shipB.md) has a radius
#: of 4.6 m = 1.5 L.
TURN_ROOM_L = 1.5
#: Speed astern of the astern-first guess, as a Froude number u / sqrt(g L) (0.08 m/s for
#: a 3 m model).
ASTERN_FROUDE = 0.015


def room_to_turn(water: shapely.Polygon, route: np.ndarray, radius: float, step: float) -> float:
    """Arc length [m] along ``route`` (k, 2) of the first point, sampled every ``step`` [m],
    at which a circle of ``radius`` [m] tangent to the route lies in the ``water``
    (shapely polygon), on either side; the route's length when there is none."""
    seg = np.diff(route, axis=0)
    ds = np.hypot(seg[:, 0], seg[:, 1])
    arc = np.concatenate([[0.0], np.cumsum(ds)])
    s = np.arange(0.0, arc[-1], step)
    i = np.clip(np.searchsorted(arc, s, side="right") - 1, 0, len(ds) - 1)
    t = seg[i] / np.maximum(ds[i], 1e-12)[:, None]
    p = np.stack([np.interp(s, arc, route[:, 0]), np.interp(s, arc, route[:, 1])], axis=1)
    normal = np.stack([-t[:, 1], t[:, 0]], axis=1)
    ok = np.zeros(len(s), bool)
    for side in (1.0, -1.0):
        c = shapely.points(p + side * radius * normal)
        ok |= shapely.contains(water, c) & (shapely.distance(water.boundary, c) >= radius)
    return float(s[np.argmax(ok)]) if ok.any() else float(arc[-1])


def astern_guess(
    req: PlanRequest,
    water: shapely.Polygon,
    route: np.ndarray,
    N: int,
    neutral: np.ndarray,
    band: SpeedBand,
    L: float,
    tf_bounds: tuple[float, float],
    stop_distance: float,
    route_from: Callable[[np.ndarray], np.ndarray],
) -> Guess:
    """For a start whose bow points away from its route (a ship in a slip, bow in): stern
    first along ``route`` to the first point with room to turn (``room_to_turn``, radius
    TURN_ROOM_L ship lengths; at most 60 % of the route), at ASTERN_FROUDE and at rest at
    the turn, the heading blended from the start's to the route's reversed tangent over a
    ship length; from there the linear guess along ``route_from(state)`` (the guide route
    from the turning point). Knots are uniform in time; actuators neutral."""
    x0 = np.asarray(req.start, float)
    seg = np.diff(route, axis=0)
    ds = np.hypot(seg[:, 0], seg[:, 1])
    keep = ds > 1e-9
    route = np.vstack([route[:1], route[1:][keep]])
    seg, ds = seg[keep], ds[keep]
    arc = np.concatenate([[0.0], np.cumsum(ds)])
    turn = room_to_turn(water, route, TURN_ROOM_L * L, 0.1 * L)
    turn = float(np.clip(turn, 0.5 * L, 0.6 * arc[-1]))
    s = np.linspace(0.0, turn, 100)
    i = np.clip(np.searchsorted(arc, s, side="right") - 1, 0, len(ds) - 1)
    back = np.arctan2(seg[i, 1], seg[i, 0]) + np.pi  # stern first: reversed tangent
    psi = back + np.exp(-s / L) * wrap_angle(x0[IPSI] - back)
    psi = np.unwrap(psi)
    psi += x0[IPSI] - psi[0]
    u_back = ASTERN_FROUDE * np.sqrt(9.81 * L)
    ramp = np.minimum(1.0, np.minimum(s, turn - s) / (0.5 * L))
    u = -np.maximum(u_back * ramp, 0.1 * u_back)
    first = np.zeros((6, len(s)))
    first[IX], first[IY] = np.interp(s, arc, route[:, 0]), np.interp(s, arc, route[:, 1])
    first[IPSI], first[IU] = psi, u
    first[IU, 0] = x0[IU]
    mean = np.maximum(0.5 * (np.abs(first[IU, 1:]) + np.abs(first[IU, :-1])), 1e-3)
    t = np.concatenate([[0.0], np.cumsum(np.diff(s) / mean)])
    turned = first[:, -1].copy()
    turned[IU] = 0.0
    rest_req = replace(req, start=tuple(turned))
    fine = 200
    rest = linear_guess(
        rest_req, route_from(turned), fine, neutral, band, L, tf_bounds, stop_distance
    )
    T = np.concatenate([t, t[-1] + np.linspace(0.0, rest.tf, fine + 1)[1:]])
    states = np.concatenate([first, rest.X[:, 1:]], axis=1)
    tf = float(np.clip(T[-1], *tf_bounds))
    tk = np.linspace(0.0, tf, N + 1)
    X = np.stack([np.interp(tk * (T[-1] / tf), T, states[k]) for k in range(6)])
    X[IR] = np.gradient(X[IPSI], tk)
    X[:, 0] = x0
    A = np.tile(neutral[:, None], (1, N + 1))
    return Guess(X, A, tf, "astern")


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
