"""Path constraints of the NLP as small CasADi functions: speed band and ship domain.

Collision avoidance (planner_notes §5): the paper's winding-number equality has a zero
gradient almost everywhere. Here each sampled pose must keep the whole elliptical ship
domain inside a convex free region of the water (half-planes n_i . z <= beta_i chosen along
the route, ``corridor.py``). For an ellipse the test is exact and smooth through its support
function: n . c + h(n) <= beta, h(n) = sqrt(a(n)^2 (n.e1)^2 + b^2 (n.e2)^2), with a = a_f on
the bow side (n.e1 > 0) and a_a astern; e1, e2 the ship's forward and starboard axes. The
lab's 10-vertex domain polygon is inscribed in this ellipse, so the constraint implies it.
The exact inside-port test (shapely) stays the verification (``verify.py``).
"""

from __future__ import annotations

import casadi as ca

from .domain import DomainParams, semi_axes
from .problem import SpeedBand
from .ships.model import IPSI, IU, IV, IX, IY
from .ships.smooth import EPS_SPEED, sigmoid

#: Width of the bow/stern blend of the domain's support function (on n.e1, unitless).
W_SUPPORT = 0.02


def band_function(band: SpeedBand, L: float) -> ca.Function:
    """band(x, goal) -> [u - u_max(D), u_min(D) - u] (<= 0 inside the band) [m/s]."""
    x = ca.SX.sym("x", 6)
    goal = ca.SX.sym("goal", 3)
    D = ca.sqrt((x[IX] - goal[0]) ** 2 + (x[IY] - goal[1]) ** 2 + 1e-6)
    lo, hi = band.limits(D, L)
    return ca.Function("band", [x, goal], [ca.vertcat(x[IU] - hi, lo - x[IU])])


def domain_function(dom: DomainParams, m: int, margin: float = 0.0) -> ca.Function:
    """dom(x, A (m x 2), b (m)) -> n_i . c + h(n_i) + margin - b_i (<= 0: domain inside)."""
    x = ca.SX.sym("x", 6)
    A = ca.SX.sym("A", m, 2)
    b = ca.SX.sym("b", m)
    U = ca.sqrt(x[IU] ** 2 + x[IV] ** 2 + EPS_SPEED**2)
    a_f, a_a, bb = semi_axes(dom, U)
    c, s = ca.cos(x[IPSI]), ca.sin(x[IPSI])
    n1 = A[:, 0] * c + A[:, 1] * s
    n2 = -A[:, 0] * s + A[:, 1] * c
    fore = sigmoid(n1, W_SUPPORT)
    a2 = fore * a_f**2 + (1 - fore) * a_a**2
    h = ca.sqrt(a2 * n1**2 + bb**2 * n2**2 + 1e-9)
    g = A[:, 0] * x[IX] + A[:, 1] * x[IY] + h + margin - b
    return ca.Function("domain", [x, A, b], [g])

