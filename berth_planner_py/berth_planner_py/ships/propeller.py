"""Propeller forces (docs/ship_model.md, "Propeller").

Forces are written with n² K_T(J) expanded into n², n·u and u² terms where the published
model is a polynomial in J, so they stay finite and smooth through n = 0.
"""

from __future__ import annotations

from .smooth import EPS_CLIP, W_JS, W_REV, W_SURGE, blend, sabs, sclip, sigmoid, smax, smin

#: Regularisation of J_s = u n / (D (n² + EPS_N²)) near n = 0 [rps].
EPS_N = 0.1
#: Blend centres across u = 0 [m/s]: the published model uses "no wake, no thrust deduction"
#: for u <= 0 and the J >= 0 K_T polynomial at J = 0 (bollard: docs/ship_model.md,
#: "Sanity table", row 7); the blends are centred slightly off zero so that both branch
#: choices hold exactly at u = 0.
U_WAKE_CENTRE = 3.0 * W_SURGE
U_KT_CENTRE = -3.0 * W_SURGE


class PropOut(dict):
    """Propeller results: X, Y, N [N, N, N m], KTn2 = K_T n² [rps²], one_minus_w (1-w_P)*,
    one_minus_t (1-t_P)*, J, Js, uP (= u (1-w_P)*) [m/s]."""


def _sway_slip(p, v, r, U, sign: float):
    L = p["principal"]["L"]
    return v / U + sign * p["propeller"]["xP_nd"] * (r * L / U)


def propeller_takaoki(p, u, v, r, U, n) -> PropOut:
    """Ship A (Takaoki): wake and thrust deduction depend on J and sway slip; ahead only."""
    pp = p["propeller"]
    rho = p["principal"]["rho"]
    D = pp["D"]
    Js = u * n / (D * (n * n + EPS_N**2))
    sP = _sway_slip(p, v, r, U, pp["sP_sign"])
    a, b, c, dd = pp["wake"], pp["wake_sway"], pp["thrust_deduction"], pp["thrust_deduction_sway"]
    wP0 = 1.0 - (a[0] + a[1] * Js + a[2] * Js * Js)
    wP = wP0 - b[0] * (b[1] * sP + (sP + b[2] * sP * sabs(sP, EPS_CLIP)) ** 2)
    ahead = sigmoid(u - U_WAKE_CENTRE, W_SURGE)  # 1 for u > 0, 0 for u <= 0
    omw = ahead * sclip(1.0 - wP, 1e-3, 1.0) + (1.0 - ahead)
    J = Js * omw
    tP0 = 1.0 - (c[0] + c[1] * J + c[2] * J * J)
    tP = tP0 - dd[0] * (dd[1] * sP + (sP + dd[2] * sP * sabs(sP, EPS_CLIP)) ** 2)
    omt = ahead * sclip(1.0 - tP, 1e-3, 1.0) + (1.0 - ahead)
    # K_T n^2 with J n = u (1-w) / D expanded (finite at n = 0).
    Jn = u * omw / D
    k, k2 = pp["KT"], pp["KT_2nd"]
    KTn2_pos = k[0] * n * n + k[1] * n * Jn + k[2] * Jn * Jn
    KTn2_neg = k2[0] * n * n + k2[1] * n * Jn + k2[2] * Jn * Jn
    KTn2 = blend(u - U_KT_CENTRE, W_SURGE, KTn2_pos, KTn2_neg)
    X = rho * D**4 * omt * KTn2
    return PropOut(
        X=X, Y=0.0, N=0.0, KTn2=KTn2, one_minus_w=omw, one_minus_t=omt, J=J, Js=Js, uP=u * omw
    )


def _corner(n2, slope_change: float):
    """Corner width of a smooth min/max of two pieces of an n^2-scaled coefficient, linear
    in J_s, whose slopes differ by ``slope_change``: a ramp W_JS wide in J_s."""
    return W_JS * abs(float(slope_change)) * (n2 + EPS_N**2)


def propeller_esso(p, u, v, r, U, n) -> PropOut:
    """Ship B (Esso Osaka): constant t_P, sway-dependent wake, 2nd-quadrant side force
    (n >= 0, u < 0) and the n < 0 (Hachii) thrust and side-force fits."""
    pp = p["propeller"]
    rho = p["principal"]["rho"]
    L = p["principal"]["L"]
    d = p["principal"]["d"]
    D = pp["D"]
    P = pp["pitch_ratio"] * D
    sP = _sway_slip(p, v, r, U, +1.0)
    wP = pp["wP0"] - pp["tau"] * sabs(sP, EPS_CLIP) - pp["CP_nd"] * sP * sP
    ahead = sigmoid(u - U_WAKE_CENTRE, W_SURGE)
    omw = ahead * sclip(1.0 - wP, 1e-3, 1.0) + (1.0 - ahead)
    Js = u * n / (D * (n * n + EPS_N**2))
    J = Js * omw
    Jn = u * omw / D  # J * n
    Jsn = u / D  # J_s * n
    k = pp["KT"]
    A, B = pp["A"], pp["B"]
    # n >= 0: K_T(J) quadratic for any u; side force only in the 2nd quadrant (u < 0).
    KTn2_fwd = k[0] * n * n + k[1] * n * Jn + k[2] * Jn * Jn
    X_fwd = rho * D**4 * (1.0 - pp["tP"]) * KTn2_fwd
    astern_flow = 1.0 - sigmoid(u, W_SURGE)
    P2 = (P / D) ** 2  # (nP)^2 J_s^k = (P/D)^2 D^2 (n^2, n u/D, u^2/D^2) pattern
    q2 = (A[5] * Jsn * Jsn + A[6] * n * Jsn + A[7] * n * n) * P2 * D * D
    r2 = (B[5] * Jsn * Jsn + B[6] * n * Jsn + B[7] * n * n) * P2 * D * D
    Y_fwd = astern_flow * 0.5 * rho * L * d * q2
    N_fwd = astern_flow * 0.5 * rho * L * L * d * r2
    # n < 0 (Hachii): K_T = C6 + C7 J_s for J_s >= C10 else C3 (continuous: a max).
    n2 = n * n
    KTn2_rev = smax(pp["C3"] * n2, pp["C6"] * n2 + pp["C7"] * n * Jsn, _corner(n2, pp["C7"]))
    X_rev = rho * D**4 * KTn2_rev
    # c_Y, c_N piecewise linear and continuous in J_s: max(lower, min(middle, upper)).
    cY_mid = smin(A[0] * n2 + A[1] * n * Jsn, A[4] * n2, _corner(n2, A[1]))
    cY = smax(A[2] * n2 + A[3] * n * Jsn, cY_mid, _corner(n2, A[3] - A[1]))
    cN_mid = smax(B[0] * n2 + B[1] * n * Jsn, B[4] * n2, _corner(n2, B[1]))
    cN = smin(B[2] * n2 + B[3] * n * Jsn, cN_mid, _corner(n2, B[3] - B[1]))
    Y_rev = 0.5 * rho * L * d * D * D * cY
    N_rev = 0.5 * rho * L * L * d * D * D * cN
    fwd = sigmoid(n, W_REV)
    return PropOut(
        X=fwd * X_fwd + (1 - fwd) * X_rev,
        Y=fwd * Y_fwd + (1 - fwd) * Y_rev,
        N=fwd * N_fwd + (1 - fwd) * N_rev,
        KTn2=fwd * KTn2_fwd + (1 - fwd) * KTn2_rev,
        one_minus_w=omw,
        one_minus_t=1.0 - pp["tP"],
        J=J,
        Js=Js,
        uP=u * omw,
        fwd=fwd,
    )


def propeller_forces(p, u, v, r, U, n) -> PropOut:
    model = p["propeller"]["model"]
    if model == "takaoki":
        return propeller_takaoki(p, u, v, r, U, n)
    return propeller_esso(p, u, v, r, U, n)
