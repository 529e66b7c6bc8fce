"""Single conventional rudder (ship B): Yoshimura low-speed form, Fujii lift slope.

See docs/ship_model.md, "Rudders".
"""

from __future__ import annotations

import math

import casadi as ca

from .smooth import W_KT, W_REV, W_SWAY, blend, sabs, smax, spos

#: Floor of squared inflow speeds [m^2/s^2] (0.01 m/s): keeps the square roots smooth
#: (curvature bounded) where the inflow vanishes, e.g. as the propeller reverses.
EPS_U2 = 1e-4
#: Floor [rps] of n^2 in K_T = K_T n^2 / (n^2 + N_KT^2), the switch of the inflow branch.
N_KT = 0.5
#: Width [rps^2] of the smooth |K_T n^2| under Kitagawa's square root.
EPS_KTN2 = 1e-3


def _kitagawa_inflow(rr, eta: float, u, omw, KTn2, D: float, sign: float):
    """Rudder inflow u_R [m/s] of Kitagawa's fit, where the propeller does not push water
    aft: ``sign`` is the sign of n (-1 astern; +1 ahead with K_T <= 0). u_R = u going
    astern, else sgn(S) sqrt(|S|) with S = eta u1 |u1| + (1 - eta) u2^2 + C_PR u^2,
    u1 = eps u (1 - w_P)* + n D k_xrev sqrt(8 |K_T| / pi), u2 = eps u (1 - w_P)*."""
    eps = rr["epsilon"]
    root_KTn2 = ca.sqrt(spos(KTn2, EPS_KTN2))  # sqrt(|K_T| n^2), smooth through 0
    u1 = eps * u * omw + sign * D * rr["k_xrev"] * math.sqrt(8.0 / math.pi) * root_KTn2
    u2 = eps * u * omw
    S = eta * u1 * sabs(u1) + (1.0 - eta) * u2 * u2 + rr["C_PR"] * u * u
    making_way = S / ca.sqrt(sabs(S, EPS_U2) + EPS_U2)  # sgn(S) sqrt|S|, smoothed
    return blend(u, W_SWAY, making_way, u)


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
    # The propeller pushes water aft (n >= 0, K_T > 0): Yoshimura's accelerated inflow.
    jet = ca.sqrt(uP * uP + 8.0 * smax(KTn2, 0.0, 1e-2) * D * D / ca.pi + EPS_U2)
    uR_jet = eps * ca.sqrt(eta * (uP + kappa * (jet - uP)) ** 2 + (1.0 - eta) * uP * uP + EPS_U2)
    # Otherwise Kitagawa's fit: ahead with K_T <= 0, and astern revolutions.
    KT = KTn2 / (n * n + N_KT**2)
    uR_ahead = blend(KT, W_KT, uR_jet, _kitagawa_inflow(rr, eta, u, omw, KTn2, D, +1.0))
    uR = blend(n, W_REV, uR_ahead, _kitagawa_inflow(rr, eta, u, omw, KTn2, D, -1.0))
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
