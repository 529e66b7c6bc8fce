"""Actuator dynamics and limits, shared by the planner, the simulator and the mock ship.

Physical actuator (simulator, mock ship): the actual position y follows the command c
through a smooth rate-limited first-order lag (docs/ship_model.md,
"Actuators", after AmaneSakanashi/test_SI_MMG ``response_models.py``):

    dy/dt = K tanh((c - y) / (K T))

which behaves as (c - y)/T for small errors and saturates at the slew rate +-K.

Planner (NLP): the actual positions at the knots are decision variables, linear in time
inside each segment (a ramp whose slope is bounded by ``PLAN_RATE_FRACTION * K``). The
command that realises a planned ramp on the physical actuator is the planned position a
lag time ahead, c(t) = a_plan(t + T): :func:`plan_command`. This is documented in
``docs/decisions.md`` (actuator model).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from .ships.params import ActuatorSpec

#: Fraction of the physical slew rate the planner may use, so that the lagged physical
#: actuator can follow a planned ramp (tanh headroom).
PLAN_RATE_FRACTION = 0.9
#: Smallest lag used in the tanh model [s] (a zero lag would divide by zero).
MIN_LAG = 1e-3


@dataclass(frozen=True)
class ActuatorLimits:
    """Vectors over a ship's actuators (model order): planner bounds, slew rates, lags."""

    names: tuple[str, ...]
    lo: np.ndarray
    hi: np.ndarray
    phys_lo: np.ndarray
    phys_hi: np.ndarray
    rate: np.ndarray
    lag: np.ndarray
    fixed: tuple[float | None, ...]

    @classmethod
    def from_specs(cls, specs: tuple[ActuatorSpec, ...]) -> ActuatorLimits:
        return cls(
            names=tuple(s.name for s in specs),
            lo=np.array([s.lo for s in specs]),
            hi=np.array([s.hi for s in specs]),
            phys_lo=np.array([s.phys_lo for s in specs]),
            phys_hi=np.array([s.phys_hi for s in specs]),
            rate=np.array([s.rate for s in specs]),
            lag=np.array([max(s.lag, MIN_LAG) for s in specs]),
            fixed=tuple(s.fixed for s in specs),
        )

    @property
    def plan_rate(self) -> np.ndarray:
        return PLAN_RATE_FRACTION * self.rate

    def pinned(self, names) -> ActuatorLimits:
        """These limits with the actuators ``names`` fixed at their neutral position (a
        lost actuator: a stopped thruster gives no thrust); ValueError naming an unknown
        one."""
        unknown = sorted(set(names) - set(self.names))
        if unknown:
            raise ValueError(f"no actuator {unknown[0]!r} (the ship has {', '.join(self.names)})")
        if not names:
            return self
        neutral = self.neutral()
        fixed = tuple(
            float(neutral[i]) if n in names else f
            for i, (n, f) in enumerate(zip(self.names, self.fixed, strict=True))
        )
        return replace(self, fixed=fixed)

    def neutral(self) -> np.ndarray:
        """Neutral positions: fixed values where given, else 0 clipped into the bounds."""
        out = np.clip(np.zeros(len(self.names)), self.lo, self.hi)
        for i, f in enumerate(self.fixed):
            if f is not None:
                out[i] = f
        return out


def lag_rate(y, c, rate, lag):
    """dy/dt of the physical actuators: K tanh((c - y)/(K T)); works on CasADi or numpy."""
    if isinstance(y, (ca.SX, ca.MX, ca.DM)):
        return rate * ca.tanh((c - y) / (rate * lag))
    return rate * np.tanh((c - y) / (rate * lag))


def plan_command(
    t_knots: np.ndarray, a_knots: np.ndarray, lag: np.ndarray, t: np.ndarray
) -> np.ndarray:
    """Commands (len(t), n_act) that make lagged actuators follow a planned ramp profile.

    ``a_knots`` (N+1, n_act) are planned actual positions at ``t_knots``; between knots they
    are linear. The command is the plan a lag ahead, held at the last value after the end.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.empty((t.size, a_knots.shape[1]))
    for j in range(a_knots.shape[1]):
        out[:, j] = np.interp(t + lag[j], t_knots, a_knots[:, j])
    return out


#: An actuator is taken as faulty when, over WATCH_WINDOW seconds (3 m scale) of
#: commands, it ends further than WATCH_TOLERANCE of its physical range from where a
#: healthy actuator (``lag_rate``) would be.
WATCH_WINDOW = 2.0
WATCH_TOLERANCE = 0.1
#: Euler sub-step [s] of the healthy actuator's model (a tenth of the shortest lag).
WATCH_STEP = 0.01


class ActuatorWatch:
    """Watches a ship's actuators against their commands (docs/disturbances.md,
    "Actuator faults"): shadows of healthy actuators follow the same commands from the
    reported positions; after each ``window`` [s] an actuator reported further than the
    tolerance outside its shadows is flagged (a thruster that stopped, a rudder that
    sticks, a propeller that does not reach its rate), and the shadows start again from
    the reports. ``delay``: how many earlier commands the ship may still be applying (its
    commands arrive late); the shadows then bound every healthy position: one follows
    the smallest of those commands, one the largest (a lagged, rate-limited actuator
    moves monotonically with its command). ``flagged``: name -> time [s] it was first
    flagged."""

    def __init__(self, lim: ActuatorLimits, window: float = WATCH_WINDOW, delay: int = 0) -> None:
        self.lim, self.window, self.delay = lim, float(window), int(delay)
        self.tolerance = WATCH_TOLERANCE * (lim.phys_hi - lim.phys_lo)
        self.flagged: dict[str, float] = {}
        self._low: np.ndarray | None = None
        self._high: np.ndarray | None = None
        # the commands the ship may be applying
        self._recent: deque[np.ndarray] = deque(maxlen=self.delay + 1)
        self._since = 0.0

    def restart(self) -> None:
        """Forget the shadows and the commands: they start again once ``delay`` + 1
        commands are known. For a gap in the reports (a dropout), or commands other than
        the watched ones meanwhile."""
        self._low = self._high = None
        self._recent.clear()

    def update(self, t: float, reported, commands, dt: float) -> list[str]:
        """The actuators ``reported`` (n_act,) at time ``t`` [s], after ``commands``
        (m, n_act) were applied for ``dt`` [s] each; returns the names flagged by this
        call."""
        reported = np.asarray(reported, float)
        rows = list(np.atleast_2d(np.asarray(commands, float)))
        if self._low is None or self._high is None:
            # the shadows start once every command the ship may apply next is known
            self._recent.extend(rows)
            if len(self._recent) > self.delay:
                self._low, self._high = reported.copy(), reported.copy()
                self._since = float(t)
            return []
        n = max(1, math.ceil(dt / WATCH_STEP))
        rate, lag = self.lim.rate, self.lim.lag
        for c in rows:
            self._recent.append(c)
            c_low, c_high = np.min(self._recent, axis=0), np.max(self._recent, axis=0)
            for _ in range(n):
                self._low = self._low + dt / n * lag_rate(self._low, c_low, rate, lag)
                self._high = self._high + dt / n * lag_rate(self._high, c_high, rate, lag)
        if t - self._since < self.window:
            return []
        tol = self.tolerance
        off = (reported < self._low - tol) | (reported > self._high + tol)
        names = zip(self.lim.names, off, strict=True)
        new = [nm for nm, bad in names if bad and nm not in self.flagged]
        for nm in new:
            self.flagged[nm] = float(t)
        self._low, self._high, self._since = reported.copy(), reported.copy(), float(t)
        return new
