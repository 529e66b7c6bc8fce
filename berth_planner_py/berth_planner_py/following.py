"""Following plans: which plan a ship follows at a time, the commands it applies, and the
state it reaches along the plans it follows. Used by the mock ship, the ROS-free closed
loop and the planner node (which predicts where the ship will be when its next plan
starts). Times are on the plans' clock (their ``stamp``) [s]."""

from __future__ import annotations

import numpy as np

from .actuators import plan_command
from .simulate import simulate
from .trajectory import Trajectory


def follow_plan(plan: Trajectory, names, lag, t_abs: np.ndarray) -> np.ndarray:
    """Actuator commands (len(t_abs), n_act) that make a ship follow ``plan`` at absolute
    times ``t_abs`` [s], the physical lag ``lag`` [s] led; held after the plan ends."""
    return plan_command(plan.knot_times(), plan.actuators_for(names).T, lag, t_abs)


def active_plan_index(stamps, t_abs) -> np.ndarray:
    """For each time in ``t_abs``, the index of the plan a ship follows then: the latest
    stamp (ascending ``stamps``) not after it, the first plan before all of them."""
    return np.maximum(np.searchsorted(np.asarray(stamps, float), t_abs, side="right") - 1, 0)


def active_plan(plans: list[Trajectory], t: float) -> int:
    """Index of the plan (ascending stamps) a ship follows at time ``t`` [s]."""
    return int(active_plan_index([p.stamp for p in plans], [t])[0])


def follow_plans(plans: list[Trajectory], names, lag, t_abs: np.ndarray) -> np.ndarray:
    """Commands of a ship that switches to each plan (ascending stamps) at its stamp."""
    t_abs = np.atleast_1d(np.asarray(t_abs, float))
    idx = active_plan_index([p.stamp for p in plans], t_abs)
    C = np.empty((t_abs.size, len(names)))
    for i in np.unique(idx):
        C[idx == i] = follow_plan(plans[i], names, lag, t_abs[idx == i])
    return C


def schedule(plans: list[Trajectory], plan: Trajectory) -> list[Trajectory]:
    """The plans a ship will follow after receiving ``plan``: those that start before it
    (each followed until the next one starts), then ``plan``; the ones it supersedes (that
    start at or after its stamp) are dropped. Stamps ascend."""
    return [p for p in plans if p.stamp < plan.stamp] + [plan]


def predict(
    model, lim, x0, t0: float, lead: float, plans: list[Trajectory], hold, wind, dt: float = 0.1
) -> tuple[np.ndarray, np.ndarray]:
    """State and actuator positions ``lead`` seconds after ``t0`` [s] of a ship at ``x0``
    that follows ``plans`` (ascending stamps; each from its stamp on, as the mock ship
    does), or holds the commands ``hold`` when there is none. A planner requests its plan
    for that future instant, so the solve time is not lost (the ship keeps following its
    current plan meanwhile). ``lim``: the ship's ActuatorLimits; ``wind``: (speed m/s,
    direction rad)."""
    n = max(1, round(lead / dt))
    t = t0 + dt * np.arange(n)
    if plans:
        C = follow_plans(plans, lim.names, lim.lag, t)
        p = plans[active_plan(plans, t0)]
        tk = p.knot_times()
        a0 = np.array([np.interp(t0, tk, p.actuator(nm)) for nm in lim.names])
    else:
        C = np.tile(np.asarray(hold, float), (n, 1))
        a0 = np.asarray(hold, float)
    sim = simulate(model, np.asarray(x0, float), a0, C, lead / n, wind)
    return sim.states[-1], sim.actuators[-1]
