"""IPOPT backend (through CasADi's nlpsol): a cold and a warm-start solver on one NLP,
sharing the compiled oracles (docs/nlp.md, "Solver and tolerances", "Warm start")."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import casadi as ca
import numpy as np

from ..compiled import compiled_functions, oracle_library
from ..problem import PlannerOptions
from ..transcription import Transcription
from .base import NlpInstance, SolveKind, SolveOutcome
from .monitor import EarlyStop, StopMonitor, dual_infeasibility

#: IPOPT's return status (renamed where the monitor stopped it) -> how the solve ended.
STATUS_KINDS = {
    "Solve_Succeeded": SolveKind.CONVERGED,
    "Solved_To_Acceptable_Level": SolveKind.ACCEPTABLE,
    "Stopped_Early_Objective_Settled": SolveKind.SETTLED,
    "Stopped_Early_First_Verified": SolveKind.SETTLED,
    "Stopped_Early_Stationary": SolveKind.SETTLED,
    "Maximum_Wall_Time_Exceeded": SolveKind.LIMIT,
    "Maximum_WallTime_Exceeded": SolveKind.LIMIT,  # IPOPT's own max_wall_time
    "Maximum_Iterations_Exceeded": SolveKind.LIMIT,
    "Search_Direction_Becomes_Too_Small": SolveKind.LIMIT,
    "Infeasible_Problem_Detected": SolveKind.INFEASIBLE,
    "Restoration_Failed": SolveKind.INFEASIBLE,
}
#: ``User_Requested_Stop`` by the monitor, renamed by the monitor's reason.
STOP_STATUS = {
    "deadline": "Maximum_Wall_Time_Exceeded",  # the deadline of the whole plan call
    "settled": "Stopped_Early_Objective_Settled",
    "verified": "Stopped_Early_First_Verified",  # a warm solve's first verified iterate
    "stationary": "Stopped_Early_Stationary",  # nearly stationary (dual infeasibility)
    "iterations": "Maximum_Iterations_Exceeded",  # the instance's own iteration limit
}


class _Callback(ca.Callback):
    """IPOPT's iteration callback: asks the current :class:`StopMonitor` (IPOPT then
    returns ``User_Requested_Stop``); ``gradient(x, lam_g)`` is grad_x of the Lagrangian
    of the current solve (None: the monitor gets no dual infeasibility)."""

    def __init__(self, nx: int, ng: int, n_p: int) -> None:
        ca.Callback.__init__(self)
        self._n = {"x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "lam_p": n_p, "f": 1}
        self.monitor = StopMonitor()
        self.gradient: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
        self.construct("solve_monitor", {})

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
        x, lam_x, lam_g = (lambda i=i: np.asarray(arg[i]).ravel() for i in (0, 3, 4))
        dual = None
        if self.gradient is not None:
            grad = self.gradient

            def dual() -> float:
                return dual_infeasibility(grad(x(), lam_g()), lam_x(), lam_g())

        stop = self.monitor.step(float(arg[1]), x, lambda: np.asarray(arg[2]).ravel(), dual)
        return [1 if stop else 0]


#: Slack push and fraction of a warm solve: its variables start within 1e-5 of their
#: bounds (actuators at their limits stay there), the slacks of its inequality rows this
#: far inside theirs. Left to IPOPT, the slacks take the variables' 1e-5 and the first
#: steps were cut to 2-20 % by the fraction-to-the-boundary rule: on 18 warm replans of
#: the six paper cases 88 iterations against 167, tf 0.1-0.3 % longer
#: (docs/decisions.md, "Warm start").
WARM_SLACK_PUSH = 3e-3


#: Two settings of a replan (a warm solve from the planner's own plan) that cut its cost
#: and change its iterates only by rounding (docs/decisions.md, "Warm start"): the NLP as
#: transcribed (IPOPT's gradient-based scaling of rows whose gradient exceeds 100 at the
#: start changed no replan of the bench and cost a Jacobian evaluation of its own), and
#: the L-BFGS update applied by Sherman-Morrison back-solves (cheaper than the extended KKT
#: system while the memory is short: replans of the bench 6 % faster; the cold solves'
#: 30-50 iterations 17 % slower per iteration). Other warm solves (a failed solve's retry)
#: keep both as cold ones do.
REPLAN_LINEAR_ALGEBRA = {
    "ipopt.nlp_scaling_method": "none",
    "ipopt.limited_memory_aug_solver": "sherman-morrison",
}


def ipopt_options(options: PlannerOptions, warm: bool, replan: bool = False) -> dict:
    """IPOPT options of a cold (linear guess) or warm (a guess close to a solution) solve;
    ``replan``: a warm solve from the planner's own plan (``NlpInstance.replan``)."""
    opts = {
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.tol": 1e-6,
        "ipopt.constr_viol_tol": 1e-6,
        "ipopt.acceptable_tol": 1e-4,
        "ipopt.acceptable_constr_viol_tol": 1e-5,
        "ipopt.acceptable_iter": 8,
        "ipopt.max_iter": options.max_iter,
        "ipopt.max_wall_time": float(options.max_solve_time),
        "ipopt.linear_solver": "mumps",
        "ipopt.mu_strategy": "adaptive",
        "ipopt.bound_relax_factor": 0.0,
        "ipopt.hessian_approximation": options.hessian,
        # L-BFGS: one factorisation of the KKT system extended by the low-rank update
        # instead of Sherman-Morrison back-solves (cold solves ~15 % less per iteration;
        # replans take the back-solves, REPLAN_LINEAR_ALGEBRA)
        "ipopt.limited_memory_aug_solver": "extended",
    }
    if warm:
        # primal warm start: a small fixed barrier, no multipliers (measured: 3x fewer
        # iterations than IPOPT's primal-dual warm start, docs/decisions.md "Warm start");
        # the guess kept close to its bounds, the slacks of its rows pushed apart
        warm = {"ipopt.mu_strategy": "monotone", "ipopt.mu_init": 1e-4}
        if replan:
            warm |= REPLAN_LINEAR_ALGEBRA
        return (
            opts
            | warm
            | {
                "ipopt.bound_push": 1e-5,
                "ipopt.bound_frac": 1e-5,
                "ipopt.slack_bound_push": WARM_SLACK_PUSH,
                "ipopt.slack_bound_frac": WARM_SLACK_PUSH,
            }
        )
    opts["ipopt.mu_init"] = 1e-2
    if options.hessian == "limited-memory":
        # LOQO's barrier rule: ~10 % fewer L-BFGS iterations than the quality function
        # (with the exact Hessian: median 25 s against 5.3 s)
        opts["ipopt.mu_oracle"] = "loqo"
    return opts


#: The IPOPT instances of a backend: from a linear guess, warm (a guess close to a
#: solution), and a replan from the planner's own plan (warm, ``REPLAN_LINEAR_ALGEBRA``).
SOLVER_KINDS = ("cold", "warm", "replan")


class IpoptBackend:
    """IPOPT on one transcription's NLP, the oracles compiled to C when possible."""

    name = "ipopt"

    def __init__(self, tr: Transcription) -> None:
        self.tr = tr
        self.options = tr.options
        self._solvers: dict[str, ca.Function] = {}  # by SOLVER_KINDS
        self._library: str | None = None  # compiled oracles ("" once compiling failed)
        self._callback = _Callback(tr.variables.nv, tr.constraints.size, tr.params.size)
        self._gradient: ca.Function | None = None  # _lagrangian_gradient, built on first use

    def prepare(self, warm: bool) -> None:
        for kind in ("warm", "replan") if warm else ("cold",):
            self._solver(kind)
        self._lagrangian_gradient()

    def _solver(self, kind: str) -> ca.Function:
        """The IPOPT instance of a kind of solve (SOLVER_KINDS), built on first use."""
        if kind not in self._solvers:
            warm, replan = kind != "cold", kind == "replan"
            opts = {
                "print_time": False,
                "error_on_fail": False,
                "iteration_callback": self._callback,
                **ipopt_options(self.options, warm, replan),
            }
            if self.tr.compiled and self._library is None:
                exact = self.options.hessian == "exact"
                self._library = oracle_library(self.tr.nlp, hessian=exact) or ""
            nlp = self._library or self.tr.nlp
            self._solvers[kind] = ca.nlpsol(f"berth_{kind}", "ipopt", nlp, opts)
        return self._solvers[kind]

    def _lagrangian_gradient(self) -> ca.Function:
        """(x, p, lam_g) -> grad_x (f + lam_g' g): the stationarity test's gradient, compiled
        when the oracles are (a small library, built in about a second). IPOPT's own
        ``nlp_grad`` also returns the gradient in p: 2.25 against 1.41 ms per call here."""
        if self._gradient is None:
            nlp = self.tr.nlp
            lam_g = ca.MX.sym("lam_g", self.tr.constraints.size)
            lagrangian = nlp["f"] + ca.dot(lam_g, nlp["g"])
            grad = ca.Function(
                "lagrangian_gradient",
                [nlp["x"], nlp["p"], lam_g],
                [ca.gradient(lagrangian, nlp["x"])],
            )
            compiled = compiled_functions([grad], "lagrangian") if self.tr.compiled else None
            self._gradient = compiled["lagrangian_gradient"] if compiled else grad
        return self._gradient

    def constraint_values(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        """g(x, p) by the solver's own oracle (compiled when the NLP is; the transcription's
        ``g_fn`` runs on CasADi's virtual machine, ~5 ms at N = 30)."""
        g = self._solver("cold").get_function("nlp_g")
        return np.asarray(g(x, p)).ravel()

    def solve(
        self, instance: NlpInstance, deadline: float = math.inf, early_stop: EarlyStop | None = None
    ) -> SolveOutcome:
        kind = "replan" if instance.replan else "warm" if instance.warm else "cold"
        solver = self._solver(kind)
        monitor = StopMonitor(deadline, early_stop, instance.lbg, instance.ubg, instance.max_iter)
        self._callback.monitor = monitor
        lagrangian_gradient = self._lagrangian_gradient()
        p = instance.p

        def gradient(x: np.ndarray, lam_g: np.ndarray) -> np.ndarray:
            return np.asarray(lagrangian_gradient(x, p, lam_g)).ravel()

        self._callback.gradient = gradient
        t0 = time.perf_counter()
        sol = solver(
            x0=instance.x0,
            p=instance.p,
            lbx=instance.lbx,
            ubx=instance.ubx,
            lbg=instance.lbg,
            ubg=instance.ubg,
        )
        stats = solver.stats()
        wall = time.perf_counter() - t0
        x = np.asarray(sol["x"]).ravel()
        status = stats.get("return_status", "unknown")
        if status == "User_Requested_Stop" and monitor.reason in STOP_STATUS:
            status = STOP_STATUS[monitor.reason]
        kind = STATUS_KINDS.get(status, SolveKind.ERROR)
        iterations = int(stats.get("iter_count", 0))
        return SolveOutcome(x, status, kind, iterations, wall, monitor.verified_for(x))
