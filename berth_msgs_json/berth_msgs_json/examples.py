"""Small valid example messages, for documentation and tests (plain Python, no numpy)."""

from __future__ import annotations

import math

from .messages import (
    Checks,
    Plan,
    PlanStatus,
    SolverInfo,
    States,
    Wind,
)

__all__ = [
    "SHIP_A_ACTUATORS",
    "SHIP_B_ACTUATORS",
    "example_plan",
    "example_plan_status",
    "example_wind",
]

SHIP_A_ACTUATORS = ("delta_port", "delta_stbd", "n_prop", "n_bt")
SHIP_B_ACTUATORS = ("delta", "n_prop")


def example_wind() -> Wind:
    return Wind(speed=0.5, direction=0.785)


def example_plan_status() -> PlanStatus:
    return PlanStatus(
        plan_id="plan-1",
        status="optimal",
        solve_time=0.31,
        tf=95.2,
        reason="",
        iterations=41,
        init="linear",
    )


def _lerp(a: float, b: float, n: int) -> list[float]:
    return [a + (b - a) * k / n for k in range(n + 1)]


def example_plan(n_segments: int = 4, actuators: tuple[str, ...] = SHIP_A_ACTUATORS) -> Plan:
    """A straight-line plan with ``n_segments`` segments (not a solution of anything)."""
    n = n_segments
    tf = 95.2
    t = [tf * k / n for k in range(n)] + [tf]
    start = {"x": 24.0, "y": -5.0, "psi": math.pi, "u": 0.29, "v": 0.0, "r": 0.0}
    goal = {"x": -3.0, "y": -1.0, "psi": math.pi, "u": 0.0, "v": 0.0, "r": 0.0}
    states = States(**{k: _lerp(start[k], goal[k], n) for k in start})
    commands = {name: [0.1 * (i + 1)] * n for i, name in enumerate(actuators)}
    positions = {name: [0.0] + [0.1 * (i + 1)] * n for i, name in enumerate(actuators)}
    wind = example_wind()
    return Plan(
        plan_id="plan-1",
        stamp=12.5,
        ship="A",
        status="optimal",
        message="Optimal Solution Found.",
        wind=wind,
        t=t,
        states=states,
        commands=commands,
        actuators=positions,
        tf=tf,
        solver=SolverInfo(
            name="ipopt", iterations=41, solve_time=0.31, max_violation=1e-8, init="linear"
        ),
        checks=Checks(
            speed_band=True,
            inside_port=True,
            min_clearance=0.42,
            max_defect=0.004,
            terminal_error={"position": 0.1, "heading": 0.01, "speed": 0.005},
        ),
        problem={
            "ship": {"name": "A", "L": 3.0, "B": 0.4843},
            "port": {"name": "inukai", "source": "example"},
            "start": start,
            "goal": goal,
            "goal_tolerance": {"position": 0.3, "heading": 0.05, "speed": 0.02},
            "wind": {"speed": wind.speed, "direction": wind.direction},
            "speed_band": {
                "enabled": True,
                "u_sN": 7.5,
                "lower": [0.0, 0.0, 0.0],
                "upper": [0.1, 0.1, 0.1],
            },
            "ship_domain": {"lambda": 47.0, "W": 1.0, "U_min": 0.0, "U_max": 0.75},
            "options": {"objective": "min_time", "n_segments": n, "solver": "ipopt"},
        },
    )
