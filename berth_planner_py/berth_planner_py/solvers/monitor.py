"""Per-iteration stop rules shared by the backends: the deadline and the early stop
(docs/nlp.md, "Early stop").

Minimum-time solves spend most of their iterations creeping the last few per cent of tf.
Once the constraints hold, the objective has settled and tf is below its cap, the iterate
is handed to a verifier; the solve stops when it passes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

#: (window [iterations], relative objective decrease over the window below which the
#: objective counts as settled, minimum iterations) for cold and warm solves.
EARLY_STOP_COLD = (30, 5e-4, 40)
EARLY_STOP_WARM = (5, 1e-3, 3)
#: Largest constraint violation [NLP units] of an iterate worth verifying.
EARLY_STOP_VIOLATION = 1e-3
#: Iterations between two verifications.
EARLY_STOP_SPACING = 5


@dataclass(frozen=True)
class EarlyStop:
    """Stop at an iterate x once ``accept(x).passed`` (``accept``: the planner's
    verification), tried only when the objective fell by less than ``tol`` (relative)
    over the last ``window`` iterations, after ``min_iter`` iterations, with the
    constraints holding to ``viol`` and tf (``tf_of(x)`` [s]) at most ``tf_cap``."""

    accept: Callable[[np.ndarray], Any]
    tf_of: Callable[[np.ndarray], float]
    window: int
    tol: float
    min_iter: int
    tf_cap: float
    viol: float = EARLY_STOP_VIOLATION


def early_stop_rule(accept, tf_of, warm: bool, tf_max: float, tf_ref: float) -> EarlyStop:
    """The rule for a cold or ``warm`` solve: tf capped at 98 % of its upper bound
    ``tf_max`` [s] and, for a warm start, 5 % above ``tf_ref`` (the previous plan's
    remaining time; ``math.inf`` otherwise)."""
    window, tol, min_iter = EARLY_STOP_WARM if warm else EARLY_STOP_COLD
    cap = min(0.98 * tf_max, 1.05 * tf_ref)
    return EarlyStop(accept, tf_of, window, tol, min_iter, cap)


def first_verified_rule(accept, tf_of) -> EarlyStop:
    """Stop at the first iterate that passes ``accept`` (tried every EARLY_STOP_SPACING
    iterations once the constraints hold), whatever the objective does: for a
    station-keeping plan, whose objective (the rate regulariser, tf being fixed) says
    nothing about the plan's use."""
    return EarlyStop(accept, tf_of, window=1, tol=math.inf, min_iter=1, tf_cap=math.inf)


class StopMonitor:
    """Decides, at each iteration, whether a solve stops: ``reason`` becomes "deadline",
    "iterations" (after ``max_iter`` iterations; None: the backend's own limit only) or
    "settled"; ``verified`` is the last (x, accept(x)) tried."""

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

    def step(self, f: float, x: Callable[[], np.ndarray], g: Callable[[], np.ndarray]) -> bool:
        """True: stop now. ``f`` the objective of this iterate; ``x()``, ``g()`` its
        variables and constraint values (called only when needed)."""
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
        if (
            k < max(rule.min_iter, rule.window)
            or k - self._tried < EARLY_STOP_SPACING
            or self._f[k - rule.window] - f > rule.tol * abs(f)
        ):
            return False
        xk = x()
        if rule.tf_of(xk) > rule.tf_cap:
            return False
        gk = g()
        if max(np.max(gk - self.ubg), np.max(self.lbg - gk)) > rule.viol:
            return False
        self._tried = k
        result = rule.accept(xk)
        self.verified = (xk.copy(), result)
        if result.passed:
            self.reason = "settled"
            return True
        return False

    def verified_for(self, x: np.ndarray) -> Any:
        """accept's result for ``x`` when the solve stopped on it as settled, else None."""
        if self.reason == "settled" and self.verified and np.array_equal(self.verified[0], x):
            return self.verified[1]
        return None
