"""Miyauchi speed-dependent ship domain, numpy and casadi flavours (berth_planner_py.domain)."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from berth_planner_py import domain as dm
from berth_planner_py import port as pt

SHIP_A = dm.DomainParams(L=3.0, B=0.4843, lam=1 / 47.0, W=7.5)
SHIP_B = dm.DomainParams(L=3.0, B=0.48925, lam=3 / 325, W=7.5)
SHIPS = pytest.mark.parametrize("p", [SHIP_A, SHIP_B], ids=["A", "B"])


def test_speed_bounds() -> None:
    # docs/ship_model.md, "Ship domain": Ship B U_min = 0.0494, U_max = 0.297 m/s
    assert SHIP_B.U_min == pytest.approx(0.0494, abs=1e-4)
    assert SHIP_B.U_max == pytest.approx(0.297, abs=1e-3)
    assert SHIP_A.U_min == pytest.approx(0.5144 / math.sqrt(47.0))
    assert SHIP_A.U_max == pytest.approx(6 * 0.5144 / math.sqrt(47.0))


@SHIPS
def test_semi_axes_at_bounds(p: dm.DomainParams) -> None:
    for U in (0.0, 0.5 * p.U_min, p.U_min):
        assert dm.semi_axes(p, U) == pytest.approx((2.25, 2.25, p.B))
    # docs/ship_model.md, "Ship domain": a_f to 5.625 m, a_a to 3.75 m, b to 1.875 m
    for U in (p.U_max, 2 * p.U_max, 10.0):
        assert dm.semi_axes(p, U) == pytest.approx((5.625, 3.75, 1.875))
    mid = 0.5 * (p.U_min + p.U_max)
    assert dm.sigma(p, mid) == pytest.approx(0.5)
    assert dm.semi_axes(p, mid) == pytest.approx(
        (0.5 * (2.25 + 5.625), 0.5 * (2.25 + 3.75), 0.5 * (p.B + 1.875))
    )


@SHIPS
def test_vertex_layout(p: dm.DomainParams) -> None:
    U = 0.5 * (p.U_min + p.U_max)
    a_f, a_a, b = dm.semi_axes(p, U)
    V = dm.domain_vertices(p, 10.0, -2.0, 0.0, U, 0.0)
    assert V.shape == (10, 2)
    assert V[0] == pytest.approx((10.0 - a_a, -2.0))  # alpha = -pi: stern
    assert V[5] == pytest.approx((10.0 + a_f, -2.0))  # alpha = 0: bow
    # heading psi = pi/2 (toward +y0): bow at +y0, body -y (port) at +x0
    V = dm.domain_vertices(p, 0.0, 0.0, math.pi / 2, U, 0.0)
    assert V[5] == pytest.approx((0.0, a_f), abs=1e-12)
    assert V[2][0] > 0.0  # alpha = -0.4 pi: port side
    assert abs(V[2][0]) == pytest.approx(b * math.sin(0.4 * math.pi))


@SHIPS
@pytest.mark.parametrize("psi", [0.0, 0.7, math.pi, -2.0])
def test_minimum_domain_encloses_hull(p: dm.DomainParams, psi: float) -> None:
    dom = Polygon(dm.domain_vertices(p, 5.0, 3.0, psi, 0.0, 0.0))
    hull = Polygon(pt.ship_outline(5.0, 3.0, psi, p.L, p.B))
    assert dom.is_valid
    assert dom.contains(hull)


def test_speed_uses_sway_too() -> None:
    p = SHIP_A
    U = 0.3
    a = dm.domain_vertices(p, 0.0, 0.0, 0.0, U, 0.0)
    b = dm.domain_vertices(p, 0.0, 0.0, 0.0, U * math.cos(0.5), U * math.sin(0.5))
    assert a == pytest.approx(b)


def test_numpy_broadcasting() -> None:
    x = np.linspace(0.0, 10.0, 7)
    V = dm.domain_vertices(SHIP_A, x, 0.0, 0.3, np.full(7, 0.2), 0.0)
    assert V.shape == (7, 10, 2)
    assert V[3] == pytest.approx(dm.domain_vertices(SHIP_A, x[3], 0.0, 0.3, 0.2, 0.0))


def casadi_function(p: dm.DomainParams, kind=ca.SX) -> ca.Function:
    x0, y0, psi, u, v = (kind.sym(n) for n in ("x0", "y0", "psi", "u", "v"))
    V = dm.domain_vertices(p, x0, y0, psi, u, v)
    assert V.shape == (p.n_vertices, 2)
    return ca.Function("dom", [x0, y0, psi, u, v], [V])


@SHIPS
@settings(max_examples=60, deadline=None)
@given(
    st.floats(-50, 50), st.floats(-50, 50), st.floats(-4, 4),
    st.floats(0.0, 0.6), st.floats(-math.pi, math.pi),
)  # fmt: skip
def test_casadi_matches_numpy(p: dm.DomainParams, x0, y0, psi, U, beta) -> None:
    f = casadi_function(p)
    u, v = U * math.cos(beta), U * math.sin(beta)
    Vc = np.asarray(f(x0, y0, psi, u, v))
    Vn = dm.domain_vertices(p, x0, y0, psi, u, v)
    slope = 0.75 * (p.W - p.L) / (p.U_max - p.U_min)  # d a_f / dU, the steepest axis
    # the speed norm carries eps inside the sqrt: U_eps - U <= eps^2 / (2 U) (or eps at 0)
    dU_eps = min(p.speed_eps, p.speed_eps**2 / (2 * U)) if U > 0 else p.speed_eps
    # softplus clip error: w log(1 + exp(-d / w)) per corner at distance d (w ln2 at it)
    w = p.smooth_width
    dU = sum(w * math.log1p(math.exp(-abs(U - c) / w)) for c in (p.U_min, p.U_max)) * 1.01
    tol = slope * (dU + dU_eps) + 1e-9
    assert np.max(np.abs(Vc - Vn)) <= tol


@SHIPS
def test_casadi_is_conservative_and_bounded(p: dm.DomainParams) -> None:
    U = ca.SX.sym("U")
    f = ca.Function("ax", [U], list(dm.semi_axes(p, U)))
    for Ui in np.linspace(0.0, 2.0 * p.U_max, 101):
        a_f, a_a, b = (float(x) for x in f(Ui))
        assert 2.25 - 1e-12 <= a_f <= 5.625 + 1e-12
        assert 2.25 - 1e-12 <= a_a <= 3.75 + 1e-12
        assert p.B - 1e-12 <= b <= 1.875 + 1e-12
    # at U_min the smooth domain is slightly larger than the exact one, never smaller
    assert float(f(p.U_min)[0]) > dm.semi_axes(p, p.U_min)[0]


def test_casadi_mx_and_overflow() -> None:
    f = casadi_function(SHIP_A, ca.MX)
    V = np.asarray(f(0.0, 0.0, 0.0, 1e3, 0.0))  # huge speed: no overflow / NaN
    assert np.all(np.isfinite(V))
    assert V[5] == pytest.approx((5.625, 0.0), abs=1e-9)


@SHIPS
def test_gradient_wrt_speed(p: dm.DomainParams) -> None:
    x0, y0, psi, u, v = (ca.SX.sym(n) for n in ("x0", "y0", "psi", "u", "v"))
    V = dm.domain_vertices(p, x0, y0, psi, u, v)
    J = ca.Function("J", [x0, y0, psi, u, v], [ca.jacobian(ca.vec(V), u)])
    for Ui in np.linspace(p.U_min + 0.01, p.U_max - 0.01, 7):
        g = np.asarray(J(1.0, 2.0, 0.4, Ui, 0.0)).ravel()
        assert np.all(np.isfinite(g))
        assert np.max(np.abs(g)) > 1.0  # a_f grows at 0.75 (W - L) / (U_max - U_min) m per m/s
    # at rest the gradient exists (no NaN from the speed norm) and is tiny
    g0 = np.asarray(J(1.0, 2.0, 0.4, 0.0, 0.0)).ravel()
    assert np.all(np.isfinite(g0)) and np.max(np.abs(g0)) < 1e-6
