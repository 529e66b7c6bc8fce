"""When a ship is where it should be: terminal errors, the berthed rule, clearance.

One rule, written once (docs/nlp.md, "Verification"): a state is *within* a tolerance when
its distance to the docking point, its heading error, its speed over ground through the
water |(u, v)| and its yaw rate are each at most the tolerance's. A ship is **berthed** when
its state is within :data:`DOCKING_ACCEPTANCE`; a plan's re-simulated end passes
verification when it is within :func:`plan_end_tolerance` of the plan's goal tolerance.
Clearance is ``port.clearance``: the signed distance [m] of a polygon (ship domain or
hull) from the water's boundary, positive inside the water, minus the depth it reaches
into land otherwise.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from .domain import DomainParams, domain_vertices
from .frames import wrap_angle
from .port import DockingPose, Port, clearance, ship_outline
from .problem import GoalTolerance
from .ships.model import IPSI, IR, IU, IV, IX, IY

#: When a ship counts as berthed at the docking pose (closed loop, demo, validation). It
#: contains the end box of every plan (``GoalTolerance()``: 0.2 m, 0.04 rad, |u|, |v| <=
#: 0.015 m/s, so |(u, v)| <= 0.0212 m/s, 0.005 rad/s), so a plan's end is a berthing.
DOCKING_ACCEPTANCE = GoalTolerance(position=0.3, heading=0.05, speed=0.025, yaw_rate=0.01)
#: A ship within HOLD_RADIUS ship lengths of its docking point is in its *berth zone*:
#: the planner holds it there with a station-keeping plan (``in_berth_zone``) rather than
#: planning toward it, where the speed band's positive lower limit makes a ship at rest,
#: past the point or above the band infeasible. Slower than HOLD_SPEED as well [m/s, at
#: the 3 m model scale] it is *at its berth* (``at_berth``: at rest there).
HOLD_RADIUS = 0.5
HOLD_SPEED = 0.05


def terminal_error(states, goal: DockingPose) -> dict:
    """Errors of states (6,) or (n, 6) (lab order) from the docking pose at rest: position
    [m], heading [rad, wrapped], speed |(u, v)| [m/s], yaw rate |r| [rad/s]; floats for
    one state, arrays for many."""
    s = np.asarray(states, float)
    err = {
        "position": np.hypot(s[..., IX] - goal.x, s[..., IY] - goal.y),
        "heading": np.abs(wrap_angle(s[..., IPSI] - goal.psi)),
        "speed": np.hypot(s[..., IU], s[..., IV]),
        "yaw_rate": np.abs(s[..., IR]),
    }
    return {k: float(v) for k, v in err.items()} if s.ndim == 1 else err


def within(err: dict, tol: GoalTolerance):
    """The rule: every error of ``err`` (``terminal_error``) at most its tolerance (a bool,
    or a bool array for many states)."""
    return (
        (err["position"] <= tol.position)
        & (err["heading"] <= tol.heading)
        & (err["speed"] <= tol.speed)
        & (err["yaw_rate"] <= tol.yaw_rate)
    )


def docking_acceptance(froude_ratio: float = 1.0) -> GoalTolerance:
    """``DOCKING_ACCEPTANCE`` of a ship ``froude_ratio`` times the reference length
    (docs/scaling.md): position x lambda, speed x sqrt(lambda), yaw rate / sqrt(lambda)."""
    if froude_ratio == 1.0:
        return DOCKING_ACCEPTANCE
    k = math.sqrt(froude_ratio)
    tol = DOCKING_ACCEPTANCE
    return GoalTolerance(tol.position * froude_ratio, tol.heading, tol.speed * k, tol.yaw_rate / k)


def is_berthed(state, goal: DockingPose, tol: GoalTolerance = DOCKING_ACCEPTANCE) -> bool:
    """Whether a ship in ``state`` (6,) rests at ``goal`` (``DOCKING_ACCEPTANCE``)."""
    return bool(within(terminal_error(state, goal), tol))


def in_berth_zone(state, goal: DockingPose, L: float) -> bool:
    """Whether a ship of length ``L`` [m] in ``state`` (6,) is within HOLD_RADIUS ship
    lengths of its berth ``goal``, at any speed: held there, not planned toward it."""
    return bool(terminal_error(state, goal)["position"] <= HOLD_RADIUS * L)


def at_berth(state, goal: DockingPose, L: float) -> bool:
    """Whether a ship of length ``L`` [m] in ``state`` (6,) is at rest at its berth
    ``goal``: in its berth zone and slower than HOLD_SPEED."""
    return in_berth_zone(state, goal, L) and terminal_error(state, goal)["speed"] <= HOLD_SPEED


def plan_end_tolerance(tol: GoalTolerance) -> GoalTolerance:
    """The tolerance a plan's re-simulated end is verified against, from the plan's goal
    tolerance: position and heading 5 % wider plus 1 cm and 1 mrad (the re-simulation's
    own error); speed sqrt(2) x (the NLP bounds u and v separately) plus 1 mm/s; the yaw
    rate is bounded by the NLP at the last knot and not checked again."""
    return GoalTolerance(
        position=tol.position * 1.05 + 0.01,
        heading=tol.heading * 1.05 + 1e-3,
        speed=np.sqrt(2) * tol.speed + 1e-3,
        yaw_rate=math.inf,
    )


def domain_polygons(dom: DomainParams, states) -> np.ndarray:
    """Ship-domain polygons (shapely array) of states (n, 6)."""
    S = np.asarray(states, float).reshape(-1, 6)
    return shapely.polygons(
        domain_vertices(dom, S[:, IX], S[:, IY], S[:, IPSI], S[:, IU], S[:, IV])
    )


def hull_polygons(L: float, B: float, states) -> np.ndarray:
    """Hull outlines (shapely array) of states (n, 6) of a ship L x B [m]."""
    S = np.asarray(states, float).reshape(-1, 6)
    return shapely.polygons(ship_outline(S[:, IX], S[:, IY], S[:, IPSI], L, B))


def min_clearance(port: Port, polygons) -> float:
    """The smallest signed clearance [m] of ``polygons`` (shapely array) from the water's
    boundary, ``port.clearance``'s: the distance to it when inside, minus the depth reached
    into land otherwise (computed exactly for the polygon whose vertex reaches deepest)."""
    polys = np.asarray(polygons)
    covered = shapely.covers(port.water, polys)
    if covered.all():  # one distance to all of them: ~6x faster than one per polygon
        return float(shapely.distance(port.water.boundary, shapely.geometrycollections(polys)))
    out = polys[~covered]
    return clearance(port, out[int(np.argmax(vertex_depths(port.water, out)))])


def vertex_depths(water, polygons) -> np.ndarray:
    """For each polygon, how far [m] its farthest vertex lies from the water (0 inside)."""
    return np.array(
        [
            np.max(shapely.distance(water, shapely.points(shapely.get_coordinates(p))))
            for p in polygons
        ]
    )


#: A path loops when its heading turns, in one sense, this much more than the shorter way
#: round between its first and last heading would need [rad]: a full circle, or the long
#: way round to nearly the same heading.
LOOP_EXCESS = 1.5 * math.pi


def path_quality(port: Port, states) -> dict:
    """Quality of a path (states (n, 6), lab order, in time order): its length [m], the
    shortest water route between its ends [m] and their ratio, the total turning
    sum |dpsi| [rad], the net heading change [rad], and ``loop`` (``LOOP_EXCESS``).
    Reported, not pass criteria."""
    from .route import shortest_route

    S = np.asarray(states, float).reshape(-1, 6)
    xy = S[:, [IX, IY]]
    length = float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))
    try:
        route = shortest_route(port, xy[0], xy[-1], margin=0.0)
        route_length = float(np.sum(np.hypot(*np.diff(route, axis=0).T)))
    except ValueError:  # the ends are not connected through the water
        route_length = math.nan
    dpsi = np.diff(S[:, IPSI])
    net = float(np.sum(dpsi))
    excess = abs(net) - abs(float(wrap_angle(net)))
    return {
        "path_length": length,
        "route_length": route_length,
        "path_ratio": length / route_length if route_length > 0 else math.nan,
        "turning": float(np.sum(np.abs(dpsi))),
        "net_heading_change": net,
        "loop": bool(excess > LOOP_EXCESS),
    }
