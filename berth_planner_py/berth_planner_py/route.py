"""Routes through the water: the shortest route (a visibility graph over the corners of
the water shrunk by a margin, searched with Dijkstra) and the planner's guide route (turn
from the start heading, then follow the shortest route). See docs/nlp.md, "Initial guess
and route".

Frame: MMG earth (x0, y0) [m], as in port.py. numpy + shapely only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import nearest_points

from .frames import wrap_angle
from .port import Port
from .ships.model import IPSI, IX, IY

#: Margin [m] kept from land by the guide route (about the ship domain's half-width).
ROUTE_MARGIN = 1.0
#: Turning radius [m] of the guide route's first turn (ship A turns at ~4 m).
GUESS_TURN_RADIUS = 6.0


def guide_route(port: Port, start, goal_xy, beam: float) -> np.ndarray:
    """The guide route (k, 2) [m] from a start state (lab order) to the goal point: a turn
    from the start heading toward the shortest water route, then that route; the shortest
    route alone where the turn (swept by the ``beam`` [m]) would leave the water."""
    p = np.array([start[IX], start[IY]])
    g = np.asarray(goal_xy, float)
    route = shortest_route(port, p, g, margin=ROUTE_MARGIN)
    arc = turn_then_straight(p, start[IPSI], route[1], GUESS_TURN_RADIUS)
    if arc is None:
        return route
    arc = arc[:-1]
    swept = shapely.LineString(arc).buffer(0.5 * beam)
    if not port.water.contains(swept):
        return route
    rest = shortest_route(port, arc[-1], g, margin=ROUTE_MARGIN)
    return np.vstack([arc, rest[1:]])


def turn_then_straight(
    start_xy, psi0: float, goal_xy, radius: float, n_arc: int = 24
) -> np.ndarray | None:
    """A path that leaves the start along its heading on a circle of ``radius`` [m], turning
    toward the goal until the tangent points at it, then runs straight (a Dubins-like
    'turn, straight' path in the MMG frame: heading psi means direction (cos psi, sin psi)).
    None when the turn is below 10 degrees or the goal lies inside the turning circle."""
    p = np.asarray(start_xy, float)
    g = np.asarray(goal_xy, float)
    bearing = np.arctan2(g[1] - p[1], g[0] - p[0])
    turn = float(wrap_angle(bearing - psi0))
    if abs(turn) < np.radians(10.0):
        return None
    side = np.sign(turn)  # +1: turn to starboard (psi increasing, clockwise)
    # centre of the turning circle: starboard side is (-sin psi, cos psi) in (x0, y0)
    c = p + side * radius * np.array([-np.sin(psi0), np.cos(psi0)])
    dc = g - c
    dist = float(np.hypot(*dc))
    if dist <= radius * 1.05:
        return None
    # heading on the circle advances from psi0; find where the tangent points at the goal
    phis = psi0 + side * np.linspace(0.0, 2 * np.pi, 721)
    pts = c + side * radius * np.stack([np.sin(phis), -np.cos(phis)], axis=1)
    to_goal = np.arctan2(g[1] - pts[:, 1], g[0] - pts[:, 0])
    mis = np.abs(wrap_angle(to_goal - phis))
    j = int(np.argmax(mis < np.radians(0.5)))
    if mis[j] >= np.radians(0.5) or j == 0:
        return None
    arc = pts[np.linspace(0, j, n_arc).astype(int)]
    return np.vstack([arc, g])


# --- shortest route -----------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _VisGraph:
    shrunk: shapely.geometry.base.BaseGeometry  # water eroded by the margin
    test: shapely.geometry.base.BaseGeometry  # the same, a hair larger (robust covers)
    nodes: np.ndarray  # (V, 2) reflex vertices of the shrunk water
    weights: np.ndarray  # (V, V) edge lengths, inf where not visible


def _reflex_vertices(geom: shapely.geometry.base.BaseGeometry) -> np.ndarray:
    out = []
    for poly in shapely.get_parts(geom):
        if not isinstance(poly, Polygon) or poly.is_empty:
            continue
        poly = orient(poly, sign=1.0)  # water to the left of every ring
        for ring in [poly.exterior, *poly.interiors]:
            c = np.asarray(ring.coords, dtype=float)[:-1, :2]
            prev, nxt = np.roll(c, 1, axis=0), np.roll(c, -1, axis=0)
            e1, e2 = c - prev, nxt - c
            cross = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
            out.append(c[cross < 0.0])  # right turn = reflex corner of the water
    return np.concatenate(out, axis=0) if out else np.zeros((0, 2))


def _visible(test: shapely.geometry.base.BaseGeometry, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Segment a[i]-b[i] lies in the (shrunk) water, vectorised."""
    if len(a) == 0:
        return np.zeros(0, dtype=bool)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    return np.asarray(shapely.covers(test, lines), dtype=bool)


_QUAD_SEGS = 8
# Round joins are polygonised with chords inside the true arc; eroding by margin/cos(half
# chord angle) keeps every chord at least ``margin`` from land (conservative by < 0.5 %).
_ARC_INFLATE = 1.0 / math.cos(math.pi / (4 * _QUAD_SEGS))


def _min_edge_distance(geom: shapely.geometry.base.BaseGeometry, boundary) -> float:
    """Smallest distance from any edge of geom's rings to the given boundary [m]."""
    edges = []
    for poly in shapely.get_parts(geom):
        for ring in [poly.exterior, *poly.interiors]:
            c = np.asarray(ring.coords, dtype=float)[:, :2]
            edges.append(np.stack([c[:-1], c[1:]], axis=1))
    if not edges:
        return math.inf
    return float(np.min(shapely.distance(shapely.linestrings(np.concatenate(edges)), boundary)))


def _erode(port: Port, margin: float) -> shapely.geometry.base.BaseGeometry:
    """port.water eroded so that every point is at least ``margin`` m from the boundary.

    The chords of polygonised round joins (and GEOS's own fillet spacing) come slightly
    closer than the buffer distance; the distance is inflated until the check passes.
    """
    if margin <= 0.0:
        return port.water
    m = margin * _ARC_INFLATE
    for _ in range(8):
        shrunk = port.water.buffer(-m, quad_segs=_QUAD_SEGS)
        if shrunk.is_empty:
            return shrunk
        actual = _min_edge_distance(shrunk, port.water.boundary)
        if actual >= margin * (1.0 - 1e-9):
            return shrunk
        m *= margin / max(actual, 0.5 * margin) * (1.0 + 1e-6)
    return shrunk


@lru_cache(maxsize=16)
def _visibility_graph(port: Port, margin: float) -> _VisGraph:
    shrunk = _erode(port, margin)
    test = shrunk.buffer(1e-6, quad_segs=_QUAD_SEGS)
    shapely.prepare(test)
    nodes = _reflex_vertices(shrunk)
    V = len(nodes)
    W = np.full((V, V), np.inf)
    if V > 1:
        i, j = np.triu_indices(V, k=1)
        vis = _visible(test, nodes[i], nodes[j])
        d = np.hypot(*(nodes[i] - nodes[j]).T)
        W[i[vis], j[vis]] = d[vis]
        W[j[vis], i[vis]] = d[vis]
    return _VisGraph(shrunk, test, nodes, W)


def _into(graph: _VisGraph, p: np.ndarray) -> np.ndarray:
    """p itself if it lies in the shrunk water, else the nearest point of the shrunk water."""
    if graph.test.covers(Point(p)):
        return p
    q = nearest_points(graph.shrunk, Point(p))[0]
    return np.array([q.x, q.y])


def _dijkstra(W: np.ndarray, src: int, dst: int) -> list[int]:
    N = len(W)
    dist = np.full(N, np.inf)
    prev = np.full(N, -1)
    done = np.zeros(N, dtype=bool)
    dist[src] = 0.0
    for _ in range(N):
        u = int(np.argmin(np.where(done, np.inf, dist)))
        if not np.isfinite(dist[u]) or u == dst:
            break
        done[u] = True
        nd = dist[u] + W[u]
        better = (nd < dist) & ~done
        dist[better] = nd[better]
        prev[better] = u
    if not np.isfinite(dist[dst]):
        return []
    path = [dst]
    while path[-1] != src:
        path.append(int(prev[path[-1]]))
    return path[::-1]


def shortest_route(
    port: Port,
    start_xy: Sequence[float] | np.ndarray,
    goal_xy: Sequence[float] | np.ndarray,
    margin: float,
) -> np.ndarray:
    """Shortest polyline (k, 2) [m] from start to goal in the water shrunk by ``margin`` m.

    Visibility graph over the reflex corners of port.water.buffer(-margin) plus start and
    goal, searched with Dijkstra. The corner graph is built once per (port, margin) and
    cached. A start/goal outside the shrunk water is projected to its nearest point there
    for the search; the true endpoints stay at the ends (that first/last leg is the caller's
    responsibility). Raises ValueError if no route exists (shrunk water empty or split).
    """
    if not (margin >= 0.0 and math.isfinite(margin)):
        raise ValueError("shortest_route: margin must be finite and >= 0")
    graph = _visibility_graph(port, float(margin))
    if graph.shrunk.is_empty:
        raise ValueError(f"shortest_route: no water left after shrinking by {margin} m")
    start = np.asarray(start_xy, dtype=float).reshape(2)
    goal = np.asarray(goal_xy, dtype=float).reshape(2)
    s, g = _into(graph, start), _into(graph, goal)

    V = len(graph.nodes)
    N = V + 2
    W = np.full((N, N), np.inf)
    W[:V, :V] = graph.weights
    for k, p in ((V, s), (V + 1, g)):
        vis = _visible(graph.test, np.repeat(p[None], V, axis=0), graph.nodes)
        d = np.where(vis, np.hypot(*(graph.nodes - p).T), np.inf)
        W[k, :V] = d
        W[:V, k] = d
    if _visible(graph.test, s[None], g[None])[0]:
        W[V, V + 1] = W[V + 1, V] = float(np.hypot(*(g - s)))
    path = _dijkstra(W, V, V + 1)
    if not path:
        raise ValueError(
            f"shortest_route: goal {goal.tolist()} not reachable from {start.tolist()} "
            f"with margin {margin} m"
        )
    pts = np.vstack([start, *(np.vstack([graph.nodes, s, g])[path]), goal])
    keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-9])
    return pts[keep]
