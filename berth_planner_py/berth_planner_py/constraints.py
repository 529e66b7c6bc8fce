"""Path constraints of the NLP as small CasADi functions: speed band and ship domain.

Collision avoidance (docs/nlp.md, "Ship domain and collision avoidance"): the paper's
winding-number equality has a zero gradient almost everywhere. Here each sampled pose must
keep the whole elliptical ship domain inside a convex free region of the water (half-planes
n_i . z <= beta_i chosen along the route, ``corridor.py``). For an ellipse the test is exact
and smooth through its support function: n . c + h(n) <= beta,
h(n) = sqrt(a(n)^2 (n.e1)^2 + b^2 (n.e2)^2), with a = a_f on the bow side (n.e1 > 0) and a_a
astern; e1, e2 the ship's forward and starboard axes. The lab's 10-vertex domain polygon is
inscribed in this ellipse, so the constraint implies it. The exact inside-port test
(shapely) stays the verification (``verify.py``).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .domain import DomainParams, domain_vertices, semi_axes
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


def winding_function(dom: DomainParams, rings: list[np.ndarray]) -> ca.Function:
    """The paper's literal test, kept as a benchmark baseline: wind(x) -> for each domain
    vertex, the angle [rad] the water's boundary winds around it (exterior ring minus
    holes; ``rings[0]`` the exterior, each an (n, 2) array of vertices). It is 2 pi inside
    the water and 0 outside, piecewise constant: its gradient is zero wherever it is
    defined (docs/nlp.md, "Ship domain and collision avoidance"), which is what the benchmark
    shows."""
    x = ca.SX.sym("x", 6)
    V = domain_vertices(dom, x[IX], x[IY], x[IPSI], x[IU], x[IV])  # (n_vertices x 2)

    def angle_sum(ring: np.ndarray, px, py):
        P = np.asarray(ring, float)
        if np.allclose(P[0], P[-1]):
            P = P[:-1]
        Q = np.roll(P, -1, axis=0)
        ax, ay = ca.DM(P[:, 0]) - px, ca.DM(P[:, 1]) - py
        bx, by = ca.DM(Q[:, 0]) - px, ca.DM(Q[:, 1]) - py
        return ca.sum1(ca.atan2(ax * by - ay * bx, ax * bx + ay * by))

    out = []
    for j in range(dom.n_vertices):
        px, py = V[j, 0], V[j, 1]
        w = angle_sum(rings[0], px, py)
        for hole in rings[1:]:
            w -= angle_sum(hole, px, py)
        out.append(ca.fabs(w))  # orientation-free: 2 pi inside either way
    return ca.Function("winding", [x], [ca.vertcat(*out)])
