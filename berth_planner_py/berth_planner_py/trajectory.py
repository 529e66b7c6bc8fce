"""What the planner returns: a typed trajectory, the result of one plan call, and the
warm start it offers to the next call. No wire format here (``plan_message.py``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .ships.model import STATE_NAMES, environment
from .verify import Checks

#: Frame of a trajectory's positions and heading (docs/ship_model.md, "State and frames").
FRAME = "mmg_earth"
#: Statuses of a plan whose trajectory a ship may follow.
VALID_STATUSES = ("optimal", "feasible")


@dataclass(frozen=True)
class SolverReport:
    """How the trajectory was found: backend name, iterations, wall time of the plan call
    [s], largest constraint violation [NLP units, >= 0], initial guess."""

    name: str
    iterations: int
    solve_time: float
    max_violation: float
    init: str


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A berthing plan: knot times ``t`` (N+1,) [s from ``stamp``], states ``X`` (6, N+1)
    (lab order x, u, y, v, psi, r; MMG earth frame, m, m/s, rad, rad/s) and actuator
    positions ``A`` (n_act, N+1) named ``actuator_names`` (ramping linearly between
    knots); the ship follows it from ``stamp`` [s, the requester's clock]. ``checks`` and
    ``problem`` are the verification report and the problem description as plain data.
    ``wind`` and ``current`` (c_x, c_y [m/s] over ground, MMG earth frame) are the
    environment the plan was made for (frozen at its request)."""

    plan_id: str
    stamp: float
    ship: str
    status: str
    message: str
    wind: tuple[float, float]  # speed [m/s], direction it blows from [rad]
    t: np.ndarray
    X: np.ndarray
    A: np.ndarray
    actuator_names: tuple[str, ...]
    solver: SolverReport
    checks: dict = field(default_factory=dict)
    problem: dict = field(default_factory=dict)
    current: tuple[float, float] = (0.0, 0.0)

    @property
    def environment(self) -> np.ndarray:
        """The model's environment of this plan (``ships.model.environment``)."""
        return environment(self.wind, self.current)

    @property
    def tf(self) -> float:
        """Planned duration [s]."""
        return float(self.t[-1])

    @property
    def end(self) -> float:
        """Time the plan ends [s, the requester's clock]."""
        return self.stamp + self.tf

    @property
    def valid(self) -> bool:
        return self.status in VALID_STATUSES

    def knot_times(self) -> np.ndarray:
        """Knot times on the requester's clock [s]."""
        return self.t + self.stamp

    def state(self, name: str) -> np.ndarray:
        """The knot values of one state (``STATE_NAMES``)."""
        return self.X[STATE_NAMES.index(name)]

    def actuator(self, name: str) -> np.ndarray:
        """The knot values of one actuator."""
        return self.A[self.actuator_names.index(name)]

    def actuators_for(self, names) -> np.ndarray:
        """A (len(names), N+1) in the order of ``names`` (ValueError if one is missing)."""
        return np.stack([self.actuator(n) for n in names])


@dataclass(frozen=True, eq=False)
class WarmStart:
    """A solution to start the next solve from: knots t, X, A of a plan made at ``stamp``
    [s], the corridor it was solved in (None: unknown), and ``own``: the planner's own
    solution of this same problem (the warm-start solver applies; a plan handed in, e.g.
    read from a file or another problem's solution, starts the cold solver);
    ``equilibrium``: the plan holds the ship at rest at its berth, nothing to follow to
    it (``Planner.equilibrium_plan``)."""

    t: np.ndarray
    X: np.ndarray
    A: np.ndarray
    stamp: float
    regions: list | None = None
    own: bool = True
    equilibrium: bool = False

    @classmethod
    def from_trajectory(cls, traj: Trajectory, names) -> WarmStart:
        """A warm start from a trajectory handed in (actuators in the order ``names``)."""
        return cls(traj.t, traj.X, traj.actuators_for(names), traj.stamp, None, own=False)


@dataclass
class PlanResult:
    """One plan call: status (optimal, feasible, infeasible, failed, rejected), the reason,
    the trajectory (None when rejected), its verification, wall time [s], iterations,
    tf [s], solver statistics, and the warm start it offers (None unless valid)."""

    status: str
    reason: str
    trajectory: Trajectory | None = None
    checks: Checks | None = None
    solve_time: float = 0.0
    iterations: int = 0
    tf: float | None = None
    stats: dict = field(default_factory=dict)
    warm_start: WarmStart | None = None

    @property
    def ok(self) -> bool:
        return self.status in VALID_STATUSES
