"""Hull forces about midship: the lab's form of Yoshimura et al. 2009.

See docs/ship_model.md, "Hull forces".
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .smooth import sabs, spos

# 12-node Gauss-Legendre rule on [-1/2, 1/2] for the cross-flow integrals (docs/ship_model.md,
# "Hull forces": matches the closed forms within 1e-4 relative).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
XI = 0.5 * _GL_X
WXI = 0.5 * _GL_W


def crossflow_integrals(v, rL, CrY: float, CrN: float):
    """I_Y = ∫|v + C_rY rL ξ|(v + C_rY rL ξ) dξ and I_N = ∫|v + C_rN rL ξ|(...) ξ dξ [m²/s²]."""
    IY = 0.0
    IN = 0.0
    for xi, w in zip(XI, WXI, strict=True):
        sy = v + CrY * rL * float(xi)
        sn = v + CrN * rL * float(xi)
        IY = IY + float(w) * sabs(sy) * sy
        IN = IN + float(w) * sabs(sn) * sn * float(xi)
    return IY, IN


def hull_forces(p, u, v, r, U):
    """(X_H, Y_H, N_H) [N, N, N m]; ``p`` is the ship's data mapping, U the smoothed speed."""
    L = p["principal"]["L"]
    d = p["principal"]["d"]
    rho = p["principal"]["rho"]
    h = p["hull"]
    qH = 0.5 * rho * L * d
    beta_abs = ca.atan2(spos(v), u)  # |atan2(v, u)| in [0, pi]
    IY, IN = crossflow_integrals(v, r * L, h["CrY"], h["CrN"])
    X = qH * ((h["X0F"] + (h["X0A"] - h["X0F"]) * beta_abs / np.pi) * u * U + h["Xvr"] * v * r * L)
    Y = qH * (h["Yv"] * v * sabs(u) + h["Yr"] * r * L * u - h["CD"] * IY)
    N = qH * L * (h["Nv"] * v * u + h["Nr"] * r * L * sabs(u) - h["CD"] * IN)
    return X, Y, N
