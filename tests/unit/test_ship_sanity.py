"""The sanity table (docs/ship_model.md, "Sanity table"), reproduced through the (smoothed)
CasADi model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from berth_planner_py.ships import build_model
from berth_planner_py.ships.model import environment
from berth_planner_py.simulate import simulate

DEG = math.pi / 180


def forces(model, x, a, wind=(0.0, 0.0)):
    """The force components at state x, actuators a in ``wind`` (still water)."""
    return {k: float(v) for k, v in model.forces(x=x, a=a, w=environment(wind)).items()}


def state(u=0.0, v=0.0, r=0.0, psi=0.0):
    return [0.0, u, 0.0, v, psi, r]


def run_hold(model, a, duration, dt=0.05):
    n = round(duration / dt)
    return simulate(model, [0.0] * 6, a, np.tile(a, (n, 1)), dt).states[-1]


@pytest.fixture(scope="module")
def A():
    return build_model("A")


@pytest.fixture(scope="module")
def B():
    return build_model("B")


def test_1_fujiwara_regression_reproduces_table(B):
    table = {
        "XX0": -0.01047,
        "XX1": -0.82199,
        "XX3": 0.06027,
        "XX5": 0.04456,
        "YY1": 1.05817,
        "YY3": 0.00232,
        "YY5": -0.01529,
        "NN1": -0.03073,
        "NN2": 0.10412,
        "NN3": -0.00088,
    }
    for k, v in table.items():
        assert B.wind_coeffs[k] == pytest.approx(v, abs=5e-5), k


@pytest.mark.parametrize(
    "n, u_end", [(10, 0.398), (5, 0.193), (8, 0.318), (15, 0.597), (20, 0.797)]
)
def test_2_ship_B_straight_run(B, n, u_end):
    s = run_hold(B, [0.0, n], 400.0)
    assert s[1] == pytest.approx(u_end, rel=0.02)
    assert abs(s[3]) < 1e-3 and abs(s[5]) < 1e-4


@pytest.mark.parametrize("delta, r_deg, U, v", [(35, 2.32, 0.19, -0.032), (20, 1.80, 0.27, None)])
def test_3_4_ship_B_steady_turn(B, delta, r_deg, U, v):
    s = run_hold(B, [delta * DEG, 10.0], 600.0)
    assert s[5] / DEG == pytest.approx(r_deg, rel=0.10)
    assert math.hypot(s[1], s[3]) == pytest.approx(U, rel=0.10)
    if v is not None:
        assert s[3] == pytest.approx(v, rel=0.10)


def test_5_ship_B_rudder_forces(B):
    f = forces(B, state(u=0.3), [10 * DEG, 10.0])
    assert f["X_R"] == pytest.approx(-0.027, abs=1e-3)
    assert f["Y_R"] == pytest.approx(-0.266, rel=0.01)
    assert f["N_R"] == pytest.approx(0.387, rel=0.01)


def test_6_ship_A_straight_run(A):
    s = run_hold(A, [0.0, 0.0, 10.0, 0.0], 400.0)
    assert s[1] == pytest.approx(0.491, rel=0.02)
    assert s[3] == pytest.approx(-0.042, rel=0.05)
    assert s[5] / DEG == pytest.approx(1.18, rel=0.05)
    f = forces(A, [0, 0.491, 0, -0.042, 0, 1.18 * DEG], [0, 0, 10, 0])
    assert f["X_P"] == pytest.approx(1.61, rel=0.01)
    assert f["KTn2"] / 100 == pytest.approx(0.217, rel=0.01)
    assert f["one_minus_w"] == pytest.approx(0.597, rel=0.01)
    assert f["one_minus_t"] == pytest.approx(0.740, rel=0.01)


def test_7_ship_A_bollard(A):
    f = forces(A, state(), [0, 0, 10, 0])
    assert f["X_P"] == pytest.approx(2.800, rel=0.002)
    assert f["one_minus_t"] == pytest.approx(1.0, abs=1e-4)
    assert f["Y_R"] == pytest.approx(-0.159, rel=0.01)
    assert f["N_R"] == pytest.approx(0.247, rel=0.01)


def test_8_ship_A_hover_angle(A):
    def X(h):
        f = forces(A, state(), [-h * DEG, h * DEG, 10, 0])
        return f["X_P"] + f["X_R"]

    h0 = brentq(X, 50.0, 100.0)
    assert h0 == pytest.approx(77.9, abs=0.3)
    f = forces(A, state(), [-h0 * DEG, h0 * DEG, 10, 0])
    assert f["Y_R"] == pytest.approx(0.053, abs=3e-3)
    assert f["N_R"] == pytest.approx(-0.083, abs=3e-3)
    assert X(45.15) == pytest.approx(1.76, rel=0.01)


@pytest.mark.parametrize("d, X, Y, N", [(20, -0.61, -2.29, 3.28), (-20, None, 1.95, -2.79)])
def test_9_ship_A_both_rudders(A, d, X, Y, N):
    f = forces(A, state(u=0.3), [d * DEG, d * DEG, 10, 0])
    if X is not None:
        assert f["X_R"] == pytest.approx(X, rel=0.01)
    assert f["Y_R"] == pytest.approx(Y, rel=0.01)
    assert f["N_R"] == pytest.approx(N, rel=0.01)


@pytest.mark.parametrize(
    "n, u, Y, N",
    [
        (20, 0.0, 0.190, 0.256),
        (20, 0.3, 0.114, 0.231),
        (-20, 0.0, -0.252, -0.339),
        (27, 0.0, 0.347, 0.466),
        (20, 0.7, 0.0, 0.0),
    ],
)
def test_10_bow_thruster(A, n, u, Y, N):
    f = forces(A, state(u=u), [0, 0, 0, n])
    assert f["Y_BT"] == pytest.approx(Y, abs=2e-3)
    assert f["N_BT"] == pytest.approx(N, abs=2e-3)


@pytest.mark.parametrize(
    "psiT, X, Y, N",
    [
        (0, -0.2405, 0.0, 0.0),
        (90, -0.0035, -1.321, 0.114),
        (45, -0.220, -0.966, -0.312),
        (180, 0.2335, 0, 0),
    ],
)
def test_11_wind_forces(B, psiT, X, Y, N):
    f = forces(B, state(), [0, 0], (2.0, psiT * DEG))
    assert f["X_A"] == pytest.approx(X, abs=1e-3)
    assert f["Y_A"] == pytest.approx(Y, abs=2e-3)
    assert f["N_A"] == pytest.approx(N, abs=2e-3)


def test_12_apparent_wind():
    from berth_planner_py.ships.wind import apparent_wind

    uA, vA = apparent_wind(0.5, 0.0, 0.0, 2.0, 0.0)
    assert math.hypot(float(uA), float(vA)) == pytest.approx(2.5)
    assert math.atan2(-float(vA), -float(uA)) == pytest.approx(0.0)
    uA, vA = apparent_wind(0.5, 0.1, 0.0, 0.0, 0.0)
    assert math.hypot(float(uA), float(vA)) == pytest.approx(0.510, abs=1e-3)
    assert math.atan2(-float(vA), -float(uA)) / DEG == pytest.approx(11.3, abs=0.05)


@pytest.mark.parametrize("ship, Y", [("A", -2.121), ("B", -2.910)])
def test_13_hull_pure_sway(ship, Y):
    f = forces(build_model(ship), state(v=0.1), [0.0] * build_model(ship).n_act)
    assert f["Y_H"] == pytest.approx(Y, rel=0.002)
    assert abs(f["N_H"]) < 1e-9 and abs(f["X_H"]) < 1e-9


@pytest.mark.parametrize("ship, N", [("A", -0.444), ("B", -0.402)])
def test_14_hull_pure_yaw(ship, N):
    f = forces(build_model(ship), state(r=0.05), [0.0] * build_model(ship).n_act)
    assert f["N_H"] == pytest.approx(N, rel=0.003)
    assert abs(f["Y_H"]) < 1e-9


@pytest.mark.parametrize("ship, udot", [("A", 7.53e-3), ("B", 3.49e-3)])
def test_15_eom_unit_surge_force(ship, udot):
    m = build_model(ship).masses
    assert 1.0 / (m["m"] + m["mx"]) == pytest.approx(udot, rel=0.002)


def test_15_eom_accelerates_by_applied_force(A):
    # hull and all actuators off, at rest: the only force is the propeller's bollard thrust
    xdot = np.asarray(A.f([0.0] * 6, [0.0, 0.0, 10.0, 0.0], [0.0] * 4)).ravel()
    f = forces(A, state(), [0, 0, 10, 0])
    Xsum = f["X_H"] + f["X_P"] + f["X_R"] + f["X_A"]
    assert xdot[1] == pytest.approx(Xsum * 7.53e-3, rel=0.002)


def test_16_ship_A_turn(A):
    s = run_hold(A, [20 * DEG, 20 * DEG, 10.0, 0.0], 600.0)
    assert s[5] / DEG == pytest.approx(3.9, rel=0.05)
    assert s[1] == pytest.approx(0.27, rel=0.05)
    assert s[3] == pytest.approx(-0.079, rel=0.05)


@pytest.mark.parametrize(
    "u, expected",
    [
        (0.0, {"X_P": -0.8695, "Y_P": -0.1186, "N_P": 0.1434}),
        (0.1, {"X_P": -1.065, "Y_P": -0.2189, "N_P": 0.2628}),
        (0.3, {"X_P": -1.247, "Y_P": -0.602, "N_P": 0.7189, "Y_R": 0.01116, "N_R": -0.01626}),
    ],
)
def test_17_ship_B_astern(B, u, expected):
    """Propeller at -10 rps, rudder +10 deg: Hachii's thrust and side force, Kitagawa's
    rudder inflow."""
    f = forces(B, state(u=u), [10 * DEG, -10.0])
    for k, v in expected.items():
        assert f[k] == pytest.approx(v, rel=0.02), k


@pytest.mark.parametrize(
    "n, Y, N", [(1.0, -0.0788, 0.1149), (2.0, -0.0740, 0.1079), (3.0, -0.1603, 0.2336)]
)
def test_18_ship_B_low_ahead_rate_at_speed(B, n, Y, N):
    """u = 0.4 m/s, rudder +10 deg: below about 2.5 rps K_T <= 0 and the rudder sees
    Kitagawa's inflow (with C_PR), above it the propeller's jet."""
    f = forces(B, state(u=0.4), [10 * DEG, n])
    assert f["Y_R"] == pytest.approx(Y, rel=0.02)
    assert f["N_R"] == pytest.approx(N, rel=0.02)
