"""NLP solver backends behind one interface (``base.Backend``): IPOPT and SciPy SLSQP,
chosen by ``PlannerOptions.solver``."""

from ..transcription import Transcription
from .base import Backend, NlpInstance, SolveKind, SolveOutcome
from .ipopt import IpoptBackend
from .monitor import EarlyStop, early_stop_rule, first_verified_rule
from .slsqp import SlsqpBackend

BACKENDS = {"ipopt": IpoptBackend, "slsqp": SlsqpBackend}


def make_backend(name: str, tr: Transcription) -> Backend:
    """The backend ``name`` (one of ``problem.SOLVERS``) on ``tr``'s NLP."""
    return BACKENDS[name](tr)


__all__ = [
    "BACKENDS",
    "Backend",
    "EarlyStop",
    "IpoptBackend",
    "NlpInstance",
    "SlsqpBackend",
    "SolveKind",
    "SolveOutcome",
    "early_stop_rule",
    "first_verified_rule",
    "make_backend",
]
