"""The published low-speed MMG model of ships A and B, piecewise and unsmoothed, in plain
Python: the reference the smoothed CasADi model (``ships/``) is measured against
(docs/fidelity.md).

This is the one place where the model's formulas are written a second time, on purpose:
every ``if`` of the published model is an ``if`` here, every clip a clip, every ``|x|`` an
``abs``; nothing is shared with ``ships/`` except the coefficient data and the Fujiwara
regression of the wind coefficients (a table, not a branch). Sources of the formulas:
docs/ship_model.md and the lab's open simulator (NAOE-5thLab/mmg-1p1r-simulator, the Esso
Osaka Fortran module, read for ship B's propeller quadrants and rudder inflow).

Each branch is taken through :meth:`Branches.side`, which also records how close the
point is to that switching surface, so the report can tell the points near a switch
(inside its band) from the rest. Units: SI, angles in rad, revolutions in rps; state in
the ship frame at midship (u, v [m/s], r [rad/s]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..ships.model import FORCE_NAMES

G = 9.80665  # m/s^2

#: Half-widths of the bands around the switching surfaces, in the switching quantity's
#: own unit. A point within one of its component's bands is "inside the bands"
#: (docs/fidelity.md, "Bands"). Fixed numbers, not multiples of the smoothing widths, so
#: that a wider smoothing shows as a larger error outside the bands.
BANDS = {
    "u": 0.05,  # m/s: wake, thrust deduction and K_T branch, |u| and drift angle at u = 0
    "v": 0.01,  # m/s: sign of v (VecTwin drift angle)
    "v_rudder": 0.01,  # m/s: sign of v + x_R r (ship B's gamma_P / gamma_N)
    "r": 0.005,  # rad/s: sign of r (VecTwin yaw flow straightening)
    "n": 1.0,  # rps: propeller ahead/astern, and J_s undefined at n = 0
    "n_bt": 1.0,  # rps: bow thruster's sign
    "u_max": 0.03,  # m/s: bow thruster cut-off
    "angle": 0.035,  # rad (2 deg): VecTwin angle selectors, C_N switch
    "clip": 0.03,  # dimensionless: clips of 1 - w, 1 - t, a_H, x'_H, slip, gamma, lambda
    "js": 0.03,  # advance ratio: ship B's reverse-thrust and side-force pieces
    "kt": 0.02,  # K_T: ship B's rudder inflow at K_T = 0
    "inflow": 0.02,  # m/s: sign of ship B's astern inflow (S, u1)
}


@dataclass
class Branches:
    """Records, per model part, whether any switch it passed lies within its band."""

    near: dict[str, bool] = field(default_factory=dict)

    def side(self, part: str, kind: str, value: float) -> bool:
        """``value >= 0``; marks ``part`` as near a switch when |value| < BANDS[kind]."""
        if abs(value) < BANDS[kind]:
            self.near[part] = True
        else:
            self.near.setdefault(part, False)
        return value >= 0.0

    def clip(self, part: str, x: float, lo: float, hi: float) -> float:
        """``x`` clipped to [lo, hi], the corners recorded as switches."""
        self.side(part, "clip", x - lo)
        self.side(part, "clip", hi - x)
        return min(max(x, lo), hi)


def _poly(c, x: float) -> float:
    return sum(float(ck) * x**k for k, ck in enumerate(c))


def _sgn(x: float) -> float:
    return 1.0 if x >= 0.0 else -1.0


# ----------------------------------------------------------------------------- hull
def crossflow(v: float, rL: float, C: float, moment: bool) -> float:
    """int_{-1/2}^{1/2} |v + C rL xi| (v + C rL xi) (xi if moment) dxi, by a 2000-panel
    trapezoid rule (the published code uses 200 panels)."""
    xi = np.linspace(-0.5, 0.5, 2001)
    s = v + C * rL * xi
    f = np.abs(s) * s * (xi if moment else 1.0)
    return float(np.sum((f[1:] + f[:-1]) * 0.5) / 2000.0)


def hull(p: dict, u: float, v: float, r: float, br: Branches) -> tuple[float, float, float]:
    """(X_H, Y_H, N_H) [N, N, N m], Yoshimura's low-speed hull model as the lab writes it."""
    pr, h = p["principal"], p["hull"]
    L, d, rho = pr["L"], pr["d"], pr["rho"]
    q = 0.5 * rho * L * d
    U = math.hypot(u, v)
    br.side("hull", "u", u)
    beta = abs(math.atan2(v, u)) if U > 0 else 0.0
    IY = crossflow(v, r * L, h["CrY"], False)
    IN = crossflow(v, r * L, h["CrN"], True)
    X = q * ((h["X0F"] + (h["X0A"] - h["X0F"]) * beta / math.pi) * u * U + h["Xvr"] * v * r * L)
    Y = q * (h["Yv"] * v * abs(u) + h["Yr"] * r * L * u - h["CD"] * IY)
    N = q * L * (h["Nv"] * v * u + h["Nr"] * r * L * abs(u) - h["CD"] * IN)
    return X, Y, N


# ------------------------------------------------------------------------ propellers
def _sway_slip(p: dict, u: float, v: float, r: float, sign: float) -> float:
    U = math.hypot(u, v)
    if U < 1e-5:  # the published guard
        return 0.0
    return v / U + sign * p["propeller"]["xP_nd"] * r * p["principal"]["L"] / U


def propeller_takaoki(p: dict, u: float, v: float, r: float, n: float, br: Branches) -> dict:
    """Ship A's propeller (ahead revolutions only): X_P and what the rudders need."""
    pp, rho = p["propeller"], p["principal"]["rho"]
    D = pp["D"]
    sP = _sway_slip(p, u, v, r, pp["sP_sign"])
    br.side("propeller", "n", n)
    Js = u / (n * D) if n != 0.0 else 0.0
    a, b, c, dd = pp["wake"], pp["wake_sway"], pp["thrust_deduction"], pp["thrust_deduction_sway"]
    wP = 1.0 - _poly(a, Js) - b[0] * (b[1] * sP + (sP + b[2] * sP * abs(sP)) ** 2)
    ahead = br.side("propeller", "u", u) and u > 0.0
    omw = br.clip("propeller", 1.0 - wP, 1e-3, 1.0) if ahead else 1.0
    J = Js * omw
    tP = 1.0 - _poly(c, J) - dd[0] * (dd[1] * sP + (sP + dd[2] * sP * abs(sP)) ** 2)
    omt = br.clip("propeller", 1.0 - tP, 1e-3, 1.0) if ahead else 1.0
    KT = _poly(pp["KT"] if J >= 0.0 else pp["KT_2nd"], J)
    X = rho * D**4 * n * n * omt * KT
    return {"X": X, "Y": 0.0, "N": 0.0, "KT": KT, "KTn2": KT * n * n, "omw": omw, "J": J}


def propeller_esso(p: dict, u: float, v: float, r: float, n: float, br: Branches) -> dict:
    """Ship B's propeller in all four quadrants (the published Esso Osaka branches)."""
    pr, pp = p["principal"], p["propeller"]
    rho, L, d, D = pr["rho"], pr["L"], pr["d"], pp["D"]
    P = pp["pitch_ratio"] * D
    sP = _sway_slip(p, u, v, r, +1.0)
    wP = pp["wP0"] - pp["tau"] * abs(sP) - pp["CP_nd"] * sP * sP
    ahead_u = br.side("propeller", "u", u) and u > 0.0
    omw = br.clip("propeller", 1.0 - wP, 1e-3, 1.0) if ahead_u else 1.0
    A, B, k = pp["A"], pp["B"], pp["KT"]
    tP = pp["tP"]
    if br.side("propeller", "n", n):
        Js = u / (D * n) if n != 0.0 else 1e4
        J = Js * omw if u >= 0.0 else Js
        KT = _poly(k, J) if n != 0.0 else 0.0
        X = rho * D**4 * n * n * (1.0 - tP) * KT
        Y = Nm = 0.0
        if u < 0.0:  # second quadrant: Seiun-maru side force
            Y = 0.5 * rho * L * d * (n * P) ** 2 * (A[5] * Js**2 + A[6] * Js + A[7])
            Nm = 0.5 * rho * L**2 * d * (n * P) ** 2 * (B[5] * Js**2 + B[6] * Js + B[7])
        return {"X": X, "Y": Y, "N": Nm, "KT": KT, "KTn2": KT * n * n, "omw": omw, "J": J}
    Js = u / (D * n)
    J = Js * omw if u >= 0.0 else Js
    br.side("propeller", "js", Js - pp["C10"])
    KT = pp["C6"] + pp["C7"] * Js if Js >= pp["C10"] else pp["C3"]
    X = rho * n * n * D**4 * KT
    lo, hi = -0.35, -0.06  # the published J_s limits of the middle piece
    br.side("propeller", "js", Js - lo)
    br.side("propeller", "js", Js - hi)
    if lo <= Js <= hi:
        cY, cN = A[0] + A[1] * Js, B[0] + B[1] * Js
    elif Js < lo:
        cY, cN = A[2] + A[3] * Js, B[2] + B[3] * Js
    else:
        cY, cN = A[4], B[4]
    q = 0.5 * rho * d * (n * D) ** 2
    return {
        "X": X,
        "Y": q * L * cY,
        "N": q * L * L * cN,
        "KT": KT,
        "KTn2": KT * n * n,
        "omw": omw,
        "J": J,
    }


# --------------------------------------------------------------------------- rudders
def _jet_inflow(eps: float, eta: float, kappa: float, uP: float, KTn2: float, D: float) -> float:
    """Yoshimura's low-speed propeller-accelerated inflow u_R [m/s] (K_T n^2 > 0)."""
    jet = math.sqrt(uP * uP + 8.0 * max(KTn2, 0.0) * D * D / math.pi)
    return eps * math.sqrt(eta * (uP + kappa * (jet - uP)) ** 2 + (1.0 - eta) * uP * uP)


def single_rudder(p: dict, u, v, r, delta, n, prop: dict, br: Branches) -> tuple:
    """Ship B's rudder (X_R, Y_R, N_R): Yoshimura's inflow where the propeller pushes
    (n >= 0, K_T > 0), else Kitagawa's (u_R = u going astern)."""
    pr, rr = p["principal"], p["rudder"]
    rho, L, D = pr["rho"], pr["L"], p["propeller"]["D"]
    eta = D / math.sqrt(rr["A_R"] * rr["aspect"])
    fa = 6.13 * rr["aspect"] / (2.25 + rr["aspect"])
    eps = rr["epsilon"]
    omw, KT = prop["omw"], prop["KT"]
    uP = u * omw
    if br.side("rudder", "n", n) and br.side("rudder", "kt", KT) and KT > 0.0:
        uR = _jet_inflow(eps, eta, rr["k_x"] / eps, uP, prop["KTn2"], D)
    elif not br.side("rudder", "u", u):
        uR = u
    else:
        u1 = u * eps * omw + n * D * rr["k_xrev"] * math.sqrt(8.0 * abs(KT) / math.pi)
        u2 = u * eps * omw
        br.side("rudder", "inflow", u1)
        S = eta * _sgn(u1) * u1 * u1 + (1.0 - eta) * u2 * u2 + rr["C_PR"] * u * u
        br.side("rudder", "inflow", _sgn(S) * math.sqrt(abs(S)))
        uR = _sgn(S) * math.sqrt(abs(S))
    xR = rr["x_R"]
    g = rr["gamma_P"] if br.side("rudder", "v_rudder", v + xR * r) else rr["gamma_N"]
    vR = -g * (v + rr["lR_nd"] * L * r)
    FN = 0.5 * rho * rr["A_R"] * fa * (uR * uR + vR * vR) * math.sin(delta - math.atan2(vR, uR))
    xH = rr["xH_nd"] * L
    c, s = math.cos(delta), math.sin(delta)
    return -(1.0 - rr["t_R"]) * FN * s, -(1.0 + rr["a_H"]) * FN * c, -(xR + rr["a_H"] * xH) * FN * c


def _kang_cn(alpha: float, rr: dict, br: Branches) -> float:
    if br.side("rudder", "angle", rr["CN_switch"] - abs(alpha)):
        return rr["CN_slope"] * math.sin(alpha)
    q = rr["CN_quad"]
    return _sgn(alpha) * (q[0] + q[1] * abs(alpha) + q[2] * alpha * alpha)


def _outboard_factor(d1: float, outboard: bool, br: Branches) -> float:
    """|cos delta_i1| for a blade swung outboard of its neutral angle, else 1."""
    if not outboard:
        return 1.0
    br.side("rudder", "angle", math.cos(d1))  # the kink of |cos| at 90 deg
    return abs(math.cos(d1))


def vectwin(p: dict, u, v, r, dP, dS, n, prop: dict, br: Branches) -> tuple:
    """Ship A's VecTwin pair (X_R, Y_R, N_R), docs/ship_model.md "VecTwin pair" steps 1-13."""
    pr, rr = p["principal"], p["rudder"]
    rho, L, D = pr["rho"], pr["L"], p["propeller"]["D"]
    Pp = p["propeller"]["pitch_ratio"] * D
    omw, J = prop["omw"], prop["J"]
    uP = u * omw
    br.side("rudder", "n", n)
    s = br.clip("rudder", 1.0 - uP / (n * Pp), 0.0, 1.2) if n != 0.0 else 1.0
    tR = _poly(rr["e"], J)
    aH = br.clip("rudder", _poly(rr["f"], J), *rr["f_clip"])
    xH = br.clip("rudder", _poly(rr["g"], J), *rr["g_clip"]) * L
    dS1 = dS - _poly(rr["neutral_S"], s)
    dP1 = dP - _poly(rr["neutral_P"], s)
    fS = _outboard_factor(dS1, br.side("rudder", "angle", dS1) and dS1 > 0.0, br)
    fP = _outboard_factor(dP1, not br.side("rudder", "angle", dP1), br)
    dS2 = dS1 - (_poly(rr["ds"], s) * dP + _poly(rr["es"], s) * dP * dP) * fS
    dP2 = dP1 - (_poly(rr["dp"], s) * dS + _poly(rr["ep"], s) * dS * dS) * fP
    eta = D / math.sqrt(rr["A_R"] * rr["aspect"])
    babs = abs(math.atan2(-v, u)) if math.hypot(u, v) > 0 else 0.0
    beta_pos = br.side("rudder", "v", -v)
    r_pos = br.side("rudder", "r", r)
    sides = (
        (dS, dS2, rr["wake_S"], rr["R_S"], (0.8, 0.8, 0.8, 1.0), rr["C_S"], +1.0, "s"),
        (dP, dP2, rr["wake_P"], rr["R_P"], (1.0, 0.8, 0.8, 0.8), rr["C_P"], -1.0, "p"),
    )
    FN = []
    for delta, d2, wake, R, clips, C, out_sign, k in sides:
        eps = _poly(wake, delta) / omw
        uRs = _jet_inflow(eps, eta, rr["k_x"] / eps, uP, prop["KTn2"], D)
        neg = not br.side("rudder", "angle", d2) or (d2 == 0.0 and k == "p")
        idx = (0 if neg else 2) if beta_pos else (1 if neg else 3)
        gk = R[4 * idx] + R[4 * idx + 1] * babs + (R[4 * idx + 2] + R[4 * idx + 3] * babs) * d2
        gam = br.clip("rudder", gk * babs, 0.0, clips[idx])
        lR = rr["x_R"] * C[(1 if neg else 0) if r_pos else (3 if neg else 2)]
        lam = 1.0
        if br.side("rudder", "angle", out_sign * d2) and out_sign * d2 > 0.0:
            g_, h_, k_ = (rr["g" + k], rr["h" + k], rr["k" + k])
            lam_out = _poly(g_, s) + _poly(h_, s) * d2 + _poly(k_, s) * d2 * d2
            br.side("rudder", "clip", 1.0 - lam_out)
            lam = min(1.0, lam_out)
        uR = lam * uRs
        vR = -gam * v - lR * r
        alpha = d2 - math.atan2(vR, uR)
        FN.append(0.5 * rho * rr["A_R"] * _kang_cn(alpha, rr, br) * (uR * uR + vR * vR))
    FS, FP = FN
    sx = FS * math.sin(dS) + FP * math.sin(dP)
    cy = FS * math.cos(dS) + FP * math.cos(dP)
    return -(1.0 - tR) * sx, -(1.0 + aH) * cy, -(rr["x_R"] + aH * xH) * cy


# ---------------------------------------------------------------- thruster and wind
def bow_thruster(p: dict, u: float, n_bt: float, br: Branches) -> tuple[float, float]:
    """(Y_BT, N_BT): K_pos or K_neg by the sign of n_BT, no force above u_max."""
    bt, pr = p["bow_thruster"], p["principal"]
    K = bt["K_pos"] if br.side("thruster", "n_bt", n_bt) else bt["K_neg"]
    if not br.side("thruster", "u_max", bt["u_max"] - abs(u)):
        return 0.0, 0.0
    T = pr["rho"] * bt["D"] ** 4 * n_bt * n_bt * K
    Fn = abs(u) / math.sqrt(G * pr["L"])
    return (1.0 + _poly(bt["aY"], Fn)) * T, (1.0 + _poly(bt["aN"], Fn)) * T * bt["x"]


def wind(p: dict, coeffs: dict, u, v, psi, U_T, psi_T) -> tuple[float, float, float]:
    """(X_A, Y_A, N_A), Fujiwara et al. 1998 at the apparent wind angle (clockwise)."""
    w, L = p["wind"], p["principal"]["L"]
    uA = -U_T * math.cos(psi_T - psi) - u
    vA = -U_T * math.sin(psi_T - psi) - v
    g = math.atan2(-vA, -uA)
    q = 0.5 * w["rho_air"] * (uA * uA + vA * vA)
    k = coeffs
    cx = k["XX0"] + k["XX1"] * math.cos(g) + k["XX3"] * math.cos(3 * g) + k["XX5"] * math.cos(5 * g)
    cy = k["YY1"] * math.sin(g) + k["YY3"] * math.sin(3 * g) + k["YY5"] * math.sin(5 * g)
    cn = k["NN1"] * math.sin(g) + k["NN2"] * math.sin(2 * g) + k["NN3"] * math.sin(3 * g)
    return q * w["A_T"] * cx, -q * w["A_L"] * cy, -q * w["A_L"] * L * cn


# ------------------------------------------------------------------------- the ship
def forces(model, x, a, wind_env) -> tuple[dict[str, float], dict[str, bool]]:
    """All components of FORCE_NAMES at state x = [x0, u, y0, v, psi, r], actuators a (the
    model's order) and wind (U_T, psi_T) in still water, and for each model part whether
    the point lies within a band of one of its switches."""
    p = model.params.data
    if model.params.froude_ratio != 1.0:
        raise ValueError("ship: the reference model is written for the ships' own scale")
    u, v, psi, r = (float(x[i]) for i in (1, 3, 4, 5))
    act = dict(zip(model.actuator_names, (float(ai) for ai in a), strict=True))
    br = Branches()
    out = dict.fromkeys(FORCE_NAMES, 0.0)
    out["X_H"], out["Y_H"], out["N_H"] = hull(p, u, v, r, br)
    n = act["n_prop"]
    if p["propeller"]["model"] == "takaoki":
        prop = propeller_takaoki(p, u, v, r, n, br)
    else:
        prop = propeller_esso(p, u, v, r, n, br)
    out["X_P"], out["Y_P"], out["N_P"] = prop["X"], prop["Y"], prop["N"]
    if model.params.rudder_model == "vectwin":
        R = vectwin(p, u, v, r, act["delta_port"], act["delta_stbd"], n, prop, br)
        out["Y_BT"], out["N_BT"] = bow_thruster(p, u, act["n_bt"], br)
    else:
        R = single_rudder(p, u, v, r, act["delta"], n, prop, br)
    out["X_R"], out["Y_R"], out["N_R"] = R
    out["X_A"], out["Y_A"], out["N_A"] = wind(
        p, model.wind_coeffs, u, v, psi, float(wind_env[0]), float(wind_env[1])
    )
    near = dict(br.near)
    near["rudder"] = near.get("rudder", False) or near.get("propeller", False)
    return out, near
