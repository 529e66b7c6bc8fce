"""Random starts in any port (docs/studies.md, "Random starts in any port").

The paper's Algorithms 1-3 multiply one base state of the Inukai pond, so they cannot be
used elsewhere. This generator draws, for a port and a berth:

- a position uniformly in the water whose shortest water route to the berth is
  ``ROUTE_DISTANCE`` ship lengths long (route: ``route.shortest_route``);
- a heading along the route: its first leg's direction, turned toward the berth's heading
  by the weight exp(-distance / ``HEADING_BLEND``) (a ship close to its berth lies
  nearly parallel to it, as on an approach), then by a uniform angle within
  +-``HEADING_SPREAD``;
- a surge speed uniform in the speed band at the start's straight-line distance from the
  berth (the band's distance, ``SpeedBand.limits``),
  sway and yaw rate zero (as the paper's base state);
- the draw is repeated until the start's ship domain lies inside the water and the
  caller's ``admissible`` test passes (the study's: braking as hard as the saturation
  allows, in the case's wind, stops the ship with its hull in the water; a start that
  runs aground even then is not a planning problem).

Wind is drawn by the caller, as in the paper (Algorithm 3), before the start.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import shapely

from ..domain import DomainParams, domain_vertices
from ..frames import wrap_angle
from ..port import DockingPose, Port, ship_outline
from ..problem import SpeedBand
from ..route import shortest_route

#: Shortest-water-route distance of a start from the berth [ship lengths]: from an
#: approach (closer, a ship shifts along its quay rather than berths) to about what N = 30
#: segments reach at the band's speeds (300 s, docs/harbours.md).
ROUTE_DISTANCE = (3.0, 20.0)
#: Largest turn of the start heading away from its nominal heading [rad].
HEADING_SPREAD = math.radians(45.0)
#: Route distance [ship lengths] over which the nominal heading turns from the route's
#: first leg to the berth's heading (weight exp(-distance / HEADING_BLEND)).
HEADING_BLEND = 4.0
#: Rejection-sampling bound per start.
MAX_DRAWS = 10_000


def route_start(
    rng: np.random.Generator,
    port: Port,
    goal: DockingPose,
    L: float,
    dom: DomainParams,
    band: SpeedBand,
    distance: tuple[float, float] = ROUTE_DISTANCE,
    admissible: Callable[[np.ndarray], bool] | None = None,
) -> tuple[np.ndarray, int, float]:
    """One random start (lab order x0, u, y0, v, psi, r) for ``goal`` in ``port``, the
    number of draws it took and its route distance [m]. ``L`` ship length [m]; ``dom``
    the ship-domain parameters; ``admissible`` a last test of a drawn start (None: none).
    RuntimeError after ``MAX_DRAWS`` draws."""
    d_lo, d_hi = distance[0] * L, distance[1] * L
    x_min, y_min, x_max, y_max = port.bounds
    lo = np.array([max(x_min, goal.x - d_hi), max(y_min, goal.y - d_hi)])
    hi = np.array([min(x_max, goal.x + d_hi), min(y_max, goal.y + d_hi)])
    water = port.water
    for draw in range(1, MAX_DRAWS + 1):
        p = rng.uniform(lo, hi)
        line = math.hypot(p[0] - goal.x, p[1] - goal.y)
        if line > d_hi or not water.contains(shapely.Point(p)):
            continue
        try:
            route = shortest_route(port, p, (goal.x, goal.y), margin=0.0)
        except ValueError:  # not connected to the berth through the water
            continue
        length = float(np.sum(np.hypot(*np.diff(route, axis=0).T)))
        if not d_lo <= length <= d_hi:
            continue
        leg = route[1] - route[0]
        tangent = math.atan2(leg[1], leg[0])
        weight = math.exp(-length / (HEADING_BLEND * L))
        psi = tangent + weight * float(wrap_angle(goal.psi - tangent))
        psi = float(wrap_angle(psi + rng.uniform(-HEADING_SPREAD, HEADING_SPREAD)))
        u_lo, u_hi = band.limits(line, L)
        u = rng.uniform(u_lo, u_hi)
        shape = shapely.Polygon(domain_vertices(dom, p[0], p[1], psi, u, 0.0))
        x = np.array([p[0], u, p[1], 0.0, psi, 0.0])
        if water.contains(shape) and (admissible is None or admissible(x)):
            return x, draw, length
    raise RuntimeError(f"no admissible start in {MAX_DRAWS} draws")


# -- hard starts (docs/studies.md, "Hard starts") ----------------------------------------
#: Clearance [beams] of the hull from the water's edge: next to a quay, a pier head, a wall.
HARD_CLEARANCE = (0.1, 1.0)
#: Surge speed [m/s at the ship's own scale x sqrt of its Froude ratio]: at rest or slow.
HARD_SPEED = (0.0, 0.1)
#: Largest angle [rad] between the bow and straight away from the berth along the route.
HARD_AWAY = math.radians(60.0)
#: Shortest-water-route distance from the berth [ship lengths].
HARD_DISTANCE = (2.0, 10.0)
#: Largest wind speed of a hard start [m/s at the ship's own scale].
HARD_WIND = 1.5
#: Water a hard start has ahead [ship lengths]: the hull swept this far along its heading
#: stays in the water (alongside a quay, not bow-on to a wall: the ship can get under way).
HARD_ROOM_AHEAD = 1.0


def hard_start(
    rng: np.random.Generator,
    port: Port,
    goal: DockingPose,
    L: float,
    B: float,
    speed_scale: float = 1.0,
    distance: tuple[float, float] = HARD_DISTANCE,
) -> tuple[np.ndarray, int, float]:
    """One random hard start (lab order) for ``goal`` in ``port``: at rest or slow
    (HARD_SPEED x ``speed_scale``), the hull (``L`` x ``B`` [m]) in the water within
    HARD_CLEARANCE beams of its edge and HARD_ROOM_AHEAD ship lengths of water ahead of
    it, the bow within HARD_AWAY of pointing straight away from the berth along the
    shortest water route, whose length is within ``distance`` ship lengths. Returns the
    start, the draws it took and its route length [m]; RuntimeError after MAX_DRAWS
    draws."""
    d_lo, d_hi = distance[0] * L, distance[1] * L
    x_min, y_min, x_max, y_max = port.bounds
    lo = np.array([max(x_min, goal.x - d_hi), max(y_min, goal.y - d_hi)])
    hi = np.array([min(x_max, goal.x + d_hi), min(y_max, goal.y + d_hi)])
    water, edge = port.water, port.water.boundary
    for draw in range(1, MAX_DRAWS + 1):
        p = rng.uniform(lo, hi)
        if math.hypot(p[0] - goal.x, p[1] - goal.y) > d_hi:
            continue
        psi_jitter = rng.uniform(-HARD_AWAY, HARD_AWAY)
        u = rng.uniform(*HARD_SPEED) * speed_scale
        if not water.contains(shapely.Point(p)):
            continue
        try:
            route = shortest_route(port, p, (goal.x, goal.y), margin=0.0)
        except ValueError:
            continue
        length = float(np.sum(np.hypot(*np.diff(route, axis=0).T)))
        if not d_lo <= length <= d_hi:
            continue
        leg = route[1] - route[0]
        psi = float(wrap_angle(math.atan2(leg[1], leg[0]) + math.pi + psi_jitter))
        hull = shapely.Polygon(ship_outline(p[0], p[1], psi, L, B))
        if not water.contains(hull):
            continue
        if not HARD_CLEARANCE[0] * B <= hull.distance(edge) <= HARD_CLEARANCE[1] * B:
            continue
        ahead = p + HARD_ROOM_AHEAD * L * np.array([math.cos(psi), math.sin(psi)])
        moved = shapely.Polygon(ship_outline(ahead[0], ahead[1], psi, L, B))
        if water.contains(hull.union(moved).convex_hull):
            return np.array([p[0], u, p[1], 0.0, psi, 0.0]), draw, length
    raise RuntimeError(f"no hard start in {MAX_DRAWS} draws")


#: Eight fixed hard starts in the pond for ship B (3 m): at rest next to the pier heads,
#: the bow pointing away from the berth (-3, -1, pi): x0 [m], y0 [m], psi [deg], wind
#: speed [m/s], the direction it blows from [deg].
POND_HARD_STARTS = (
    (1.9, -1.0, 0.0, 0.7, 0.0),
    (1.9, 1.0, 0.0, 1.0, 90.0),
    (1.9, 4.5, 0.0, 1.2, 270.0),
    (2.1, -1.5, 30.0, 1.5, 180.0),
    (1.9, 7.5, 0.0, 0.8, 45.0),
    (-4.0, 6.6, 0.0, 1.0, 135.0),
    (2.0, -8.5, -30.0, 1.5, 225.0),
    (0.6, -1.0, 90.0, 1.2, 300.0),
)
