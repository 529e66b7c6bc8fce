"""Baseline of the benchmark: SciPy SLSQP on the planner's own NLP (same transcription,
guess, corridor and verification), with exact derivatives from CasADi. It is the open
analogue of the paper's MATLAB fmincon SQP. Only the solver differs from :class:`Planner`.
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from ..planner import Planner


class _DeadlineError(Exception):
    pass


class SlsqpPlanner(Planner):
    """A Planner whose NLP is solved by SLSQP, bounded by ``time_cap`` seconds per solve."""

    def __init__(self, *args, time_cap: float = 120.0, **kw) -> None:
        super().__init__(*args, **kw)
        self.time_cap = float(time_cap)
        self._fns = None

    def _functions(self):
        if self._fns is None:
            nlp = self.transcription.nlp
            V, P = nlp["x"], nlp["p"]
            self._fns = (
                ca.Function("f", [V, P], [nlp["f"], ca.gradient(nlp["f"], V)]),
                ca.Function("g", [V, P], [nlp["g"], ca.jacobian(nlp["g"], V)]),
            )
        return self._fns

    def _solve(self, req, guess, P, a0, tf_bounds, deadline=math.inf, excess=0.0):
        from scipy.optimize import minimize

        tr = self.transcription
        lbx, ubx = self._bounds(req, a0, tf_bounds)
        x0 = np.clip(
            tr.layout.pack(guess.X, guess.A, float(np.clip(guess.tf, *tf_bounds)), tr.a_scale),
            lbx,
            ubx,
        )
        lbg, ubg = tr.lbg, self._ubg(req, float(np.clip(guess.tf, *tf_bounds)), guess.X, excess)
        fg, gj = self._functions()
        eq = np.isfinite(lbg) & (lbg == ubg)
        up = np.isfinite(ubg) & ~eq
        lo = np.isfinite(lbg) & ~eq

        def f(v):
            return float(fg(v, P)[0])

        def df(v):
            return np.asarray(fg(v, P)[1]).ravel()

        def g_ineq(v):
            g = np.asarray(gj(v, P)[0]).ravel()
            return np.concatenate([ubg[up] - g[up], g[lo] - lbg[lo]])

        def j_ineq(v):
            J = np.asarray(ca.densify(gj(v, P)[1]))
            return np.vstack([-J[up], J[lo]])

        def g_eq(v):
            return np.asarray(gj(v, P)[0]).ravel()[eq] - lbg[eq]

        def j_eq(v):
            return np.asarray(ca.densify(gj(v, P)[1]))[eq]

        last = {"x": x0, "nit": 0}
        t0 = time.perf_counter()

        def callback(xk):
            last["x"], last["nit"] = np.array(xk), last["nit"] + 1
            if time.perf_counter() - t0 > self.time_cap:
                raise _DeadlineError

        status = "Solve_Succeeded"
        try:
            res = minimize(
                f,
                x0,
                jac=df,
                method="SLSQP",
                bounds=list(zip(lbx, ubx, strict=True)),
                constraints=[
                    {"type": "ineq", "fun": g_ineq, "jac": j_ineq},
                    {"type": "eq", "fun": g_eq, "jac": j_eq},
                ],
                callback=callback,
                options={"maxiter": self.options.max_iter, "ftol": 1e-8},
            )
            V, nit = res.x, res.nit
            if not res.success:
                status = (
                    "Maximum_Iterations_Exceeded"
                    if res.status == 9
                    else "Infeasible_Problem_Detected"
                    if res.status == 4
                    else f"SLSQP_{res.status}"
                )
        except _DeadlineError:
            V, nit, status = last["x"], last["nit"], "Maximum_WallTime_Exceeded"
        stats = {
            "return_status": status,
            "iter_count": nit,
            "wall": time.perf_counter() - t0,
            "warm": False,
        }
        return np.asarray(V, float), stats
