"""Following plans: which plan a ship follows at a time, the commands it applies, the safe
state it takes when its plan has ended, and the state it reaches along the plans it
follows. Used by the mock ship, the ROS-free closed loop and the planner node (which
predicts where the ship will be when its next plan starts). Times are on the plans' clock
(their ``stamp``) [s]."""

from __future__ import annotations

import numpy as np

from .acceptance import at_berth, docking_acceptance
from .actuators import plan_command
from .errors import InputError
from .frames import wrap_angle
from .port import DockingPose
from .sensing import check_actuator_range
from .ships.model import IPSI, IR, IU, IV, IX, IY
from .simulate import SimResult, joined, simulate
from .surge import surge_actuators
from .trajectory import VALID_STATUSES, Trajectory

#: Braking time constant of the safe state [s]: the surge force asked for is
#: -(m + m_x) u / SAFE_STOP_TIME, or the strongest braking available when that is weaker.
SAFE_STOP_TIME = 5.0
#: Step [s] at which the safe state's commands are recomputed from the state.
SAFE_STEP = 0.5


def check_plan(
    plan: Trajectory,
    ship: str,
    lim,
    x,
    t_now: float,
    current: Trajectory | None,
    L: float,
) -> None:
    """Whether a follower of ship ``ship`` (ActuatorLimits ``lim``, length ``L`` [m]) in
    state ``x`` (lab order) at ``t_now`` [s, the plans' clock] may take ``plan`` while it
    follows ``current`` (None: none). InputError naming the field when the plan is for
    another ship, not valid or not verified, has actuators that are not the ship's or lie
    outside their physical ranges, is older than the plan followed or over, or starts
    further from the ship than it can have moved (docs/ros_interface.md, "Plans a
    follower refuses")."""
    check_plan_is_for(plan, ship, lim.names)
    if plan.status not in VALID_STATUSES:
        raise InputError("status", f"{plan.status!r}, not one a ship may follow")
    if plan.checks.get("passed") is False:
        raise InputError("checks", "its verification did not pass")
    A = plan.actuators_for(lim.names)
    for i, name in enumerate(lim.names):
        check_actuator_range(name, A[i], lim.phys_lo[i], lim.phys_hi[i])
    if not np.all(np.isfinite(plan.X)):
        raise InputError("states", "not finite")
    if current is not None and plan.stamp < current.stamp:
        raise InputError(
            "stamp", f"{plan.stamp:.3f} s is older than the plan followed ({current.stamp:.3f} s)"
        )
    if current is not None and plan.plan_id == current.plan_id:
        raise InputError("plan_id", f"{plan.plan_id} is the plan followed already")
    if plan.end <= t_now:
        raise InputError("stamp", f"the plan ended {t_now - plan.end:.1f} s ago")
    t = max(t_now, plan.stamp)
    x = np.asarray(x, float)
    reach = L + np.hypot(x[IU], x[IV]) * max(0.0, plan.stamp - t_now)
    off = distance_from_plan(plan, t, x)
    if off > reach:
        raise InputError(
            "states", f"the plan is {off:.2f} m from the ship at {t:.1f} s (at most {reach:.2f} m)"
        )


def check_plan_is_for(plan: Trajectory, ship: str, names) -> None:
    """InputError naming ``ship`` or ``actuator_names`` unless ``plan`` is for ship
    ``ship`` with exactly its actuators ``names``."""
    if plan.ship != ship:
        raise InputError("ship", f"a plan for ship {plan.ship!r}; this ship is {ship!r}")
    if set(plan.actuator_names) != set(names):
        raise InputError("actuator_names", f"{sorted(plan.actuator_names)} are not {list(names)}")


def distance_from_plan(plan: Trajectory, t: float, x) -> float:
    """Distance [m] between the ship's position in ``x`` (lab order) and where ``plan``
    has it at absolute time ``t`` [s] (its start before its stamp, its end after it)."""
    tk = plan.knot_times()
    px, py = np.interp(t, tk, plan.X[IX]), np.interp(t, tk, plan.X[IY])
    return float(np.hypot(px - x[IX], py - x[IY]))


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


def actuators_at(plan: Trajectory, names, t: float) -> np.ndarray:
    """The planned actuator positions (len(names),) of ``plan`` at absolute time ``t``
    [s] (its first knot's before its stamp, its last after its end)."""
    tk = plan.knot_times()
    return np.array([np.interp(t, tk, plan.actuator(nm)) for nm in names])


#: A replan starts from the plan being followed, not from the measured state, while the
#: measurement is within this many times the docking acceptance of the plan's state.
STITCH_FACTOR = 2.0


def stitched_start(
    plan: Trajectory | None, names, t: float, x, a, froude_ratio: float = 1.0
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Where a replan at time ``t`` [s] starts (docs/tracking.md, "Where a replan
    starts"): from ``plan``'s own state and actuators at ``t`` when the measured state
    ``x`` (lab order) lies within STITCH_FACTOR times the docking acceptance of it in
    position, heading, speed and yaw rate (a tracked ship is on its plan: measurement
    noise and small deviations stay with the tracker, and consecutive plans agree), else
    from ``x`` and the actuator positions ``a``. Returns (state, actuators, stitched)."""
    x, a = np.asarray(x, float), np.asarray(a, float)
    if plan is None or not (plan.stamp <= t <= plan.end):
        return x, a, False
    tk = plan.knot_times()
    ref = np.array([np.interp(t, tk, plan.X[i]) for i in range(6)])
    if not on_plan(ref, x, froude_ratio):
        return x, a, False
    return ref, actuators_at(plan, names, t), True


def on_plan(ref, x, froude_ratio: float = 1.0) -> bool:
    """Whether a ship in state ``x`` (lab order) is on its plan, whose state at that time
    is ``ref``: within STITCH_FACTOR times the docking acceptance of it in position,
    heading, speed and yaw rate."""
    ref, x = np.asarray(ref, float), np.asarray(x, float)
    tol = docking_acceptance(froude_ratio)
    k = STITCH_FACTOR
    return bool(
        np.hypot(ref[IX] - x[IX], ref[IY] - x[IY]) <= k * tol.position
        and abs(float(wrap_angle(ref[IPSI] - x[IPSI]))) <= k * tol.heading
        and np.hypot(ref[IU] - x[IU], ref[IV] - x[IV]) <= k * tol.speed
        and abs(ref[IR] - x[IR]) <= k * tol.yaw_rate
    )


def predict(
    model, lim, x0, t0: float, lead: float, plans: list[Trajectory], hold, wind, dt: float = 0.1
) -> tuple[np.ndarray, np.ndarray]:
    """State and actuator positions ``lead`` seconds after ``t0`` [s] of a ship at ``x0``
    that follows ``plans`` (ascending stamps; each from its stamp on, as the mock ship
    does), or holds the commands ``hold`` when there is none. A planner requests its plan
    for that future instant, so the solve time is not lost (the ship keeps following its
    current plan meanwhile). ``lim``: the ship's ActuatorLimits; ``wind``: (speed m/s,
    direction rad) or a whole environment with the current (``ships.model.environment``)."""
    n = max(1, round(lead / dt))
    t = t0 + dt * np.arange(n)
    if plans:
        C = follow_plans(plans, lim.names, lim.lag, t)
        a0 = actuators_at(plans[active_plan(plans, t0)], lim.names, t0)
    else:
        C = np.tile(np.asarray(hold, float), (n, 1))
        a0 = np.asarray(hold, float)
    sim = simulate(model, np.asarray(x0, float), a0, C, lead / n, wind)
    return sim.states[-1], sim.actuators[-1]


def safe_command(model, lim, x, wind, ended: Trajectory | None = None) -> np.ndarray:
    """Commands (n_act,) of the safe state of a ship whose plan ``ended`` has ended
    (docs/ros_interface.md, "When a plan ends"). A ship at rest where that plan ended
    (``acceptance.at_berth`` of its end pose) keeps the plan's final actuators, which hold
    it against the plan's wind (the terminal condition: zero accelerations). Any other
    brakes its surge speed to rest and hovers (ship A: VecTwin blades opened outboard, at
    rest the hover angle; ship B: propeller astern, then stopped), rudders and bow
    thruster neutral; nothing then holds sway or yaw, so the ship drifts with the wind.
    ``x``: state (lab order); ``lim``: ActuatorLimits; ``wind``: (speed m/s, rad) or a
    whole environment (``ships.model.environment``)."""
    x = np.asarray(x, float)
    if ended is not None:
        end = ended.X[:, -1]
        L = float(model.params["principal"]["L"])
        if at_berth(x, DockingPose(end[IX], end[IY], end[IPSI]), L):
            return ended.actuators_for(lim.names)[:, -1].copy()
    m = model.masses
    need = np.array([-(m["m"] + m["mx"]) * x[IU] / SAFE_STOP_TIME])
    return surge_actuators(model, lim, x[:, None], need, wind)[:, 0]


def follow_then_stop(
    model, lim, x0, a0, plan: Trajectory, t0: float, n: int, dt: float, wind
) -> SimResult:
    """Simulate ``n`` (>= 1) steps of ``dt`` [s] from ``t0`` [s] of a ship at ``x0``
    (actuator positions ``a0``) that follows ``plan`` and, once it has ended, takes the
    safe state (``safe_command``, recomputed every SAFE_STEP)."""
    if n < 1:
        raise ValueError(f"n: at least one step, got {n}")
    t = t0 + dt * np.arange(n)
    k = int(np.searchsorted(t, plan.end, side="left"))  # steps that start before the end
    parts = []
    x, a = np.asarray(x0, float), np.asarray(a0, float)
    if k > 0:
        parts.append(simulate(model, x, a, follow_plan(plan, lim.names, lim.lag, t[:k]), dt, wind))
        x, a = parts[-1].states[-1], parts[-1].actuators[-1]
    per = max(1, round(SAFE_STEP / dt))
    for j in range(k, n, per):
        m = min(per, n - j)
        C = np.tile(safe_command(model, lim, x, wind, plan), (m, 1))
        parts.append(simulate(model, x, a, C, dt, wind))
        x, a = parts[-1].states[-1], parts[-1].actuators[-1]
    return joined(parts, dt)
