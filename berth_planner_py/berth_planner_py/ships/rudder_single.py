"""Single conventional rudder (ship B): Yoshimura low-speed form, Fujii lift slope.

See docs/ship_model.md, "Rudders".
"""

from __future__ import annotations

import casadi as ca

from .smooth import W_REV, W_SWAY, blend, sabs, smax

#: Floor of squared inflow speeds [m^2/s^2] (0.01 m/s): keeps the square roots smooth
#: (curvature bounded) where the inflow vanishes, e.g. as the propeller reverses.
EPS_U2 = 1e-4


def single_rudder_forces(p, u, v, r, delta, n, prop):
    """(X_R, Y_R, N_R) of one rudder at angle ``delta`` [rad]; ``prop`` from propeller_esso."""
    rr = p["rudder"]
    rho = p["principal"]["rho"]
    L = p["principal"]["L"]
    D = p["propeller"]["D"]
    A_R, Lam = rr["A_R"], rr["aspect"]
    hR = ca.sqrt(A_R * Lam)
    eta = D / float(hR)
    f_alpha = 6.13 * Lam / (2.25 + Lam)
    eps = rr["epsilon"]
    kappa = rr["k_x"] / eps
    uP = prop["uP"]
    omw = prop["one_minus_w"]
    KTn2 = prop["KTn2"]
    # n >= 0: propeller-accelerated inflow (finite at u = 0, also used for u < 0).
    jet = ca.sqrt(uP * uP + 8.0 * smax(KTn2, 0.0, 1e-2) * D * D / ca.pi + EPS_U2)
    uR_fwd = eps * ca.sqrt(eta * (uP + kappa * (jet - uP)) ** 2 + (1.0 - eta) * uP * uP + EPS_U2)
    # n < 0 (Kitagawa fit): u_R = u when going astern, else the signed-square form.
    u1 = eps * u * omw - D * rr["k_xrev"] * ca.sqrt(8.0 * sabs(KTn2) / ca.pi)  # n<0: nD = -|n|D
    u2 = eps * u * omw
    S = eta * u1 * sabs(u1) + (1.0 - eta) * u2 * u2 + rr["C_PR"] * u * u
    uR_rev_ahead = S / ca.sqrt(sabs(S, EPS_U2) + EPS_U2)  # sgn(S) sqrt|S|, smoothed
    uR_rev = blend(u, W_SWAY, uR_rev_ahead, u)
    uR = blend(n, W_REV, uR_fwd, uR_rev)
    xR = rr["x_R"]
    gamma = blend(v + xR * r, W_SWAY, rr["gamma_P"], rr["gamma_N"])
    vR = -gamma * (v + rr["lR_nd"] * L * r)
    UR = ca.sqrt(uR * uR + vR * vR + EPS_U2)
    # F_N = 0.5 rho A_R f_a U_R^2 sin(delta - atan2(vR, uR)), written without atan2.
    FN = 0.5 * rho * A_R * f_alpha * UR * (uR * ca.sin(delta) - vR * ca.cos(delta))
    xH = rr["xH_nd"] * L
    X = -(1.0 - rr["t_R"]) * FN * ca.sin(delta)
    Y = -(1.0 + rr["a_H"]) * FN * ca.cos(delta)
    N = -(xR + rr["a_H"] * xH) * FN * ca.cos(delta)
    return X, Y, N
