"""SciPy SLSQP backend: the benchmark's baseline, the open analogue of the paper's MATLAB
fmincon SQP, on the same NLP with exact first derivatives from CasADi (dense: slow beyond
small N). See docs/nlp.md, "Solver and tolerances"."""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from ..transcription import Transcription
from .base import NlpInstance, SolveKind, SolveOutcome
from .monitor import EarlyStop, StopMonitor

#: scipy's SLSQP exit modes that have a counterpart in the solver-independent kinds.
EXIT_MODES = {
    9: ("Maximum_Iterations_Exceeded", SolveKind.LIMIT),
    4: ("Infeasible_Problem_Detected", SolveKind.INFEASIBLE),
}
FTOL = 1e-8


class _StopRequestedError(Exception):
    pass


class SlsqpBackend:
    """SLSQP on one transcription's NLP (equalities and two-sided inequalities split)."""

    name = "slsqp"

    def __init__(self, tr: Transcription) -> None:
        self.tr = tr
        self._fns: tuple[ca.Function, ca.Function] | None = None

    def prepare(self, warm: bool) -> None:
        self._functions()

    def _functions(self) -> tuple[ca.Function, ca.Function]:
        if self._fns is None:
            nlp = self.tr.nlp
            V, P = nlp["x"], nlp["p"]
            self._fns = (
                ca.Function("f", [V, P], [nlp["f"], ca.gradient(nlp["f"], V)]),
                ca.Function("g", [V, P], [nlp["g"], ca.jacobian(nlp["g"], V)]),
            )
        return self._fns

    def constraint_values(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        return np.asarray(self.tr.g_fn(x, p)).ravel()

    def solve(
        self, instance: NlpInstance, deadline: float = math.inf, early_stop: EarlyStop | None = None
    ) -> SolveOutcome:
        from scipy.optimize import minimize

        fg, gj = self._functions()
        P, lbg, ubg = instance.p, instance.lbg, instance.ubg
        eq = np.isfinite(lbg) & (lbg == ubg)
        up = np.isfinite(ubg) & ~eq
        lo = np.isfinite(lbg) & ~eq

        def g_of(v):
            return np.asarray(gj(v, P)[0]).ravel()

        def jac_of(v):
            return np.asarray(ca.densify(gj(v, P)[1]))

        def g_ineq(v):
            g = g_of(v)
            return np.concatenate([ubg[up] - g[up], g[lo] - lbg[lo]])

        def j_ineq(v):
            J = jac_of(v)
            return np.vstack([-J[up], J[lo]])

        monitor = StopMonitor(deadline, early_stop, lbg, ubg, instance.max_iter)
        last = {"x": instance.x0, "nit": 0}

        def callback(xk):
            last["x"], last["nit"] = np.array(xk), last["nit"] + 1
            f = float(fg(xk, P)[0]) if early_stop is not None else 0.0
            if monitor.step(f, lambda: last["x"], lambda: g_of(last["x"])):
                raise _StopRequestedError

        t0 = time.perf_counter()
        try:
            res = minimize(
                lambda v: float(fg(v, P)[0]),
                instance.x0,
                jac=lambda v: np.asarray(fg(v, P)[1]).ravel(),
                method="SLSQP",
                bounds=list(zip(instance.lbx, instance.ubx, strict=True)),
                constraints=[
                    {"type": "ineq", "fun": g_ineq, "jac": j_ineq},
                    {
                        "type": "eq",
                        "fun": lambda v: g_of(v)[eq] - lbg[eq],
                        "jac": lambda v: jac_of(v)[eq],
                    },
                ],
                callback=callback,
                options={"maxiter": self.tr.options.max_iter, "ftol": FTOL},
            )
        except _StopRequestedError:
            status, kind = {
                "deadline": ("Maximum_Wall_Time_Exceeded", SolveKind.LIMIT),
                "iterations": ("Maximum_Iterations_Exceeded", SolveKind.LIMIT),
                "verified": ("Stopped_Early_First_Verified", SolveKind.SETTLED),
            }.get(monitor.reason, ("Stopped_Early_Objective_Settled", SolveKind.SETTLED))
            x = np.asarray(last["x"], float)
            wall = time.perf_counter() - t0
            return SolveOutcome(x, status, kind, last["nit"], wall, monitor.verified_for(x))
        if res.success:
            status, kind = "Solve_Succeeded", SolveKind.CONVERGED
        else:
            status, kind = EXIT_MODES.get(res.status, (f"SLSQP_{res.status}", SolveKind.ERROR))
        wall = time.perf_counter() - t0
        return SolveOutcome(np.asarray(res.x, float), status, kind, int(res.nit), wall)
