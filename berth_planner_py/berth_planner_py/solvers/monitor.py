"""Per-iteration stop rules shared by the backends: the deadline and the early stop
(docs/nlp.md, "Early stop").

Minimum-time solves spend most of their iterations creeping the last few per cent of tf.
Once the constraints hold and tf is below its cap, an iterate that is nearly stationary
(scaled dual infeasibility, :func:`dual_infeasibility`) or whose objective has settled is
handed to a verifier; the solve stops when it passes. A warm solve may also stop at its
first verified iterate within the tf caps, settled or not.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

#: (window [iterations], relative tolerance of the settled test over the window, minimum
#: iterations) for cold and warm solves.
EARLY_STOP_COLD = (30, 5e-4, 40)
EARLY_STOP_WARM = (5, 1e-3, 3)
#: Largest constraint violation [NLP units] of an iterate worth verifying; a warm solve
#: that stops at its first verified iterate tries it from EARLY_STOP_VIOLATION_WARM on
#: (on the bench's replans most pass at iteration 3, at 6e-4-8e-3: docs/decisions.md,
#: "Warm start").
EARLY_STOP_VIOLATION = 1e-3
EARLY_STOP_VIOLATION_WARM = 1e-2
#: Iterations between two verifications.
EARLY_STOP_SPACING = 5
#: Scaled dual infeasibility (:func:`dual_infeasibility`) below which an iterate counts as
#: nearly stationary. On the six paper cases (cold) the verified iterates of the plateau
#: after feasibility is restored (tf still 40-56 % above its optimum) had 0.67-7000, those
#: within 0.1 % of the optimum 0.003-0.13 (docs/decisions.md, "Early stop").
EARLY_STOP_DUAL = 0.2
#: IPOPT's scaling of the dual infeasibility (Waechter and Biegler 2006, eq. 5: s_max).
DUAL_SCALE_MAX = 100.0


@dataclass(frozen=True)
class EarlyStop:
    """Stop at an iterate x once ``accept(x).passed`` (``accept``: the planner's
    verification), tried only when the objective settled (``rise_settles``: fell by at
    most ``tol``, relative, over the last ``window`` iterations; otherwise stayed within
    ``tol`` throughout them), after ``min_iter`` iterations, with the constraints holding
    to ``viol`` and tf (``tf_of(x)`` [s]) at most ``tf_cap``."""

    accept: Callable[[np.ndarray], Any]
    tf_of: Callable[[np.ndarray], float]
    window: int
    tol: float
    min_iter: int
    tf_cap: float
    viol: float = EARLY_STOP_VIOLATION
    #: Try every feasible iterate within the caps, settled or not, from iteration 0 (the
    #: initial guess) on, at every iteration (otherwise every EARLY_STOP_SPACING).
    first_verified: bool = False
    #: A feasible iterate whose scaled dual infeasibility is at most this is tried
    #: (0: never; backends without multipliers never ask).
    dual_tol: float = EARLY_STOP_DUAL
    #: An objective that rose over the window counts as settled too (warm solves: their
    #: tf cap holds a rise to 5 % above the plan the ship follows); otherwise settled
    #: means flat (cold solves: a rise while IPOPT restores feasibility has no bound).
    rise_settles: bool = False


def early_stop_rule(
    accept,
    tf_of,
    warm: bool,
    tf_max: float,
    tf_ref: float,
    first_verified: bool = False,
    dual_tol: float = EARLY_STOP_DUAL,
) -> EarlyStop:
    """The rule for a cold or ``warm`` solve: tf capped at 98 % of its upper bound
    ``tf_max`` [s] and, for a warm start, 5 % above ``tf_ref`` (the previous plan's
    remaining time; ``math.inf`` otherwise). ``first_verified`` (warm only): also stop at
    the first iterate within those caps that passes, tried at every iteration from the
    shifted plan on, once its violation is below EARLY_STOP_VIOLATION_WARM: a real-time
    iteration that the verification guards (docs/nlp.md, "Warm start"). ``dual_tol``: the
    stationarity test's threshold (0: none)."""
    window, tol, min_iter = EARLY_STOP_WARM if warm else EARLY_STOP_COLD
    cap = min(0.98 * tf_max, 1.05 * tf_ref)
    first = warm and first_verified
    viol = EARLY_STOP_VIOLATION_WARM if first else EARLY_STOP_VIOLATION
    return EarlyStop(
        accept, tf_of, window, tol, min_iter, cap, viol,
        first_verified=first, dual_tol=dual_tol, rise_settles=warm,
    )  # fmt: skip


def dual_infeasibility(grad_lagrangian: np.ndarray, lam_x: np.ndarray, lam_g: np.ndarray) -> float:
    """Scaled dual infeasibility of an iterate as IPOPT measures it: the largest entry of
    grad_x(f + lam_g' g) + lam_x, over max(1, mean |multiplier| / DUAL_SCALE_MAX)
    (CasADi's sign convention: lam_x are the bound multipliers)."""
    lam = np.concatenate([np.ravel(lam_x), np.ravel(lam_g)])
    scale = max(DUAL_SCALE_MAX, float(np.abs(lam).sum()) / max(lam.size, 1)) / DUAL_SCALE_MAX
    r = np.ravel(grad_lagrangian) + np.ravel(lam_x)
    return float(np.max(np.abs(r))) / scale


def first_verified_rule(accept, tf_of) -> EarlyStop:
    """Stop at the first iterate that passes ``accept`` (tried every EARLY_STOP_SPACING
    iterations once the constraints hold), whatever the objective does: for a
    station-keeping plan, whose objective (the rate regulariser, tf being fixed) says
    nothing about the plan's use."""
    return EarlyStop(accept, tf_of, window=1, tol=math.inf, min_iter=1, tf_cap=math.inf, dual_tol=0)


#: How a solve stopped early on a verified iterate (``StopMonitor.reason``).
EARLY_REASONS = ("settled", "verified", "stationary")


def _settled(f: list[float], tol: float, rise_settles: bool) -> bool:
    """The objective values ``f`` (a window of iterations, the last one now) fell by at
    most ``tol`` (relative to the last) over the window and, unless ``rise_settles``,
    stayed that close to each other throughout: flat, not merely not falling."""
    if rise_settles:
        return f[0] - f[-1] <= tol * abs(f[-1])
    return max(f) - min(f) <= tol * abs(f[-1])


class StopMonitor:
    """Decides, at each iteration, whether a solve stops: ``reason`` becomes "deadline",
    "iterations" (after ``max_iter`` iterations; None: the backend's own limit only),
    or one of EARLY_REASONS (objective settled, a first verified iterate under
    ``EarlyStop.first_verified``, nearly stationary); ``verified`` is the last
    (x, accept(x)) tried."""

    def __init__(
        self,
        deadline: float = math.inf,
        rule: EarlyStop | None = None,
        lbg: np.ndarray | None = None,
        ubg: np.ndarray | None = None,
        max_iter: int | None = None,
    ) -> None:
        self.deadline, self.rule, self.lbg, self.ubg = deadline, rule, lbg, ubg
        self.max_iter = max_iter
        self.reason = ""
        self.verified: tuple[np.ndarray, Any] | None = None
        self._f: list[float] = []
        self._tried = -math.inf
        self._steps = 0

    def step(
        self,
        f: float,
        x: Callable[[], np.ndarray],
        g: Callable[[], np.ndarray],
        dual: Callable[[], float] | None = None,
    ) -> bool:
        """True: stop now. ``f`` the objective of this iterate; ``x()``, ``g()`` its
        variables and constraint values, ``dual()`` its scaled dual infeasibility (None:
        the backend has no multipliers); each called only when needed."""
        if time.perf_counter() > self.deadline:
            self.reason = "deadline"
            return True
        self._steps += 1
        if self.max_iter is not None and self._steps > self.max_iter:
            self.reason = "iterations"
            return True
        rule = self.rule
        if rule is None:
            return False
        self._f.append(f)
        k = len(self._f) - 1
        if k - self._tried < (1 if rule.first_verified else EARLY_STOP_SPACING):
            return False
        settled = k >= max(rule.min_iter, rule.window) and _settled(
            self._f[k - rule.window :], rule.tol, rule.rise_settles
        )
        stationary_test = dual is not None and rule.dual_tol > 0
        if not (settled or stationary_test or rule.first_verified):
            return False
        xk = x()
        if rule.tf_of(xk) > rule.tf_cap:
            return False
        gk = g()
        if max(np.max(gk - self.ubg), np.max(self.lbg - gk)) > rule.viol:
            return False
        if settled:
            how = "settled"
        elif rule.first_verified:
            how = "verified"
        elif stationary_test and dual() <= rule.dual_tol:
            how = "stationary"
        else:
            return False
        self._tried = k
        result = rule.accept(xk)
        self.verified = (xk.copy(), result)
        if result.passed:
            self.reason = how
            return True
        return False

    def verified_for(self, x: np.ndarray) -> Any:
        """accept's result for ``x`` when the solve stopped early on it, else None."""
        early = self.reason in EARLY_REASONS
        if early and self.verified and np.array_equal(self.verified[0], x):
            return self.verified[1]
        return None
