"""The ship model, written once as CasADi functions and shared by the NLP, the simulator and
the mock ship.

State (lab order; docs/ship_model.md, "State and frames"): x = [x0, u, y0, v, psi, r]
(m, m/s, m, m/s, rad, rad/s) in the MMG earth frame / ship frame at midship. Actuator
positions ``a`` in the order of :attr:`ShipModel.actuator_names` (rad, rps). Environment
``w`` = [U_T, psi_T, c_x, c_y]: true wind speed [m/s] and the direction it blows from,
clockwise from x0 [rad], and a uniform current's velocity over ground in the earth frame
[m/s], frozen for a plan (:func:`environment`). The hull, propeller and rudder forces act
in the velocity through the water, the wind forces in the velocity over ground.

The simulated ship may meet more than the planner's model: ``ShipModel.f_disturbed`` adds
per-group model errors (docs/disturbances.md). With unit errors it is ``f`` exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import casadi as ca
import numpy as np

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
#: Model-error groups of ``f_disturbed``: each multiplies the forces of its part of the
#: model (``added_mass``: m_x, m_y and the yaw inertia I_zG + J_z, lumped in the data;
#: ``propeller``: its thrust coefficient, so the rudders' slipstream feels it too).
ERROR_GROUPS = ("hull", "added_mass", "propeller", "rudder", "bow_thruster", "wind")
_GROUP_FORCES = {
    "hull": ("X_H", "Y_H", "N_H"),
    "rudder": ("X_R", "Y_R", "N_R"),
    "bow_thruster": ("Y_BT", "N_BT"),
    "wind": ("X_A", "Y_A", "N_A"),
}
#: The environment ``w`` of the model, frozen for a plan: true wind (speed [m/s],
#: direction it blows from [rad]) and the current's velocity over ground in the earth
#: frame (x0, y0 components [m/s]).
ENVIRONMENT_NAMES = ("wind_speed", "wind_direction", "current_x", "current_y")
N_ENVIRONMENT = len(ENVIRONMENT_NAMES)
#: The disturbance vector ``d`` of ``f_disturbed`` and the simulator: the environment,
#: then the model-error factors of ERROR_GROUPS (1 = none).
DISTURBANCE_NAMES = (*ENVIRONMENT_NAMES, *(f"error_{g}" for g in ERROR_GROUPS))
N_DISTURBANCE = len(DISTURBANCE_NAMES)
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


def _forces(p: ShipParams, wind_coeffs: dict, x, a, w, ground=None, thrust=None) -> dict:
    """All force components [N, N m] at state x, actuator positions a, wind w (symbolic);
    the wind forces at the velocity of state ``ground`` when given (x is then the velocity
    through the water, ``ground`` the velocity over ground). ``thrust`` (None: 1)
    multiplies the propeller's thrust coefficient: its forces and the slipstream the
    rudders work in."""
    u, v, psi, r = x[IU], x[IV], x[IPSI], x[IR]
    ground = x if ground is None else ground
    names = p.actuator_names
    act = {n: a[i] for i, n in enumerate(names)}
    U = ca.sqrt(u * u + v * v + EPS_SPEED**2)
    out = dict.fromkeys(FORCE_NAMES, 0.0)
    out["X_H"], out["Y_H"], out["N_H"] = hull_forces(p.data, u, v, r, U)
    prop = propeller_forces(p.data, u, v, r, U, act["n_prop"])
    if thrust is not None:
        for k in ("X", "Y", "N", "KTn2"):
            prop[k] = prop[k] * thrust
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
    out["X_A"], out["Y_A"], out["N_A"] = wind_forces(
        p.data, wind_coeffs, ground[IU], ground[IV], psi, w[0], w[1]
    )
    out["KTn2"] = prop["KTn2"]
    out["one_minus_w"] = prop["one_minus_w"]
    out["one_minus_t"] = prop["one_minus_t"]
    return out


def _similar_forces(p: ShipParams, x, a, w, ground=None, thrust=None) -> dict:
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
    g = None if ground is None else ground * s
    F = _forces(ref, coeffs, x * s, a * k_act, w_ref, g, thrust)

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

    def _all_forces(self, x, a, w, ground=None, thrust=None) -> dict:
        if self.params.froude_ratio == 1.0:
            return _forces(self.params, self.wind_coeffs, x, a, w, ground, thrust)
        return _similar_forces(self.params, x, a, w, ground, thrust)

    def _forces_in_current(self, x, a, w, thrust=None) -> tuple[dict, object, object]:
        """(forces, u_c, v_c) at state x (velocity over ground) in the environment w
        (ENVIRONMENT_NAMES): the hull, propeller and rudder forces at the velocity through
        the water, the wind forces at the velocity over ground; (u_c, v_c) the current's
        body-frame components. ``thrust``: factor on the propeller's thrust coefficient."""
        psi = x[IPSI]
        uc = w[2] * ca.cos(psi) + w[3] * ca.sin(psi)
        vc = -w[2] * ca.sin(psi) + w[3] * ca.cos(psi)
        xw = ca.vertcat(x[IX], x[IU] - uc, x[IY], x[IV] - vc, psi, x[IR])
        return self._all_forces(xw, a, w[:2], ground=x, thrust=thrust), uc, vc

    def _dynamics(self, x, a, w, errors=None):
        """xdot at state x (velocity over ground), actuators a, environment w
        (ENVIRONMENT_NAMES) and model-error factors ``errors`` by ERROR_GROUPS (None:
        none); see :attr:`f`."""
        thrust = None if errors is None else errors["propeller"]
        F, uc, vc = self._forces_in_current(x, a, w, thrust)
        added_mass = 1.0
        if errors is not None:
            for group, names in _GROUP_FORCES.items():
                for k in names:
                    F[k] = F[k] * errors[group]
            added_mass = errors["added_mass"]
        r = x[IR]
        du, dv, dr = self._accelerations(F, x[IU] - uc, x[IV] - vc, r, added_mass)
        return self._xdot(x, du + r * vc, dv - r * uc, dr)

    @cached_property
    def _sym(self):
        x = ca.SX.sym("x", 6)
        a = ca.SX.sym("a", self.n_act)
        w = ca.SX.sym("w", N_ENVIRONMENT)
        return x, a, w

    @cached_property
    def forces(self) -> ca.Function:
        """forces(x, a, w) -> the components in FORCE_NAMES plus KTn2, 1-w, 1-t at state x
        (velocity over ground) in the environment w (ENVIRONMENT_NAMES)."""
        x, a, w = self._sym
        F = self._forces_in_current(x, a, w)[0]
        keys = [*FORCE_NAMES, "KTn2", "one_minus_w", "one_minus_t"]
        return ca.Function("forces", [x, a, w], [ca.SX(F[k]) for k in keys], ["x", "a", "w"], keys)

    def _accelerations(self, F: dict, u, v, r, added_mass=1.0):
        """(du/dt, dv/dt, dr/dt) of the equations of motion about midship for forces F at
        velocities u, v [m/s], r [rad/s] (docs/ship_model.md, "Equations of motion");
        ``added_mass`` multiplies m_x, m_y and I_zG + J_z."""
        mp = self.masses
        m, xG = mp["m"], mp["xG"]
        mx, my, IJ = (mp[k] * added_mass for k in ("mx", "my", "IJ"))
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
        return udot, vdot, rdot

    @staticmethod
    def _xdot(x, udot, vdot, rdot):
        u, v, psi, r = x[IU], x[IV], x[IPSI], x[IR]
        return ca.vertcat(
            u * ca.cos(psi) - v * ca.sin(psi),
            udot,
            u * ca.sin(psi) + v * ca.cos(psi),
            vdot,
            r,
            rdot,
        )

    @cached_property
    def f(self) -> ca.Function:
        """f(x, a, w) -> xdot: kinematics plus the equations of motion about midship, in
        the environment w (ENVIRONMENT_NAMES: wind and current, frozen for a plan).

        x holds the velocity over ground. A current uniform in space and fixed in the earth
        frame, c = (c_x, c_y), has body components (u_c, v_c) = R(psi)^T c; the equations
        of motion hold in the velocity through the water (u - u_c, v - v_c, r) (Fossen
        2011, Handbook of Marine Craft Hydrodynamics and Motion Control, Sec. 10.3: an
        irrotational current), whose rate differs from the rate over ground by
        d(u_c, v_c)/dt = (r v_c, -r u_c). A slowly varying current's own rate is
        neglected. The propeller and rudder inflow is the water's (the current enters
        them through u - u_c, v - v_c); the wind forces see the velocity over ground. With
        no current, the velocities through the water and over ground are the same."""
        x, a, w = self._sym
        xdot = self._dynamics(x, a, w)
        return ca.Function("f_" + self.name, [x, a, w], [xdot], ["x", "a", "w"], ["xdot"])

    @cached_property
    def f_disturbed(self) -> ca.Function:
        """f_disturbed(x, a, d) -> xdot of :attr:`f` with the disturbance vector d
        (DISTURBANCE_NAMES: the environment, then the model-error factors, which multiply
        the forces of their group; ``added_mass`` m_x, m_y and I_zG + J_z; ``propeller``
        the thrust coefficient, which the rudders' slipstream carries too)."""
        x = ca.SX.sym("x", 6)
        a = ca.SX.sym("a", self.n_act)
        d = ca.SX.sym("d", N_DISTURBANCE)
        errors = dict(zip(ERROR_GROUPS, ca.vertsplit(d[N_ENVIRONMENT:]), strict=True))
        xdot = self._dynamics(x, a, d[:N_ENVIRONMENT], errors)
        return ca.Function("fd_" + self.name, [x, a, d], [xdot], ["x", "a", "d"], ["xdot"])


def environment(wind=(0.0, 0.0), current=(0.0, 0.0)) -> np.ndarray:
    """The environment vector w of the model (ENVIRONMENT_NAMES) from the true ``wind``
    (speed [m/s], direction it blows from [rad]) and the ``current`` over ground (c_x,
    c_y [m/s], earth frame). ``wind`` may already be a whole environment (4 values)."""
    w = np.asarray(wind, float)
    if w.shape == (N_ENVIRONMENT,):
        return w.copy()
    if w.shape != (2,):
        raise ValueError(f"wind: expected (speed, direction), got shape {w.shape}")
    return np.concatenate([w, np.asarray(current, float).reshape(2)])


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
