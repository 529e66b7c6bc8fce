"""Direct multiple shooting transcription, built ONCE per (ship, port, options).

Decision variables (scaled): states at the N+1 knots, actual actuator positions at the knots
(linear ramps in between, slope bounded by the planning rate), and the free final time tf.
Each segment is integrated with ``rk4_substeps`` RK4 steps of the ship model and mapped over
the segments. Requests change only parameters (goal, wind, collision half-planes per sample)
and bounds (start state, start actuators).

Two evaluation back-ends (``PlannerOptions.codegen``): compiled C oracles (``compiled.py``;
the segment is an MX graph of calls to the SX ship model, so the generated derivative code
is many small functions that compile in about a minute), or CasADi's virtual machine (the
segment expanded to one SX function, the faster choice without a compiler).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .actuators import ActuatorLimits
from .compiled import find_compiler, oracle_library
from .constraints import band_function, domain_function, winding_function
from .domain import DomainParams
from .problem import PlannerOptions
from .ships.model import IPSI, IR, IU, IV, IX, IY, ShipModel

#: Variable scales (planner_notes §7): positions, speeds, heading, yaw rate; tf.
STATE_SCALE = np.array([10.0, 0.5, 10.0, 0.5, 1.0, 0.05])
TF_SCALE = 100.0
#: Weight of the actuator-rate regulariser of the minimum-time objective (decisions.md).
W_RATE = 1e-2
#: How the segment function is mapped over the segments by the virtual machine (2 cores).
MAP_MODE = "thread"
MAP_THREADS = 2
#: Terminal "hold" tolerances on du/dt, dv/dt [m/s^2] and dr/dt [rad/s^2], and the scales
#: the accelerations are divided by in the NLP (typical magnitudes, so that a guess that
#: does not hold still is an O(1) violation, not O(1e4): that scaling stalled IPOPT).
HOLD_TOL = (2e-4, 2e-4, 2e-5)
HOLD_SCALE = (1e-2, 1e-2, 1e-3)


def stage_function(model: ShipModel, M: int, expand: bool = True) -> ca.Function:
    """(x_k, a_k, a_k1, h, w) -> (x_{k+1}, X_sub (6 x M)): M RK4 steps over a segment of
    length h with actuators ramping linearly from a_k to a_k1. ``expand``: one SX function;
    otherwise an MX graph calling the model's SX function 4 M times (for code generation)."""
    na = model.n_act
    sym = ca.SX.sym if expand else ca.MX.sym
    x = sym("x", 6)
    a0 = sym("a0", na)
    a1 = sym("a1", na)
    h = sym("h")
    w = sym("w", 2)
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


@dataclass
class Layout:
    """Index bookkeeping of the scaled decision vector V = [X (6, N+1), A (na, N+1), tf]."""

    N: int
    na: int

    @property
    def nx(self) -> int:
        return 6 * (self.N + 1)

    @property
    def nv(self) -> int:
        return self.nx + self.na * (self.N + 1) + 1

    def pack(self, X: np.ndarray, A: np.ndarray, tf: float, a_scale: np.ndarray) -> np.ndarray:
        Xs = (X / STATE_SCALE[:, None]).ravel(order="F")
        As = (A / a_scale[:, None]).ravel(order="F")
        return np.concatenate([Xs, As, [tf / TF_SCALE]])

    def unpack(self, V, a_scale: np.ndarray):
        V = np.asarray(V, dtype=float).ravel()
        X = V[: self.nx].reshape((6, self.N + 1), order="F") * STATE_SCALE[:, None]
        A = V[self.nx : self.nv - 1].reshape((self.na, self.N + 1), order="F") * a_scale[:, None]
        return X, A, float(V[-1] * TF_SCALE)


class SolveMonitor(ca.Callback):
    """IPOPT iteration callback (IPOPT returns ``User_Requested_Stop`` when it says stop).

    - Deadline: stop once ``time.perf_counter()`` passes :attr:`at`. IPOPT's own
      max_wall_time restarts with every solve; this bounds a whole ``Planner.plan`` call.
    - Early stop (optional, :meth:`arm`): once the constraints hold to ``viol`` (NLP
      units), the objective fell by less than ``tol`` (relative) over the last ``window``
      iterations, tf is off its upper bound and not above ``tf_ref`` (warm starts: the
      previous plan's remaining time, plus 5 %), the iterate is handed to ``accept`` (the
      planner's verification); stop if it passes. Minimum-time solves spend most of their
      iterations creeping the last few per cent of tf (decisions.md, "Early stop").
    """

    def __init__(self, nx: int, ng: int, n_p: int) -> None:
        ca.Callback.__init__(self)
        self._n = {"x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "lam_p": n_p, "f": 1}
        self.at = math.inf
        self.reason = ""
        self._accept = None
        self.construct("solve_monitor", {})

    def arm(
        self,
        at: float,
        accept=None,
        lbg=None,
        ubg=None,
        tf_max: float = math.inf,
        window: int = 10,
        tol: float = 1e-3,
        viol: float = 1e-3,
        min_iter: int = 0,
        tf_ref: float = math.inf,
    ) -> None:
        """Set up the next solve; ``accept(x) -> bool`` None disables the early stop."""
        self.at, self.reason, self._accept = at, "", accept
        self._lbg, self._ubg = lbg, ubg
        self._tf_max = min(0.98 * tf_max, 1.05 * tf_ref)
        self._window, self._tol, self._viol, self._min_iter = window, tol, viol, min_iter
        self._f: list[float] = []
        self._tried = -math.inf

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self._n.get(ca.nlpsol_out(i), 0), 1)

    def eval(self, arg):
        if time.perf_counter() > self.at:
            self.reason = "deadline"
            return [1]
        if self._accept is None:
            return [0]
        f = float(arg[1])
        self._f.append(f)
        k = len(self._f) - 1
        if (
            k < max(self._min_iter, self._window)
            or k - self._tried < 5
            or self._f[k - self._window] - f > self._tol * abs(f)
        ):
            return [0]
        x = np.asarray(arg[0]).ravel()
        if x[-1] * TF_SCALE > self._tf_max:
            return [0]
        g = np.asarray(arg[2]).ravel()
        if max(np.max(g - self._ubg), np.max(self._lbg - g)) > self._viol:
            return [0]
        self._tried = k
        if self._accept(x):
            self.reason = "settled"
            return [1]
        return [0]


class Transcription:
    """The NLP of one planner configuration and its IPOPT solvers (cold and warm)."""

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
        self.model = model
        self.limits = limits
        self.dom = dom
        self.options = options
        N, M = options.n_segments, options.rk4_substeps
        na = model.n_act
        self.N, self.M, self.na = N, M, na
        self.S = N * M + 1  # collision/band samples: start + every RK4 sub-step end
        self.m = options.halfplanes
        self.layout = Layout(N, na)
        self.a_scale = np.maximum(np.maximum(np.abs(limits.lo), np.abs(limits.hi)), 1e-3)
        self.free = np.array([f is None for f in limits.fixed])
        self.domain_f: ca.Function | None = None  # one sample's ship-domain constraints
        L = model.params["principal"]["L"]

        V = ca.MX.sym("V", self.layout.nv)
        nx = self.layout.nx
        X = ca.diag(ca.DM(STATE_SCALE)) @ ca.reshape(V[:nx], 6, N + 1)
        A = ca.diag(ca.DM(self.a_scale)) @ ca.reshape(V[nx : self.layout.nv - 1], na, N + 1)
        tf = V[-1] * TF_SCALE
        n_p = 5 + self.S * self.m * 3
        P = ca.MX.sym("P", n_p)
        goal = P[0:3]
        wind = P[3:5]
        Ahp = ca.reshape(P[5 : 5 + 2 * self.S * self.m], self.m, 2 * self.S)
        bhp = ca.reshape(P[5 + 2 * self.S * self.m :], self.m, self.S)

        self.compiled = options.codegen != "off" and find_compiler() is not None
        F = stage_function(model, M, expand=not self.compiled)
        # generated code runs maps serially; the virtual machine can use threads
        Fm = F.map(N) if self.compiled else F.map(N, MAP_MODE, MAP_THREADS)
        h = tf / N
        Xend, Xsub = Fm(X[:, :N], A[:, :N], A[:, 1:], h, wind)
        g, lbg, ubg = [], [], []
        self.g_index: dict[str, tuple[int, int]] = {}

        def add(name, expr, lo, hi):
            start = sum(int(e.numel()) for e in g)
            g.append(ca.vec(expr))
            n = int(expr.numel())
            lbg.append(np.broadcast_to(lo, n).astype(float))
            ubg.append(np.broadcast_to(hi, n).astype(float))
            self.g_index[name] = (start, start + n)

        add("dynamics", (Xend - X[:, 1:]) / ca.DM(STATE_SCALE), 0.0, 0.0)
        rate_ref = limits.plan_rate * (options.tf_max / N)
        dA = A[:, 1:] - A[:, :N]
        idx = [i for i in range(na) if self.free[i]]
        K = ca.DM(limits.plan_rate[idx])
        scale = ca.DM(1.0 / rate_ref[idx])
        add(
            "actuator_rate",
            ca.vertcat((dA[idx, :] - K * h) * scale, (-dA[idx, :] - K * h) * scale),
            -np.inf,
            0.0,
        )
        samples = ca.horzcat(X[:, 0], Xsub)
        if options.speed_band.enabled:
            # the start is data (it may sit just outside the band after a disturbance)
            band = band_function(options.speed_band, L).map(self.S - 1, "serial")
            add("speed_band", 10.0 * band(Xsub, goal), -np.inf, 0.0)
        if options.collision_avoidance and options.collision_formulation == "winding":
            # the paper: every domain vertex at every knot after the start winds 2 pi. As
            # an equality (10 per knot) IPOPT refuses it outright (more equalities than
            # free variables), so the same test as an inequality: winding >= pi (inside)
            wind_f = winding_function(dom, rings).map(N, "serial")
            add("collision", np.pi - wind_f(X[:, 1:]), -np.inf, 0.0)
        elif options.collision_avoidance:
            self.domain_f = domain_function(dom, self.m, options.collision_margin)
            domf = self.domain_f.map(self.S, "serial")
            add("collision", domf(samples, Ahp, bhp), -np.inf, 0.0)
        xN = X[:, N]
        tol = options.goal_tolerance
        pos_err2 = (xN[IX] - goal[0]) ** 2 + (xN[IY] - goal[1]) ** 2
        # in metres and radians (the goal heading parameter is on the branch of the guess)
        add("terminal_position", (pos_err2 - tol.position**2) / (2 * tol.position), -np.inf, 0.0)
        add("terminal_heading", xN[IPSI] - goal[2], -tol.heading, tol.heading)
        hold = options.terminal_hold
        if hold is None:
            hold = "n_bt" in limits.names
        self.terminal_hold = bool(hold)
        if hold:
            xdot = model.f(xN, A[:, N], wind)
            acc = ca.vertcat(xdot[IU], xdot[IV], xdot[IR]) / ca.DM(HOLD_SCALE)
            lim = np.array(HOLD_TOL) / np.array(HOLD_SCALE)
            add("terminal_hold", acc, -lim, lim)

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
        self.lbg = np.concatenate(lbg)
        self.ubg = np.concatenate(ubg)
        self.nlp = {"x": V, "p": P, "f": J, "g": self.g}
        self._solvers: dict[str, ca.Function] = {}
        self._library: str | None = None  # compiled oracles ("" once compiling failed)
        self.n_params = n_p
        self.g_fn = ca.Function("g", [V, P], [self.g])
        self.monitor = SolveMonitor(self.layout.nv, int(self.g.numel()), n_p)

    def solver(self, warm: bool) -> ca.Function:
        """IPOPT on this NLP: cold (linear guess) or warm (a guess close to a solution, e.g.
        the previous plan shifted in time). Both share the compiled oracles."""
        key = "warm" if warm else "cold"
        if key not in self._solvers:
            o = self.options
            opts = {
                "print_time": False,
                "error_on_fail": False,
                "ipopt.print_level": 0,
                "ipopt.sb": "yes",
                "ipopt.tol": 1e-6,
                "ipopt.constr_viol_tol": 1e-6,
                "ipopt.acceptable_tol": 1e-4,
                "ipopt.acceptable_constr_viol_tol": 1e-5,
                "ipopt.acceptable_iter": 8,
                "ipopt.max_iter": o.max_iter,
                "ipopt.max_wall_time": float(o.max_solve_time),
                "ipopt.linear_solver": "mumps",
                "ipopt.mu_strategy": "adaptive",
                "ipopt.bound_relax_factor": 0.0,
                "ipopt.hessian_approximation": o.hessian,
                # L-BFGS: one factorisation of the KKT system extended by the low-rank
                # update instead of Sherman-Morrison back-solves (~15 % less per iteration)
                "ipopt.limited_memory_aug_solver": "extended",
                "iteration_callback": self.monitor,
            }
            if warm:
                # primal warm start: a small fixed barrier, the guess kept close to its
                # active bounds; no multipliers (measured: 3x fewer iterations than IPOPT's
                # primal-dual warm start, decisions.md "Warm start")
                opts |= {
                    "ipopt.mu_strategy": "monotone",
                    "ipopt.mu_init": 1e-4,
                    "ipopt.bound_push": 1e-5,
                    "ipopt.bound_frac": 1e-5,
                }
            else:
                opts |= {"ipopt.mu_init": 1e-2}
                if o.hessian == "limited-memory":
                    # LOQO's barrier rule: ~10 % fewer L-BFGS iterations than the quality
                    # function (with the exact Hessian: median 25 s against 5.3 s)
                    opts["ipopt.mu_oracle"] = "loqo"
            if self.compiled and self._library is None:
                self._library = oracle_library(self.nlp, hessian=o.hessian == "exact") or ""
            self._solvers[key] = ca.nlpsol(f"berth_{key}", "ipopt", self._library or self.nlp, opts)
        return self._solvers[key]
