"""Direct multiple shooting transcription, built ONCE per (ship, port, options).

Decision variables (scaled): states at the N+1 knots, actual actuator positions at the knots
(linear ramps in between, slope bounded by the planning rate), and the free final time tf.
Each segment is integrated with ``rk4_substeps`` RK4 steps of the ship model and mapped over
the segments. Requests change only parameters (goal, wind and current, collision
half-planes per sample) and bounds (start state, start actuators).

Two evaluation modes (``PlannerOptions.codegen``): compiled C oracles (``compiled.py``;
the segment is an MX graph of calls to the SX ship model, so the generated derivative code
is many small functions that compile in about a minute), or CasADi's virtual machine (the
segment expanded to one SX function, the faster choice without a compiler).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .actuators import ActuatorLimits
from .compiled import find_compiler
from .constraints import band_function, domain_function, winding_function
from .domain import DomainParams
from .problem import PlannerOptions
from .problem.layout import (
    BAND_SCALE,
    HOLD_SCALE,
    STATE_SCALE,
    TF_SCALE,
    ParameterLayout,
    VariableLayout,
    constraint_layout,
    uses_terminal_hold,
)
from .ships.model import IPSI, IR, IU, IV, IX, IY, N_ENVIRONMENT, ShipModel

#: Weight of the actuator-rate regulariser of the minimum-time objective (docs/nlp.md,
#: "Objective").
W_RATE = 1e-2
#: How the segment function is mapped over the segments with ``PlannerOptions.threads``
#: > 1: in threads, by the virtual machine and by the generated C code alike (POSIX
#: threads; the Jacobian of the segments is a threaded map too: 7.1 -> 4.2 ms per Jacobian
#: with 2 threads on this machine, docs/decisions.md "Evaluation back-end").
MAP_MODE = "thread"


def stage_function(model: ShipModel, M: int, expand: bool = True) -> ca.Function:
    """(x_k, a_k, a_k1, h, w) -> (x_{k+1}, X_sub (6 x M)): M RK4 steps over a segment of
    length h in the environment w (``ships.model.ENVIRONMENT_NAMES``) with actuators
    ramping linearly from a_k to a_k1. ``expand``: one SX function;
    otherwise an MX graph calling the model's SX function 4 M times (for code generation)."""
    na = model.n_act
    sym = ca.SX.sym if expand else ca.MX.sym
    x = sym("x", 6)
    a0 = sym("a0", na)
    a1 = sym("a1", na)
    h = sym("h")
    w = sym("w", N_ENVIRONMENT)
    dt = h / M
    xs = []
    xi = x
    for j in range(M):

        def act(frac):
            return a0 + (a1 - a0) * frac

        f0, fm, f1 = j / M, (j + 0.5) / M, (j + 1.0) / M
        k1 = model.f(xi, act(f0), w)
        k2 = model.f(xi + dt / 2 * k1, act(fm), w)
        k3 = model.f(xi + dt / 2 * k2, act(fm), w)
        k4 = model.f(xi + dt * k3, act(f1), w)
        xi = xi + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xs.append(xi)
    F = ca.Function("segment", [x, a0, a1, h, w], [xi, ca.horzcat(*xs)])
    return F.expand() if expand else F


class Transcription:
    """The NLP of one planner configuration: ``nlp`` (x = scaled V, p = P, f, g) with the
    layouts of its vectors (``variables``, ``params``, ``constraints``) and ``g_fn(V, P)``.
    Solving it is the solver backends' job (``solvers/``)."""

    def __init__(
        self,
        model: ShipModel,
        limits: ActuatorLimits,
        dom: DomainParams,
        options: PlannerOptions,
        rings: list[np.ndarray] | None = None,
    ) -> None:
        """``rings``: the water polygon's exterior and holes (only for the literal
        winding-number baseline, ``collision_formulation="winding"``)."""
        self.options = options
        N, M = options.n_segments, options.rk4_substeps
        na = model.n_act
        self.N, self.M, self.na = N, M, na
        self.S = N * M + 1  # collision/band samples: start + every RK4 sub-step end
        self.m = options.collision_faces
        a_scale = np.maximum(np.maximum(np.abs(limits.lo), np.abs(limits.hi)), 1e-3)
        self.variables = VariableLayout(N, na, a_scale)
        self.params = ParameterLayout(self.S, self.m)
        self.free = np.array([f is None for f in limits.fixed])
        self.terminal_hold = uses_terminal_hold(options, limits.names)
        self.constraints = constraint_layout(
            options, int(self.free.sum()), dom.n_vertices, self.terminal_hold
        )
        self.domain_f: ca.Function | None = None  # one sample's ship-domain constraints
        self.compiled = options.codegen != "off" and find_compiler() is not None
        V = ca.MX.sym("V", self.variables.nv)
        P = ca.MX.sym("P", self.params.size)
        X, A, tf = self.variables.symbolic(V)
        goal, env, normals, offsets = self.params.symbolic(P)
        F = stage_function(model, M, expand=not self.compiled)
        Fm = F.map(N, MAP_MODE, options.threads) if options.threads > 1 else F.map(N)
        h = tf / N
        Xend, Xsub = Fm(X[:, :N], A[:, :N], A[:, 1:], h, env)
        rows: dict[str, ca.MX] = {}
        rows["dynamics"] = (Xend - X[:, 1:]) / ca.DM(STATE_SCALE)
        rate_ref = limits.plan_rate * (options.tf_max / N)
        dA = A[:, 1:] - A[:, :N]
        idx = [i for i in range(na) if self.free[i]]
        K = ca.DM(limits.plan_rate[idx])
        scale = ca.DM(1.0 / rate_ref[idx])
        rows["actuator_rate"] = ca.vertcat(
            (dA[idx, :] - K * h) * scale, (-dA[idx, :] - K * h) * scale
        )
        samples = ca.horzcat(X[:, 0], Xsub)
        L = model.params["principal"]["L"]
        if "speed_band" in self.constraints:
            # the start is data (it may sit just outside the band after a disturbance)
            band = band_function(options.speed_band, L).map(self.S - 1, "serial")
            rows["speed_band"] = BAND_SCALE * band(Xsub, goal)
        if "collision" in self.constraints and options.collision_formulation == "winding":
            # the paper: every domain vertex at every knot after the start winds 2 pi. As
            # an equality (10 per knot) IPOPT refuses it outright (more equalities than
            # free variables), so the same test as an inequality: winding >= pi (inside)
            wind_f = winding_function(dom, rings).map(N, "serial")
            rows["collision"] = np.pi - wind_f(X[:, 1:])
        elif "collision" in self.constraints:
            self.domain_f = domain_function(dom, self.m, options.collision_margin)
            rows["collision"] = self.domain_f.map(self.S, "serial")(samples, normals, offsets)
        xN = X[:, N]
        tol = options.goal_tolerance
        pos_err2 = (xN[IX] - goal[0]) ** 2 + (xN[IY] - goal[1]) ** 2
        # in metres and radians (the goal heading parameter is on the branch of the guess)
        rows["terminal_position"] = (pos_err2 - tol.position**2) / (2 * tol.position)
        rows["terminal_heading"] = xN[IPSI] - goal[2]
        if self.terminal_hold:
            xdot = model.f(xN, A[:, N], env)
            rows["terminal_hold"] = ca.vertcat(xdot[IU], xdot[IV], xdot[IR]) / ca.DM(HOLD_SCALE)
        g = []
        for name, block in self.constraints.blocks.items():
            expr = ca.vec(rows.pop(name))
            assert expr.numel() == block.size, f"constraint block {name}: {expr.numel()} rows"
            g.append(expr)
        assert not rows, f"constraints without a block: {sorted(rows)}"
        if options.objective == "min_time":
            nf = max(len(idx), 1)
            J = tf / TF_SCALE
            if idx:
                J += W_RATE * ca.sumsqr(dA[idx, :] * scale) / (N * nf)
        else:  # the paper's product objective (degenerate under a terminal equality)
            ref = ca.vertcat(goal[0], 0, goal[1], 0, goal[2], 0)
            d = X - ca.repmat(ref, 1, N + 1)
            e2 = ca.sum1(d[[IX, IU, IY, IV, IR], :] ** 2) + 2 * (1 - ca.cos(d[IPSI, :]))
            w_trap = np.full(N + 1, 1.0)
            w_trap[[0, -1]] = 0.5
            J = e2[N] * ca.dot(ca.DM(w_trap), e2.T) * h
        self.g = ca.vertcat(*g)
        self.nlp = {"x": V, "p": P, "f": J, "g": self.g}
        self.g_fn = ca.Function("g", [V, P], [self.g])

    @property
    def lbg(self) -> np.ndarray:
        return self.constraints.lbg

    @property
    def ubg(self) -> np.ndarray:
        """Upper bounds of g without a request (``problem.constraint_upper_bounds``)."""
        return self.constraints.ubg
