"""Smooth replacements for kinks and branches of the MMG model (one place for all of them).

Every function accepts CasADi SX/MX/DM or plain floats. The widths are physical
(m/s, rad, rps) and chosen so that the sanity table (``docs/ship_model.md``,
"Sanity table") moves by less than its tolerance (see ``tests/unit/test_ship_sanity.py``).
The constants and the reasons for their values: ``docs/ship_model.md``, "Smoothing".
"""

from __future__ import annotations

import casadi as ca

#: Floor of the speed norm U_eps = sqrt(u^2 + v^2 + EPS_SPEED^2) [m/s]
#: (docs/ship_model.md, "State and frames").
EPS_SPEED = 1e-3
#: Width of the smooth |x| for velocities [m/s].
EPS_ABS_VEL = 1e-3
#: Width of sigmoid blends across u = 0 (propeller wake/K_T branches) [m/s]
#: (docs/ship_model.md, "Propeller": about 0.01).
W_SURGE = 0.01
#: Width of sigmoid blends on angles (rudder branch selectors) [rad], about 1.1 deg.
W_ANGLE = 0.02
#: Width of sigmoid blends on sway velocity (flow-straightening branch) [m/s].
W_SWAY = 0.01
#: Width of sigmoid blends on yaw rate (flow-straightening branch) [rad/s].
W_YAW = 0.005
#: Width of sigmoid blends on propeller/thruster revolutions [rps].
W_REV = 0.2
#: Width in the advance ratio J_s of the corners of ship B's reverse-thrust and
#: side-force pieces (docs/ship_model.md, "Propeller"; chosen by the fidelity report,
#: docs/fidelity.md).
W_JS = 0.01
#: Width in K_T of ship B's switch between Yoshimura's and Kitagawa's rudder inflow at
#: K_T = 0 (chosen by the fidelity report, docs/fidelity.md).
W_KT = 0.006
#: Corner width of smooth min/max clips of dimensionless coefficients.
EPS_CLIP = 1e-3


def sabs(x, eps: float = EPS_ABS_VEL):
    """Smooth |x| = x tanh(x/eps): exact 0 at 0, exponentially close to |x| for |x| >> eps."""
    return x * ca.tanh(x / eps)


def spos(x, eps: float = EPS_ABS_VEL):
    """Strictly positive smooth |x| = sqrt(x^2 + eps^2) (for use inside atan2 or divisions)."""
    return ca.sqrt(x * x + eps * eps)


def sigmoid(x, width: float):
    """Smooth step 0 -> 1 around x = 0; 0.5*(1 + tanh(x/width))."""
    return 0.5 * (1.0 + ca.tanh(x / width))


def blend(x, width: float, if_pos, if_neg):
    """``if_pos`` where x > 0, ``if_neg`` where x < 0, a tanh blend of width ``width`` between."""
    s = sigmoid(x, width)
    return s * if_pos + (1.0 - s) * if_neg


def smax(a, b, eps: float = EPS_CLIP):
    """Smooth max(a, b); exceeds the true max by at most eps/2."""
    d = a - b
    return 0.5 * (a + b + ca.sqrt(d * d + eps * eps))


def smin(a, b, eps: float = EPS_CLIP):
    """Smooth min(a, b); below the true min by at most eps/2."""
    d = a - b
    return 0.5 * (a + b - ca.sqrt(d * d + eps * eps))


def sclip(x, lo: float, hi: float, eps: float = EPS_CLIP):
    """Smooth clip of x to [lo, hi]."""
    return smin(smax(x, lo, eps), hi, eps)


def poly(coeffs, x):
    """Polynomial c0 + c1 x + c2 x^2 + ... (coefficients in increasing order)."""
    out = 0.0
    for c in reversed(list(coeffs)):
        out = out * x + float(c)
    return out
