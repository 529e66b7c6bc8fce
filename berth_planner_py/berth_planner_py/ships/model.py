"""The ship model, written once as CasADi functions and shared by the NLP, the simulator and
the mock ship.

State (lab order; docs/ship_model.md, "State and frames"): x = [x0, u, y0, v, psi, r]
(m, m/s, m, m/s, rad, rad/s) in the MMG earth frame / ship frame at midship. Actuator
positions ``a`` in the order of :attr:`ShipModel.actuator_names` (rad, rps). Wind ``w`` =
[U_T, psi_T]: true wind speed [m/s] and the direction it blows from, clockwise from x0
[rad], frozen for a plan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import casadi as ca

from .hull import hull_forces
from .params import ShipParams, load_ship
from .propeller import propeller_forces
from .rudder_single import single_rudder_forces
from .rudder_vectwin import vectwin_forces
from .scaling import ACTUATOR_POWERS, FORCE_POWERS, STATE_POWERS
from .smooth import EPS_SPEED
from .thruster import bow_thruster_forces
from .wind import fujiwara_coefficients, wind_forces

STATE_NAMES = ("x", "u", "y", "v", "psi", "r")
IX, IU, IY, IV, IPSI, IR = range(6)
FORCE_NAMES = (
    "X_H",
    "Y_H",
    "N_H",
    "X_P",
    "Y_P",
    "N_P",
    "X_R",
    "Y_R",
    "N_R",
    "Y_BT",
    "N_BT",
    "X_A",
    "Y_A",
    "N_A",
)


def mass_properties(p: ShipParams) -> dict[str, float]:
    """Dimensional m, m_x, m_y [kg], I_zG + J_z [kg m^2], x_G [m]
    (docs/ship_model.md, "Equations of motion")."""
    pr, am = p["principal"], p["added_mass"]
    q = 0.5 * pr["rho"] * pr["L"] ** 2 * pr["d"]
    return {
        "m": pr["m_nd"] * q,
        "mx": am["mx_nd"] * q,
        "my": am["my_nd"] * q,
        "IJ": am["IJ_nd"] * 0.5 * pr["rho"] * pr["L"] ** 4 * pr["d"],
        "xG": pr["xG_nd"] * pr["L"],
    }


def _forces(p: ShipParams, wind_coeffs: dict, x, a, w) -> dict:
    """All force components [N, N m] at state x, actuator positions a, wind w (symbolic)."""
    u, v, psi, r = x[IU], x[IV], x[IPSI], x[IR]
    names = p.actuator_names
    act = {n: a[i] for i, n in enumerate(names)}
    U = ca.sqrt(u * u + v * v + EPS_SPEED**2)
    out = dict.fromkeys(FORCE_NAMES, 0.0)
    out["X_H"], out["Y_H"], out["N_H"] = hull_forces(p.data, u, v, r, U)
    prop = propeller_forces(p.data, u, v, r, U, act["n_prop"])
    out["X_P"], out["Y_P"], out["N_P"] = prop["X"], prop["Y"], prop["N"]
    if p.rudder_model == "vectwin":
        out["X_R"], out["Y_R"], out["N_R"] = vectwin_forces(
            p.data, u, v, r, act["delta_port"], act["delta_stbd"], act["n_prop"], prop
        )
        out["Y_BT"], out["N_BT"] = bow_thruster_forces(p.data, u, act["n_bt"])
    else:
        out["X_R"], out["Y_R"], out["N_R"] = single_rudder_forces(
            p.data, u, v, r, act["delta"], act["n_prop"], prop
        )
    out["X_A"], out["Y_A"], out["N_A"] = wind_forces(p.data, wind_coeffs, u, v, psi, w[0], w[1])
    out["KTn2"] = prop["KTn2"]
    out["one_minus_w"] = prop["one_minus_w"]
    out["one_minus_t"] = prop["one_minus_t"]
    return out


def _similar_forces(p: ShipParams, x, a, w) -> dict:
    """The forces of a ship of another length than ``REFERENCE_LENGTH``: those of its
    reference copy at the Froude-similar state, actuators and wind, scaled back
    (docs/scaling.md). The same as evaluating the scaled coefficients with every smoothing
    width scaled too."""
    lam = p.froude_ratio
    ref = p.reference
    s = ca.DM([lam**-k for k in STATE_POWERS])
    k_act = ca.DM([lam ** -ACTUATOR_POWERS[spec.unit][0] for spec in p.actuators])
    w_ref = ca.vertcat(w[0] / math.sqrt(lam), w[1])
    coeffs = fujiwara_coefficients(ref["principal"]["L"], ref["wind"])
    F = _forces(ref, coeffs, x * s, a * k_act, w_ref)

    def power(name: str) -> float:  # forces by their first letter; 1-w, 1-t dimensionless
        if name in FORCE_POWERS:
            return FORCE_POWERS[name]
        return FORCE_POWERS[name[0]] if name in FORCE_NAMES else 0.0

    return {k: v * lam ** power(k) for k, v in F.items()}


@dataclass(eq=False)
class ShipModel:
    """A ship's 3-DOF low-speed MMG dynamics as CasADi functions (built once, SX, expanded).

    ``f(x, a, w) -> xdot`` is the single source of truth for the planner, the simulator and
    the mock ship. Use :func:`build_model` to construct one.
    """

    params: ShipParams
    masses: dict[str, float] = field(init=False)
    wind_coeffs: dict[str, float] = field(init=False)

    def __post_init__(self) -> None:
        self.masses = mass_properties(self.params)
        self.wind_coeffs = fujiwara_coefficients(self.params["principal"]["L"], self.params["wind"])

    @property
    def name(self) -> str:
        return self.params.name

    @property
    def actuator_names(self) -> tuple[str, ...]:
        return self.params.actuator_names

    @property
    def n_act(self) -> int:
        return len(self.params.actuators)

    @cached_property
    def _sym(self):
        x = ca.SX.sym("x", 6)
        a = ca.SX.sym("a", self.n_act)
        w = ca.SX.sym("w", 2)
        if self.params.froude_ratio == 1.0:
            return x, a, w, _forces(self.params, self.wind_coeffs, x, a, w)
        return x, a, w, _similar_forces(self.params, x, a, w)

    @cached_property
    def forces(self) -> ca.Function:
        """forces(x, a, w) -> the components in FORCE_NAMES plus KTn2, 1-w, 1-t."""
        x, a, w, F = self._sym
        keys = [*FORCE_NAMES, "KTn2", "one_minus_w", "one_minus_t"]
        return ca.Function("forces", [x, a, w], [ca.SX(F[k]) for k in keys], ["x", "a", "w"], keys)

    @cached_property
    def f(self) -> ca.Function:
        """f(x, a, w) -> xdot: kinematics plus the equations of motion about midship."""
        x, a, w, F = self._sym
        mp = self.masses
        m, mx, my, IJ, xG = mp["m"], mp["mx"], mp["my"], mp["IJ"], mp["xG"]
        u, v, psi, r = x[IU], x[IV], x[IPSI], x[IR]
        X = F["X_H"] + F["X_P"] + F["X_R"] + F["X_A"]
        Y = F["Y_H"] + F["Y_P"] + F["Y_R"] + F["Y_A"] + F["Y_BT"]
        N = F["N_H"] + F["N_P"] + F["N_R"] + F["N_A"] + F["N_BT"]
        Izm = IJ + xG * xG * m
        Yt = Y - (m + mx) * u * r
        Nt = N - xG * m * u * r
        det = (m + my) * Izm - (xG * m) ** 2
        udot = (X + (m + my) * v * r + xG * m * r * r) / (m + mx)
        vdot = (Izm * Yt - xG * m * Nt) / det
        rdot = ((m + my) * Nt - xG * m * Yt) / det
        xdot = ca.vertcat(
            u * ca.cos(psi) - v * ca.sin(psi),
            udot,
            u * ca.sin(psi) + v * ca.cos(psi),
            vdot,
            r,
            rdot,
        )
        return ca.Function("f_" + self.name, [x, a, w], [xdot], ["x", "a", "w"], ["xdot"])


_CACHE: dict[tuple, ShipModel] = {}


def build_model(
    ship: str | Path | ShipParams,
    saturation_profile: str | None = None,
    mismatch: dict[str, float] | None = None,
) -> ShipModel:
    """The model of a built-in ship (``"A"``, ``"B"``), a YAML path or parsed params.

    ``mismatch`` scales coefficients (``{"hull": 1.1}``, ``{"hull.Yv": 0.9}``) for robustness
    tests. Models of built-in ships and files are cached: the CasADi graph is built once.
    """
    if isinstance(ship, ShipParams):
        params = ship
        key = None
    else:
        key = (str(ship), saturation_profile, tuple(sorted((mismatch or {}).items())))
        if key in _CACHE:
            return _CACHE[key]
        params = load_ship(ship, saturation_profile)
    if mismatch:
        params = params.scaled(mismatch)
    model = ShipModel(params)
    if key is not None:
        _CACHE[key] = model
    return model
