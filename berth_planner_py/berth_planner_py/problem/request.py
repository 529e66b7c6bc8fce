"""What changes between solves: one planning request, and its checks.

A :class:`PlanRequest` only sets parameters and bounds of the NLP (docs/nlp.md,
"Overview"); bad requests are rejected with an :class:`~berth_planner_py.errors.InputError`
naming the field.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace

import numpy as np
import shapely

from ..domain import DomainParams, domain_vertices
from ..errors import InputError
from ..port import DockingPose, Port, ship_outline
from ..ships.model import IPSI, IR, IU, IV, IX, IY, STATE_NAMES, environment

#: Range of the low-speed model (docs/ship_model.md, "State and frames"): |u|, |v| [m/s],
#: |r| [rad/s] of a start.
START_SPEED_RANGE = (1.5, 1.0, 0.5)


@dataclass(frozen=True)
class PlanRequest:
    """One planning request: start state (lab order x,u,y,v,psi,r), start actuator
    positions (None: neutral), goal, wind frozen at the request time (speed m/s, direction
    it blows from, rad), request time ``stamp`` [s], and the current frozen at the
    request time: its velocity over ground (c_x, c_y) [m/s] in the MMG earth frame.
    ``lost_actuators``: actuators that no longer work (e.g. a bow thruster found
    stopped), planned at their neutral position."""

    start: tuple[float, ...]
    goal: DockingPose
    wind_speed: float = 0.0
    wind_direction: float = 0.0
    stamp: float = 0.0
    start_actuators: tuple[float, ...] | None = None
    current: tuple[float, float] = (0.0, 0.0)
    lost_actuators: tuple[str, ...] = ()

    def with_start(self, start, stamp: float) -> PlanRequest:
        return replace(self, start=tuple(float(s) for s in start), stamp=stamp)

    @property
    def environment(self) -> np.ndarray:
        """The model's environment of this request (``ships.model.environment``)."""
        return environment((self.wind_speed, self.wind_direction), self.current)


#: Strongest true wind a plan is made for, m/s (about Beaufort 11): the wind-load
#: coefficients are fitted for berthing weather, far below that.
MAX_WIND_SPEED = 30.0
#: Fastest current a plan is made for, m/s (about 10 knots, the strongest tidal streams):
#: the hull forces are fitted for manoeuvring, not for a ship swept sideways faster.
MAX_CURRENT_SPEED = 5.0


def check_request(req: PlanRequest, n_act: int) -> None:
    """Reject malformed requests with an error naming the field."""
    if len(req.start) != 6:
        raise InputError("start", "expected 6 values x,u,y,v,psi,r")
    for name, v in zip(STATE_NAMES, req.start, strict=True):
        if not _finite(v):
            raise InputError(f"start.{name}", "not a finite number")
    for name in ("x", "y", "psi"):
        if not _finite(getattr(req.goal, name)):
            raise InputError(f"goal.{name}", "not a finite number")
    if not _finite(req.wind_speed) or req.wind_speed < 0:
        raise InputError("wind.speed", "must be a finite, non-negative speed [m/s]")
    if req.wind_speed > MAX_WIND_SPEED:
        raise InputError(
            "wind.speed", f"above {MAX_WIND_SPEED:g} m/s: outside the model's validity"
        )
    if not _finite(req.wind_direction):
        raise InputError("wind.direction", "not a finite number")
    if len(req.current) != 2:
        raise InputError("current", "expected 2 values c_x, c_y [m/s]")
    for name, v in zip(("x", "y"), req.current, strict=True):
        if not _finite(v):
            raise InputError(f"current.{name}", "not a finite number")
    if math.hypot(*req.current) > MAX_CURRENT_SPEED:
        raise InputError(
            "current", f"faster than {MAX_CURRENT_SPEED:g} m/s: outside the model's validity"
        )
    if req.start_actuators is not None:
        if len(req.start_actuators) != n_act or not all(map(_finite, req.start_actuators)):
            raise InputError("start_actuators", f"expected {n_act} finite numbers")


def check_lost_actuators(req: PlanRequest, limits) -> None:
    """Reject lost actuators the ship does not have, naming ``lost_actuators``."""
    try:
        limits.pinned(req.lost_actuators)
    except ValueError as exc:
        raise InputError("lost_actuators", str(exc)) from None


def check_in_port(req: PlanRequest, port: Port, dom: DomainParams, L: float, B: float) -> None:
    """Reject a start whose hull is not inside the water, a goal whose ship domain at rest
    is not, and a start outside the low-speed model's range (``START_SPEED_RANGE``)."""
    s = req.start
    hull = shapely.Polygon(ship_outline(s[IX], s[IY], s[IPSI], L, B))
    if not port.water.contains(hull):
        raise InputError(
            "start",
            f"the ship at x={s[IX]:.2f}, y={s[IY]:.2f} m is not inside the port's water",
        )
    check_goal(req.goal, port, dom)
    check_start_speed(s)


def check_start_speed(start) -> None:
    """Reject a start (lab order) whose speeds lie outside the low-speed model's range
    (``START_SPEED_RANGE``), naming ``start``."""
    u_max, v_max, r_max = START_SPEED_RANGE
    if abs(start[IU]) > u_max or abs(start[IV]) > v_max or abs(start[IR]) > r_max:
        raise InputError(
            "start",
            "speed outside the low-speed model's range "
            f"(|u| <= {u_max:g} m/s, |v| <= {v_max:g} m/s, |r| <= {r_max:g} rad/s)",
        )


#: A port's water must be this many ship lengths across at least (else an error), and
#: at most the second number (else a warning: a full-scale chart with a model ship?).
PORT_SIZE_RANGE = (3.0, 2000.0)


def check_port_scale(port: Port, L: float) -> None:
    """Reject a port too small for a ship of length ``L`` [m]; warn about one far too big
    (the two were drawn at different scales)."""
    lo, hi = PORT_SIZE_RANGE
    across = port.extent / L
    if across < lo:
        raise InputError(
            "port",
            f"{port.name!r} is {port.extent:.3g} m across, {across:.2g} ship lengths of "
            f"{L:g} m (at least {lo:g}): are the port and the ship at the same scale?",
        )
    if across > hi:
        warnings.warn(
            f"port {port.name!r} is {port.extent:.4g} m across, {across:.4g} ship lengths of "
            f"{L:g} m (more than {hi:g}): are the port and the ship at the same scale?",
            stacklevel=3,
        )


def check_goal(goal: DockingPose, port: Port, dom: DomainParams) -> None:
    """Reject a docking pose whose ship domain at rest is not inside the water."""
    domain = shapely.Polygon(domain_vertices(dom, goal.x, goal.y, goal.psi, 0.0, 0.0))
    if not port.water.contains(domain):
        raise InputError(
            "goal",
            f"the ship domain at the docking pose x={goal.x:.2f}, "
            f"y={goal.y:.2f} m is not inside the port's water",
        )


def default_actuators(limits) -> np.ndarray:
    """Actuator positions a plan starts from when none are given, and the linear guess's:
    neutral, a free propeller at half its largest rate. ``limits``: ActuatorLimits."""
    n = limits.neutral()
    names = limits.names
    if "n_prop" in names and limits.fixed[names.index("n_prop")] is None:
        n[names.index("n_prop")] = 0.5 * limits.hi[names.index("n_prop")]
    return n


def start_actuators(req: PlanRequest, limits) -> np.ndarray:
    """The request's start actuators (``default_actuators`` when None), clipped to the
    limits, fixed and lost actuators at their value."""
    limits = limits.pinned(req.lost_actuators)
    a0 = default_actuators(limits) if req.start_actuators is None else req.start_actuators
    a0 = np.clip(np.array(a0, dtype=float), limits.lo, limits.hi)
    for i, f in enumerate(limits.fixed):
        if f is not None:
            a0[i] = f
    return a0


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
