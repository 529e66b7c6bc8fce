"""Bow thruster with forward-speed reduction and cut-off (docs/ship_model.md, "Bow thruster")."""

from __future__ import annotations

import casadi as ca

from .smooth import W_REV, W_SURGE, blend, poly, sabs, sigmoid

G = 9.80665  # m/s^2


def bow_thruster_forces(p, u, n_bt):
    """(Y_BT, N_BT) [N, N m]; n_bt > 0 pushes the bow to starboard."""
    bt = p["bow_thruster"]
    rho = p["principal"]["rho"]
    L = p["principal"]["L"]
    K = blend(n_bt, W_REV, bt["K_pos"], bt["K_neg"])
    T = rho * bt["D"] ** 4 * n_bt * n_bt * K
    ua = sabs(u)
    Fn = ua / ca.sqrt(G * L)
    on = sigmoid(bt["u_max"] - ua, W_SURGE)  # no force above u_max (smoothed step)
    Y = (1.0 + poly(bt["aY"], Fn)) * T * on
    N = (1.0 + poly(bt["aN"], Fn)) * T * bt["x"] * on
    return Y, N
