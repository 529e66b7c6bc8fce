"""The interface of the NLP solver backends (docs/nlp.md, "Solver and tolerances").

A backend solves one instance of a transcription's NLP: ``solve(instance, deadline,
early_stop) -> SolveOutcome``. It reports its own return status and what kind of end that
was; the planner turns the kind and its verification into the plan's status
(docs/nlp.md, "Statuses").
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .monitor import EarlyStop


class SolveKind(enum.Enum):
    """How a solve ended, whatever the backend."""

    CONVERGED = "converged"  # optimal to the solver's tolerances
    ACCEPTABLE = "acceptable"  # optimal to the solver's looser "acceptable" tolerances
    SETTLED = "settled"  # stopped early at a verified iterate (``EarlyStop``)
    LIMIT = "limit"  # out of time or iterations, or stalled: the iterate may still be good
    INFEASIBLE = "infeasible"  # the solver concluded the constraints cannot hold
    ERROR = "error"  # anything else


@dataclass(frozen=True, eq=False)
class NlpInstance:
    """One request's numbers for the NLP: start point ``x0``, parameters ``p``, bounds of
    the variables and constraints (all in the NLP's scaled units), ``warm``: ``x0`` is
    close to a solution (e.g. a failed solve's iterate), ``replan``: ``x0`` is the
    planner's own previous plan shifted in time (warm, and a short solve expected), and
    ``max_iter``: an iteration limit of this solve below the backend's own (None: none)."""

    x0: np.ndarray
    p: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    warm: bool = False
    max_iter: int | None = None
    replan: bool = False


@dataclass(frozen=True, eq=False)
class SolveOutcome:
    """The last iterate ``x`` and how the solve ended: the backend's own ``status`` text,
    its ``kind``, iterations, wall time [s]; ``verified``: what ``EarlyStop.accept``
    returned for ``x`` when the solve stopped on it (None otherwise)."""

    x: np.ndarray
    status: str
    kind: SolveKind
    iterations: int
    wall: float
    verified: Any = None


class Backend(Protocol):
    """An NLP solver for one transcription (``solvers.make_backend``)."""

    name: str

    def prepare(self, warm: bool) -> None:
        """Build what a solve needs now (the slow part), not at the first solve."""

    def solve(
        self, instance: NlpInstance, deadline: float, early_stop: EarlyStop | None = None
    ) -> SolveOutcome:
        """Solve until converged, stopped early, or ``time.perf_counter()`` > deadline."""

    def constraint_values(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The NLP's constraint rows g(x, p), as fast as the backend can evaluate them."""
