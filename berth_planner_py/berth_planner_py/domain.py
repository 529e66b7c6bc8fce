"""Miyauchi speed-dependent elliptical ship domain (docs/ship_model.md, "Ship domain").

Source: Miyauchi et al. 2022 (Ocean Eng. 245:110390) as implemented by the lab in
pyshipsim ``obj_ship_mmg/utils/hull_shape.py::ship_domain_miyauchi_poly``, restated in
docs/ship_model.md, "Ship domain". Frames: MMG earth (x0, y0) [m], psi clockwise from x0
[rad], body velocities u, v_m [m/s].

One implementation, two flavours: with floats/numpy arrays the speed clip is exact; with
casadi SX/MX/DM arguments a softplus-smoothed clip (width ``smooth_width`` m/s) gives the
NLP gradients. The smoothed clip never undershoots U_min nor overshoots U_max, so the
smooth domain is never smaller than the minimum one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

__all__ = ["KNOT", "DomainParams", "domain_vertices", "semi_axes", "sigma"]

# 1 knot at model scale per sqrt(lambda) [m/s] (1 kt = 0.5144 m/s at full scale, Froude).
KNOT = 0.5144


@dataclass(frozen=True)
class DomainParams:
    """Ship-domain parameters.

    L, B: ship length and breadth [m]; lam: scale L_model / L_full [-];
    W: minimum passage width at model scale [m]; n_vertices: polygon vertices;
    smooth_width: clip smoothing for casadi [m/s]; speed_eps: epsilon inside the casadi
    speed norm, sqrt(u^2 + v^2 + eps^2) [m/s] (docs/ship_model.md, "State and frames").
    """

    L: float
    B: float
    lam: float
    W: float
    n_vertices: int = 10
    smooth_width: float = 0.005
    speed_eps: float = 1e-3

    def __post_init__(self) -> None:
        if not (self.L > 0 and self.B > 0 and 0 < self.lam and self.W > 0):
            raise ValueError("DomainParams: L, B, lam, W must be positive")
        if self.n_vertices < 3:
            raise ValueError("DomainParams: n_vertices must be >= 3")

    @property
    def U_min(self) -> float:
        """1 kt at model scale [m/s]."""
        return KNOT * math.sqrt(self.lam)

    @property
    def U_max(self) -> float:
        """6 kt at model scale [m/s]."""
        return 6.0 * KNOT * math.sqrt(self.lam)

    @property
    def angles(self) -> np.ndarray:
        """Vertex parameters alpha_k = -pi + 2 pi k / n, k = 0..n-1 [rad]."""
        return -math.pi + 2.0 * math.pi * np.arange(self.n_vertices) / self.n_vertices


def _is_casadi(*xs: Any) -> bool:
    return any(isinstance(x, (ca.SX, ca.MX, ca.DM)) for x in xs)


def _softplus(z: Any) -> Any:
    """Overflow-safe log(1 + exp(z)) for casadi expressions."""
    return ca.fmax(z, 0) + ca.log1p(ca.exp(-ca.fabs(z)))


def _clip(params: DomainParams, U: Any) -> Any:
    lo, hi = params.U_min, params.U_max
    if _is_casadi(U):
        w = params.smooth_width
        U = lo + w * _softplus((U - lo) / w)
        return hi - w * _softplus((hi - U) / w)
    return np.clip(np.asarray(U, dtype=float), lo, hi)


def sigma(params: DomainParams, U: Any) -> Any:
    """Domain growth factor sigma(U) in [0, 1] for speed U [m/s]."""
    return (_clip(params, U) - params.U_min) / (params.U_max - params.U_min)


def semi_axes(params: DomainParams, U: Any) -> tuple[Any, Any, Any]:
    """Semi-axes (a_f forward, a_a aft, b lateral) [m] at speed U [m/s]."""
    s = sigma(params, U)
    L, B, W = params.L, params.B, params.W
    a_f = 0.75 * L + s * (0.75 * W - 0.75 * L)
    a_a = 0.75 * L + s * (0.5 * W - 0.75 * L)
    b = B + s * (0.25 * W - B)
    return a_f, a_a, b


def domain_vertices(params: DomainParams, x0: Any, y0: Any, psi: Any, u: Any, v: Any) -> Any:
    """Domain polygon vertices in the earth frame [m].

    Midship (x0, y0) [m], heading psi [rad], body velocities u, v [m/s]. Vertex k is
    (a cos alpha_k, b sin alpha_k) in the body frame, a = a_f where cos alpha_k >= 0 else
    a_a, then rotated by psi and translated.

    numpy: inputs broadcast to a shape S; returns an array of shape S + (n, 2).
    casadi (any argument SX/MX/DM; scalars): returns an (n x 2) casadi matrix.
    """
    alpha = params.angles
    ca_, sa = np.cos(alpha), np.sin(alpha)
    fore = (ca_ >= 0.0).astype(float)
    if _is_casadi(x0, y0, psi, u, v):
        U = ca.sqrt(u**2 + v**2 + params.speed_eps**2)
        a_f, a_a, b = semi_axes(params, U)
        xb = ca.DM(ca_ * fore) * a_f + ca.DM(ca_ * (1.0 - fore)) * a_a
        yb = ca.DM(sa) * b
        c, s = ca.cos(psi), ca.sin(psi)
        return ca.horzcat(x0 + xb * c - yb * s, y0 + xb * s + yb * c)
    x0, y0, psi, u, v = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (x0, y0, psi, u, v))
    )
    a_f, a_a, b = semi_axes(params, np.hypot(u, v))
    a = a_f[..., None] * fore + a_a[..., None] * (1.0 - fore)
    xb = a * ca_
    yb = b[..., None] * sa
    c, s = np.cos(psi)[..., None], np.sin(psi)[..., None]
    X = x0[..., None] + xb * c - yb * s
    Y = y0[..., None] + xb * s + yb * c
    return np.stack([X, Y], axis=-1)
