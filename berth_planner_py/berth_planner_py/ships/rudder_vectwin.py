"""VecTwin rudder pair (ship A), Kang et al. 2008 style with the lab's regressions.

See docs/ship_model.md, "Rudders".

Angles in rad; delta_S starboard, delta_P port blade, positive = trailing edge to starboard.
Every if/clip of the published model is a smooth blend here (widths in ``smooth.py``).
"""

from __future__ import annotations

import casadi as ca

from .smooth import W_ANGLE, W_SWAY, W_YAW, blend, poly, sabs, sclip, sigmoid, smin, spos


def _cn(alpha, rr):
    """Kang normal-force coefficient of the fishtail blade, C_N(alpha)."""
    lin = rr["CN_slope"] * ca.sin(alpha)
    q = rr["CN_quad"]
    a_abs = sabs(alpha, 1e-4)
    quad = ca.tanh(alpha / 1e-3) * (q[0] + q[1] * a_abs + q[2] * alpha * alpha)
    return blend(a_abs - rr["CN_switch"], W_ANGLE, quad, lin)


def vectwin_forces(p, u, v, r, dP, dS, n, prop):
    """(X_R, Y_R, N_R) of both blades; ``prop`` from propeller_takaoki."""
    rr = p["rudder"]
    rho = p["principal"]["rho"]
    L = p["principal"]["L"]
    D = p["propeller"]["D"]
    Pp = p["propeller"]["pitch_ratio"] * D
    A_R = rr["A_R"]
    uP = prop["uP"]
    omw = prop["one_minus_w"]
    KTn2 = prop["KTn2"]
    J = prop["J"]
    # 1. slip ratio s = clip(1 - u_P/(n P), 0, 1.2)
    s = sclip(1.0 - uP * n / (Pp * (n * n + 0.01)), 0.0, 1.2)
    # 2. hull-rudder interaction
    tR = poly(rr["e"], J)
    aH = sclip(poly(rr["f"], J), *rr["f_clip"])
    xH = sclip(poly(rr["g"], J), *rr["g_clip"]) * L
    # 3. hydrodynamic neutral angles
    dS1 = dS - poly(rr["neutral_S"], s)
    dP1 = dP - poly(rr["neutral_P"], s)
    # 4. mutual interference (|cos| factor only when the blade is swung outboard)
    DS = (poly(rr["ds"], s) * dP + poly(rr["es"], s) * dP * dP) * blend(
        dS1, W_ANGLE, sabs(ca.cos(dS1), 0.02), 1.0
    )
    DP = (poly(rr["dp"], s) * dS + poly(rr["ep"], s) * dS * dS) * blend(
        -dP1, W_ANGLE, sabs(ca.cos(dP1), 0.02), 1.0
    )
    dS2 = dS1 - DS
    dP2 = dP1 - DP
    # 6. propeller-accelerated inflow with blade-specific wake
    eta = D / float(ca.sqrt(A_R * rr["aspect"]))
    jet = ca.sqrt(uP * uP + 8.0 * ca.fmax(KTn2, 0.0) * D * D / ca.pi + 1e-8)
    # 7. sway flow straightening; beta = atan2(-v, u), |beta| smooth
    babs = ca.atan2(spos(v), u)
    beta_pos = sigmoid(-v, W_SWAY)  # beta >= 0  <=>  v <= 0

    def gammas(R, clips, d2):
        g = []
        for k in range(4):
            gk = R[4 * k] + R[4 * k + 1] * babs + (R[4 * k + 2] + R[4 * k + 3] * babs) * d2
            g.append(sclip(gk * babs, 0.0, clips[k]))
        return g

    def blade(delta, d2, wake_coeffs, R, clips, C, gain_pos_side, lam_coeffs):
        omwR = poly(wake_coeffs, delta)
        epsi = omwR / omw
        kap = rr["k_x"] / epsi
        uRs = epsi * ca.sqrt(eta * (uP + kap * (jet - uP)) ** 2 + (1.0 - eta) * uP * uP + 1e-8)
        g = gammas(R, clips, d2)
        # selector on the sign of delta_2 (published: S uses d2 < 0, P uses d2 <= 0)
        neg = 1.0 - sigmoid(d2, W_ANGLE)
        gam = beta_pos * (neg * g[0] + (1 - neg) * g[2]) + (1 - beta_pos) * (
            neg * g[1] + (1 - neg) * g[3]
        )
        # 8. yaw flow straightening
        rpos = sigmoid(r, W_YAW)
        lR = rr["x_R"] * (
            rpos * ((1 - neg) * C[0] + neg * C[1]) + (1 - rpos) * ((1 - neg) * C[2] + neg * C[3])
        )
        # 9. inflow reduction when swung outboard (upper clip at 1 only)
        gq, hq, kq = lam_coeffs
        lam_out = smin(poly(gq, s) + poly(hq, s) * d2 + poly(kq, s) * d2 * d2, 1.0)
        lam = blend(gain_pos_side * d2, W_ANGLE, lam_out, 1.0)
        uR = lam * uRs
        vR = -gam * v - lR * r
        alpha = d2 - ca.atan2(vR, uR)
        UR2 = uR * uR + vR * vR
        return 0.5 * rho * A_R * _cn(alpha, rr) * UR2

    FS = blade(
        dS,
        dS2,
        rr["wake_S"],
        rr["R_S"],
        (0.8, 0.8, 0.8, 1.0),
        rr["C_S"],
        +1.0,
        (rr["gs"], rr["hs"], rr["ks"]),
    )
    FP = blade(
        dP,
        dP2,
        rr["wake_P"],
        rr["R_P"],
        (1.0, 0.8, 0.8, 0.8),
        rr["C_P"],
        -1.0,
        (rr["gp"], rr["hp"], rr["kp"]),
    )
    X = -(1.0 - tR) * (FS * ca.sin(dS) + FP * ca.sin(dP))
    Y = -(1.0 + aH) * (FS * ca.cos(dS) + FP * ca.cos(dP))
    N = -(rr["x_R"] + aH * xH) * (FS * ca.cos(dS) + FP * ca.cos(dP))
    return X, Y, N
