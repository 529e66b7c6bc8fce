"""The problem a plan solves, as plain data: written into every plan (``problem`` of the
Plan message, docs/ros_interface.md) so that a plan file says what it is a solution of."""

from __future__ import annotations

from ..ships.model import STATE_NAMES
from .bounds import (
    BAND_MARGIN,
    BAND_RECOVERY_TIME,
    DOMAIN_RECOVERY_HOLD,
    DOMAIN_RECOVERY_SLACK,
    DOMAIN_RECOVERY_TIME,
    turns_round,
)
from .options import PlannerOptions
from .request import PlanRequest


def describe_problem(
    model,
    port,
    dom,
    limits,
    options: PlannerOptions,
    terminal_hold: bool,
    req: PlanRequest,
    excess: float = 0.0,
) -> dict:
    """Ship, port, start, goal, tolerances, wind, current, speed band, ship domain (with the
    request's recovery allowance ``excess`` [m]), actuator limits and options."""
    o, band, g = options, options.speed_band, req.goal
    p = model.params["principal"]
    return {
        "ship": {"name": model.name, "L": p["L"], "B": p["B"], "source": model.params.source},
        "port": {"name": port.name, "source": port.source},
        "start": dict(zip(STATE_NAMES, map(float, req.start), strict=True)),
        "goal": {"x": g.x, "y": g.y, "psi": g.psi, "u": 0.0, "v": 0.0, "r": 0.0},
        "goal_tolerance": {
            "position": o.goal_tolerance.position,
            "heading": o.goal_tolerance.heading,
            "speed": o.goal_tolerance.speed,
            "yaw_rate": o.goal_tolerance.yaw_rate,
        },
        "wind": {"speed": req.wind_speed, "direction": req.wind_direction},
        "current": {"x": req.current[0], "y": req.current[1]},
        "lost_actuators": list(req.lost_actuators),
        "speed_band": {
            "enabled": band.enabled,
            "u_sN": band.u_sN,
            "lower": list(band.lower),
            "upper": list(band.upper),
            "distance": "euclidean distance of midship to the goal point",
            "d": "D / L",
            "planning_margin_fraction": BAND_MARGIN,
            "recovery_time": BAND_RECOVERY_TIME,
            "recovery": "a start outside the band may return to it linearly over recovery_time [s]",
            "lower_limit": not turns_round(req.start, g, band, p["L"]),
            "lower_limit_rule": "off when the start's bow points more than 90 deg away from "
            "the bearing of the berth point, or the start is below the lower limit and more "
            "than 90 deg off the docking heading (the ship turns round first)",
        },
        "ship_domain": {
            "lambda": dom.lam,
            "W": dom.W,
            "U_min": dom.U_min,
            "U_max": dom.U_max,
            "n_vertices": dom.n_vertices,
            "recovery": {
                "excess0": excess,
                "hold": DOMAIN_RECOVERY_HOLD,
                "time": DOMAIN_RECOVERY_TIME,
                "slack": DOMAIN_RECOVERY_SLACK,
                "rule": "when excess0 > 0 the domain may reach past "
                "the water by excess0 + slack [m] until hold"
                " [s], then linearly less, 0 at time [s]",
            },
        },
        "actuator_limits": {
            n: {
                "min": float(limits.lo[i]),
                "max": float(limits.hi[i]),
                "rate": float(limits.plan_rate[i]),
            }
            for i, n in enumerate(limits.names)
        },
        "options": {
            "objective": o.objective,
            "n_segments": o.n_segments,
            "rk4_substeps": o.rk4_substeps,
            "solver": o.solver,
            "speed_limit": band.enabled,
            "collision_avoidance": o.collision_avoidance,
            "max_solve_time": o.max_solve_time,
            "terminal_hold": terminal_hold,
            "early_stop": o.early_stop,
            "collision_formulation": o.collision_formulation,
            "hessian": o.hessian,
            "cold_stage_iter": o.cold_stage_iter,
            "saturation_profile": model.params.saturation_profile,
        },
    }
