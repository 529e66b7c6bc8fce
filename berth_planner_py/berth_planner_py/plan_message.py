"""The one adapter between the core's :class:`~berth_planner_py.trajectory.Trajectory` and
the ``berth_msgs_json`` Plan message (docs/ros_interface.md, "JSON messages"): the node publishes
what this writes, the mock ship and the CLI read through it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from berth_msgs_json import Plan

from .ships.model import STATE_NAMES
from .trajectory import FRAME, SolverReport, Trajectory


def to_plan_dict(traj: Trajectory) -> dict:
    """The Plan message's JSON data (``commands``: the actuator targets of each segment,
    i.e. the knot positions after the start)."""
    names = traj.actuator_names
    s = traj.solver
    return {
        "schema": Plan.SCHEMA_ID,
        "plan_id": traj.plan_id,
        "stamp": float(traj.stamp),
        "frame": FRAME,
        "ship": traj.ship,
        "status": traj.status,
        "message": traj.message,
        "wind": {"speed": traj.wind[0], "direction": traj.wind[1]},
        "current": {"x": float(traj.current[0]), "y": float(traj.current[1])},
        "t": traj.t.tolist(),
        "states": {n: traj.X[i].tolist() for i, n in enumerate(STATE_NAMES)},
        "commands": {n: traj.A[i, 1:].tolist() for i, n in enumerate(names)},
        "actuators": {n: traj.A[i].tolist() for i, n in enumerate(names)},
        "tf": traj.tf,
        "solver": {
            "name": s.name,
            "iterations": s.iterations,
            "solve_time": s.solve_time,
            "max_violation": s.max_violation,
            "init": s.init,
        },
        "checks": _jsonable(traj.checks),
        "problem": traj.problem,
    }


def to_message(traj: Trajectory) -> Plan:
    """The validated Plan message (``berth_msgs_json.MessageError`` if it does not
    validate)."""
    return Plan.from_dict(to_plan_dict(traj))


def from_message(plan: Plan) -> Trajectory:
    """The trajectory of a (validated) Plan message."""
    names = tuple(plan.actuators)
    return Trajectory(
        plan_id=plan.plan_id,
        stamp=float(plan.stamp),
        ship=plan.ship,
        status=plan.status,
        message=plan.message,
        wind=(float(plan.wind.speed), float(plan.wind.direction)),
        current=_current(plan),
        t=np.asarray(plan.t, float),
        X=np.stack([np.asarray(getattr(plan.states, n), float) for n in STATE_NAMES]),
        A=np.array([np.asarray(plan.actuators[n], float) for n in names]).reshape(
            len(names), len(plan.t)
        ),
        actuator_names=names,
        solver=SolverReport(
            plan.solver.name,
            int(plan.solver.iterations),
            float(plan.solver.solve_time),
            float(plan.solver.max_violation),
            plan.solver.init,
        ),
        checks=plan.checks.to_dict(),
        problem=dict(plan.problem),
    )


def _current(plan: Plan) -> tuple[float, float]:
    """A plan's current (c_x, c_y) [m/s]; still water when the message has none."""
    c = plan.current
    return (0.0, 0.0) if c is None else (float(c.x), float(c.y))


def from_plan_dict(data: Any) -> Trajectory:
    """The trajectory of Plan JSON data (e.g. a plan file); validated on the way
    (``berth_msgs_json.MessageError`` names the bad field)."""
    return from_message(Plan.from_dict(data))


def _jsonable(d):
    """JSON-safe copy: non-finite floats become null."""
    if isinstance(d, dict):
        return {k: _jsonable(v) for k, v in d.items()}
    if isinstance(d, float) and not math.isfinite(d):
        return None
    return d
