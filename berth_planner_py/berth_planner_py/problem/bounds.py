"""Bounds of one request: decision-variable bounds, and the constraint bounds that depend
on the start (recovery allowances for a start outside the band or near the quay).

See docs/nlp.md, "Recovery allowances" and "Speed band".
"""

from __future__ import annotations

import math

import numpy as np

from ..ships.model import IPSI, IR, IU, IV, IX, IY
from .layout import BAND_SCALE, ConstraintLayout, VariableLayout
from .options import PlannerOptions
from .request import PlanRequest

#: Planning margin below the band's upper limit, as a fraction of that limit: a
#: minimum-time plan rides the limit, and a ship tracking it with lagged actuators and model
#: error would leave the band.
BAND_MARGIN = 0.03
#: A start above the band's upper limit (after a disturbance) must be back inside within
#: this time [s]; the allowed excess decreases linearly from the start's own excess.
BAND_RECOVERY_TIME = 15.0


def band_allowance(excess0: float, t, margin=0.0):
    """Allowed u - u_max [m/s] at times ``t`` [s] after the start when the start is
    ``excess0`` above the band: linear recovery from max(excess0, 0) down to -margin [m/s,
    scalar or per time] (numpy)."""
    ramp = np.maximum(0.0, 1.0 - np.asarray(t, float) / BAND_RECOVERY_TIME)
    margin = np.asarray(margin, float)
    return np.maximum(excess0 + margin, 0.0) * ramp - margin


#: A ship whose bow points more than this [rad] away from the bearing of its berth point,
#: or a ship below the band that must turn more than this to its docking heading, turns
#: round before its approach (docs/nlp.md, "Speed band").
TURN_ROUND_ANGLE = math.radians(90.0)


def turns_round(start, goal, band, L: float) -> bool:
    """Whether a plan from ``start`` (lab order) to ``goal`` (DockingPose) begins by turning
    round: the bow points more than TURN_ROUND_ANGLE away from the bearing of the berth
    point, or the ship is below the lower limit of ``band`` (SpeedBand; ship length ``L``
    [m]) and its heading is more than TURN_ROUND_ANGLE away from the docking heading (a
    ship getting under way, e.g. bow out of a slip whose berth lies behind the pier). The
    band's lower limit (keep way on) does not hold for such a plan: it describes an
    approach, and a ship turning round in the basin is not on one yet. The upper limit
    still does."""
    bearing = math.atan2(goal.y - start[IY], goal.x - start[IX])
    if abs(math.remainder(start[IPSI] - bearing, 2.0 * math.pi)) > TURN_ROUND_ANGLE:
        return True
    lo = band.limits(math.hypot(goal.x - start[IX], goal.y - start[IY]), L)[0]
    to_dock = abs(math.remainder(start[IPSI] - goal.psi, 2.0 * math.pi))
    return bool(start[IU] < lo and to_dock > TURN_ROUND_ANGLE)


#: A start whose ship domain reaches over land (a gust or a tracking error near the quay;
#: the hull itself must be in the water) may exceed by that much plus
#: DOMAIN_RECOVERY_SLACK [m] (a ship drifting toward the quay needs time to stop) for the
#: first DOMAIN_RECOVERY_HOLD s, and by linearly less down to zero at DOMAIN_RECOVERY_TIME
#: s. Without it, a domain outside the water at the start makes every replan infeasible and
#: the ship keeps following an old plan toward the quay.
DOMAIN_RECOVERY_SLACK = 0.05
DOMAIN_RECOVERY_HOLD = 5.0
DOMAIN_RECOVERY_TIME = 25.0


def domain_allowance(excess0: float, t):
    """Allowed excess [m] of the ship domain over the water's edge at times ``t`` [s] after
    the start, for a start that exceeds by ``excess0`` [m] (0 when the start is inside)."""
    if excess0 <= 0.0:
        return np.zeros_like(np.asarray(t, float))
    t = np.asarray(t, float)
    ramp = np.clip(
        (DOMAIN_RECOVERY_TIME - t) / (DOMAIN_RECOVERY_TIME - DOMAIN_RECOVERY_HOLD), 0.0, 1.0
    )
    return (excess0 + DOMAIN_RECOVERY_SLACK) * ramp


#: Box of the states (lab order x, u, y, v, psi, r) around the water's bounding box [m],
#: the low-speed model's speeds [m/s, rad/s], and +-2 turns of heading from the start.
POSITION_PAD = 5.0
SPEED_BOX = ((-0.3, 1.5), (-0.5, 0.5), (-0.3, 0.3))  # u, v [m/s], r [rad/s]
HEADING_TURNS = 4 * np.pi


def variable_bounds(
    layout: VariableLayout,
    req: PlanRequest,
    water_bounds: tuple[float, float, float, float],
    limits,
    a0: np.ndarray,
    tf_bounds: tuple[float, float],
    options: PlannerOptions,
    heading: tuple[float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(lbx, ubx), scaled: the start state and start actuators ``a0`` fixed, the end at
    rest within the goal tolerance, actuators inside their limits (fixed ones at their
    value), tf inside ``tf_bounds`` [s], every heading after the start inside ``heading``
    [rad] (None: +-``HEADING_TURNS`` about the start's). ``limits``: the ship's
    ``ActuatorLimits`` (the request's lost actuators are pinned at neutral)."""
    limits = limits.pinned(req.lost_actuators)
    N = layout.N
    x0 = np.array(req.start)
    xmin, ymin, xmax, ymax = water_bounds
    (u_lo, u_hi), (v_lo, v_hi), (r_lo, r_hi) = SPEED_BOX
    pad, turns = POSITION_PAD, HEADING_TURNS
    lo = np.array([xmin - pad, u_lo, ymin - pad, v_lo, x0[IPSI] - turns, r_lo])
    hi = np.array([xmax + pad, u_hi, ymax + pad, v_hi, x0[IPSI] + turns, r_hi])
    Xlo = np.tile(lo[:, None], (1, N + 1))
    Xhi = np.tile(hi[:, None], (1, N + 1))
    if heading is not None:
        Xlo[IPSI], Xhi[IPSI] = heading
    Xlo[:, 0] = Xhi[:, 0] = x0
    tol = options.goal_tolerance
    for i, v in ((IU, tol.speed), (IV, tol.speed), (IR, tol.yaw_rate)):
        Xlo[i, N], Xhi[i, N] = -v, v
    Alo = np.tile(limits.lo[:, None], (1, N + 1))
    Ahi = np.tile(limits.hi[:, None], (1, N + 1))
    for i, f in enumerate(limits.fixed):
        if f is not None:
            Alo[i], Ahi[i] = f, f
    Alo[:, 0] = Ahi[:, 0] = a0
    return layout.pack(Xlo, Alo, tf_bounds[0]), layout.pack(Xhi, Ahi, tf_bounds[1])


def constraint_upper_bounds(
    layout: ConstraintLayout,
    S: int,
    m: int,
    req: PlanRequest,
    band,
    L: float,
    tf: float,
    X: np.ndarray,
    excess: float = 0.0,
) -> np.ndarray:
    """Upper bounds of g for this request: the band's upper limit lowered by the planning
    margin (``BAND_MARGIN`` of the limit along the trajectory X (6, N+1) over [0, tf] [s],
    the guess or the solution); both band limits relaxed near the start when the ship
    starts outside the band; the ship domain allowed ``excess`` [m] past the water near
    the start (``domain_allowance``) when the start's domain is already past it. ``S``
    collision samples of ``m`` half-planes; ``band``: the ``SpeedBand``; ``L`` [m]."""
    ubg = layout.ubg.copy()
    if excess > 0.0 and "collision" in layout:
        ts = tf * np.arange(S) / (S - 1)  # sample-major, m half-planes each
        ubg[layout["collision"].rows] = np.repeat(domain_allowance(excess, ts), m)
    if "speed_band" not in layout:
        return ubg
    a = layout["speed_band"].start
    s, g = req.start, req.goal
    lo0, hi0 = band.limits(math.hypot(s[IX] - g.x, s[IY] - g.y), L)
    t = tf * np.arange(1, S) / (S - 1)  # times of the band samples
    tk = np.linspace(0.0, tf, X.shape[1])
    D = np.hypot(np.interp(t, tk, X[IX]) - g.x, np.interp(t, tk, X[IY]) - g.y)
    margin = BAND_MARGIN * band.limits(D, L)[1]
    ubg[a : a + 2 * (S - 1) : 2] = BAND_SCALE * band_allowance(s[IU] - hi0, t, margin)
    if turns_round(s, g, band, L):
        ubg[a + 1 : a + 2 * (S - 1) : 2] = np.inf
    else:
        ubg[a + 1 : a + 2 * (S - 1) : 2] = BAND_SCALE * band_allowance(lo0 - s[IU], t)
    return ubg


def start_domain_excess(domain_f, params, start, P: np.ndarray, tf: float) -> float:
    """How far [m] the start's ship domain reaches past the free regions of the collision
    samples of the first DOMAIN_RECOVERY_HOLD s (of a plan lasting ``tf`` [s]; 0 when
    inside, or without collision samples, ``domain_f`` None): the recovery allowance of
    this request. ``domain_f``: one sample's domain constraints (the transcription's);
    ``params``: the ParameterLayout of P."""
    if domain_f is None:
        return 0.0
    normals, offsets = params.halfplanes(P)
    S = params.S
    n = int(np.clip(DOMAIN_RECOVERY_HOLD / (tf / (S - 1)), 1, S - 1))
    x0 = np.array(start)
    g = [
        np.asarray(domain_f(x0, normals[:, 2 * s : 2 * s + 2], offsets[:, s])).ravel()
        for s in range(1, n + 1)
    ]
    return max(float(np.max(g)), 0.0)
