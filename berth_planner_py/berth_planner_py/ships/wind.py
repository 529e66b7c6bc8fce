"""Wind forces after Fujiwara, Ueno & Nimura 1998 (J. SNAJ 183); docs/ship_model.md, "Wind".

True wind (speed U_T, direction psi_T it blows FROM, clockwise from x0) is converted to the
apparent wind in body axes; the cos/sin of multiples of the apparent angle are computed
from the apparent-wind vector (no atan2), so the forces are smooth at any state.
"""

from __future__ import annotations

import casadi as ca

# Fujiwara regression: coefficient -> (c0, [(term, c_k), ...]); terms are named ratios.
_FUJIWARA = {
    "XX0": (-0.330, [("B*H_BR/A_T", 0.293), ("C/H_C", 0.0193), ("A_OD/L2", 0.682)]),
    "XX1": (
        -1.353,
        [
            ("A_L/(L*B)", 1.700),
            ("L*H_C/A_L", 2.870),
            ("L*H_BR/A_L", -0.463),
            ("A_OD/A_L", -0.570),
            ("A_T/(L*B)", -6.640),
            ("L2/A_T", -0.0123),
            ("L/H_C", 0.0202),
        ],
    ),
    "XX3": (
        0.830,
        [
            ("A_L/(L*H_BR)", -0.413),
            ("A_L/A_T", -0.0827),
            ("L*H_C/A_L", -0.563),
            ("A_OD/A_L", 0.804),
            ("A_OD/L2", -5.670),
            ("C/H_C", 0.0401),
            ("C_BR/L", -0.132),
        ],
    ),
    "XX5": (0.0372, [("A_L/A_OD", -0.0075), ("C_BR/L", -0.103), ("A_L/(L*B)", 0.0921)]),
    "YY1": (
        0.684,
        [
            ("C_BR/L", 0.717),
            ("C/L", -3.220),
            ("A_L/A_OD", 0.0281),
            ("C/H_C", 0.0661),
            ("A_T/(B*H_BR)", 0.298),
        ],
    ),
    "YY3": (
        -0.400,
        [
            ("A_L/(L*B)", 0.282),
            ("L*H_C/A_L", 0.307),
            ("C_BR/L", 0.0519),
            ("B/H_BR", 0.0526),
            ("A_OD/A_L", -0.0814),
            ("A_T/(B*H_BR)", 0.0582),
        ],
    ),
    "YY5": (
        0.122,
        [
            ("A_L/(L*B)", -0.166),
            ("L/H_BR", -0.0054),
            ("C_BR/L", -0.0481),
            ("B2/A_T", -0.0136),
            ("C/L", 0.0864),
            ("C*H_C/A_L", -0.0297),
        ],
    ),
    "NN1": (
        0.299,
        [
            ("C/L", 1.710),
            ("L*H_C/A_L", 0.183),
            ("A_T/A_L", -1.09),
            ("C/H_C", -0.0442),
            ("A_L/(L*B)", -0.289),
            ("A_T/L2", 4.24),
            ("B2/A_T", -0.0646),
            ("C_BR/L", 0.0306),
        ],
    ),
    "NN2": (
        0.117,
        [
            ("C_BR/L", 0.123),
            ("C/L", -0.323),
            ("A_L/A_OD", 0.0041),
            ("A_T/B2", -0.166),
            ("L/H_BR", -0.0109),
            ("A_T/(B*H_BR)", 0.174),
            ("A_L/(L*B)", 0.214),
            ("A_L/L2", -1.06),
        ],
    ),
    "NN3": (0.023, [("C_BR/L", 0.0385), ("A_T/(B*H_BR)", -0.0339), ("A_L/A_T", 0.0023)]),
}


def fujiwara_coefficients(L: float, w: dict) -> dict[str, float]:
    """Wind-force regression coefficients XX0..NN3 from the above-water geometry ``w``
    (A_T, A_L, A_OD, C, C_BR, H_BR, H_C, B_W) and length L."""
    B = w["B_W"]
    A_T, A_L, A_OD = w["A_T"], w["A_L"], w["A_OD"]
    C, C_BR, H_BR, H_C = w["C"], w["C_BR"], w["H_BR"], w["H_C"]
    terms = {
        "B*H_BR/A_T": B * H_BR / A_T,
        "C/H_C": C / H_C,
        "A_OD/L2": A_OD / L**2,
        "A_L/(L*B)": A_L / (L * B),
        "L*H_C/A_L": L * H_C / A_L,
        "L*H_BR/A_L": L * H_BR / A_L,
        "A_OD/A_L": A_OD / A_L,
        "A_T/(L*B)": A_T / (L * B),
        "L2/A_T": L**2 / A_T,
        "L/H_C": L / H_C,
        "A_L/(L*H_BR)": A_L / (L * H_BR),
        "A_L/A_T": A_L / A_T,
        "C_BR/L": C_BR / L,
        "A_L/A_OD": A_L / A_OD,
        "C/L": C / L,
        "A_T/(B*H_BR)": A_T / (B * H_BR),
        "B/H_BR": B / H_BR,
        "L/H_BR": L / H_BR,
        "B2/A_T": B**2 / A_T,
        "C*H_C/A_L": C * H_C / A_L,
        "A_T/A_L": A_T / A_L,
        "A_T/L2": A_T / L**2,
        "A_T/B2": A_T / B**2,
        "A_L/L2": A_L / L**2,
    }
    return {k: c0 + sum(ck * terms[t] for t, ck in lst) for k, (c0, lst) in _FUJIWARA.items()}


EPS_WIND = 1e-3  # m/s, floor of the apparent wind speed


def apparent_wind(u, v, psi, U_T, psi_T):
    """Apparent wind in body axes: (u_A, v_A) air velocity relative to the ship [m/s]."""
    uA = -U_T * ca.cos(psi_T - psi) - u
    vA = -U_T * ca.sin(psi_T - psi) - v
    return uA, vA


def wind_forces(p, coeffs, u, v, psi, U_T, psi_T):
    """(X_A, Y_A, N_A) [N, N, N m]; apparent angle gamma_A = atan2(-v_A, -u_A), clockwise."""
    w = p["wind"]
    L = p["principal"]["L"]
    uA, vA = apparent_wind(u, v, psi, U_T, psi_T)
    UA2 = uA * uA + vA * vA + EPS_WIND**2
    UA = ca.sqrt(UA2)
    c1, s1 = -uA / UA, -vA / UA
    # multiple angles via (c1 + i s1)^k
    cs = [(1.0, 0.0), (c1, s1)]
    for _ in range(4):
        c, s = cs[-1]
        cs.append((c * c1 - s * s1, s * c1 + c * s1))
    qA = 0.5 * w["rho_air"] * UA2
    k = coeffs
    X = qA * w["A_T"] * (k["XX0"] + k["XX1"] * cs[1][0] + k["XX3"] * cs[3][0] + k["XX5"] * cs[5][0])
    Y = -qA * w["A_L"] * (k["YY1"] * cs[1][1] + k["YY3"] * cs[3][1] + k["YY5"] * cs[5][1])
    N = -qA * w["A_L"] * L * (k["NN1"] * cs[1][1] + k["NN2"] * cs[2][1] + k["NN3"] * cs[3][1])
    return X, Y, N
