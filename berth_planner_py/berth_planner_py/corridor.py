"""Collision formulation helper for the NLP: a corridor of convex free-water regions.

Half-plane constraints over convex regions along a route found by a cheap graph search
(``route.py``); docs/nlp.md, "Ship domain and collision avoidance", gives the reasons and
the measurements. Pipeline:

  corridor(port, route, spacing)              seeds along the route -> ConvexRegion list
  assign_regions(regions, points)             monotone region index per knot
  stacked_halfplanes(regions, idx, m)         padded (A, b) per knot, as NLP parameters
  plan_corridor / sample_halfplanes           the same for a planner's guess and samples
  sample_domains                              the guess's ship domain at each sample

In the NLP, the elliptical ship domain of every collision sample s (the start and each RK4
sub-step end) must lie in its region: n_i . c + h(n_i) <= b_i for each row (unit normal
n_i, offset b_i [m]) with c the midship position and h the ellipse's support function
(constraints.domain_function).

Frame: MMG earth (x0, y0) [m], as in port.py. numpy + shapely only.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from .domain import domain_vertices
from .port import Port

__all__ = [
    "ConvexRegion",
    "assign_regions",
    "corridor",
    "free_region",
    "plan_corridor",
    "region_polygon",
    "sample_assignment",
    "sample_domains",
    "sample_halfplanes",
    "stacked_halfplanes",
]

_BOX_PAD = 1.0  # [m] bounding box around the port's water
_ON_LINE = 1e-9  # [m] tolerance for "on the face" / "touching"


# --- convex regions -----------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ConvexRegion:
    """Convex polygon {z : A z <= b} in (x0, y0) [m]; rows of A have unit norm.

    seed: the point it was grown from (or None).
    """

    A: np.ndarray
    b: np.ndarray
    seed: np.ndarray | None = field(default=None)

    @property
    def n_faces(self) -> int:
        return int(self.A.shape[0])

    def signed_distance(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """max_i (A_i z - b_i) per point [m]: > 0 outside (largest face violation), <= 0 inside."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        return np.max(p @ self.A.T - self.b, axis=1)

    def contains(
        self, points: np.ndarray | Sequence[Sequence[float]], tol: float = _ON_LINE
    ) -> np.ndarray:
        """Per point: inside or on the boundary (within tol [m])."""
        return self.signed_distance(points) <= tol

    def padded(self, m: int, slack: float = 1e3) -> ConvexRegion:
        """Same region with exactly m rows: extra rows repeat row 0 shifted out by ``slack`` m.

        For NLPs whose parameters have a fixed number of rows; the extra rows never bind.
        """
        k = self.n_faces
        if m < k:
            raise ValueError(f"region has {k} faces, cannot pad to {m}")
        A = np.vstack([self.A, np.repeat(self.A[:1], m - k, axis=0)])
        b = np.concatenate([self.b, np.full(m - k, self.b[0] + slack)])
        return ConvexRegion(A, b, self.seed)


def _clip_convex(V: np.ndarray, a: np.ndarray, c: float) -> np.ndarray:
    """Clip a convex polygon (k, 2) by the half-plane a.z <= c (Sutherland-Hodgman)."""
    if len(V) == 0:
        return V
    d = V @ a - c
    out = []
    k = len(V)
    for i in range(k):
        j = (i + 1) % k
        if d[i] <= 0.0:
            out.append(V[i])
        if (d[i] < 0.0 < d[j]) or (d[j] < 0.0 < d[i]):
            t = d[i] / (d[i] - d[j])
            out.append(V[i] + t * (V[j] - V[i]))
    return np.asarray(out, dtype=float).reshape(-1, 2)


def _polygon_vertices(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Vertices (counter-clockwise in (x0, y0)) of {A z <= b}, assumed bounded by its rows."""
    lo, hi = np.full(2, -1e6), np.full(2, 1e6)
    for _ in range(2):  # second pass from a tight box: intersections to full precision
        V = np.array([lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]], dtype=float)
        for a, c in zip(A, b, strict=True):
            V = _clip_convex(V, a, float(c))
            if len(V) == 0:
                return V
        lo, hi = V.min(axis=0) - 1.0, V.max(axis=0) + 1.0
    return V


def region_polygon(region: ConvexRegion) -> Polygon:
    """The region as a shapely Polygon (empty if the region is empty)."""
    V = _polygon_vertices(region.A, region.b)
    return Polygon(V) if len(V) >= 3 else Polygon()


def _prune(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keep only the rows that support an edge of positive length (facets)."""
    V = _polygon_vertices(A, b)
    keep: set[int] = set()
    for i in range(len(V)):
        p, q = V[i], V[(i + 1) % len(V)]
        if np.hypot(*(q - p)) <= 1e3 * _ON_LINE:
            continue
        res = np.abs(A @ p - b) + np.abs(A @ q - b)
        keep.add(int(np.argmin(res)))
    idx = sorted(keep)
    return A[idx], b[idx]


def _box_rows(box: tuple[float, float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    x_min, y_min, x_max, y_max = box
    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    b = np.array([x_max, -x_min, y_max, -y_min])
    return A, b


def _nearest_on_segments(
    P0: np.ndarray, P1: np.ndarray, s: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Nearest points q (M, 2) on segments P0-P1 to s, and distances (M,)."""
    d = P1 - P0
    dd = np.einsum("ij,ij->i", d, d)
    t = np.where(dd > 0.0, np.einsum("ij,ij->i", s - P0, d) / np.where(dd > 0.0, dd, 1.0), 0.0)
    q = P0 + np.clip(t, 0.0, 1.0)[:, None] * d
    return q, np.hypot(*(q - s).T)


def _stretch_map(stretch: tuple[float, float] | None) -> np.ndarray | None:
    """T (2, 2) with z' = T (z - seed): an ellipse of axis ratio ``aspect`` along
    ``heading`` [rad] becomes a circle (None without a stretch or at aspect 1)."""
    if stretch is None or stretch[1] == 1.0:
        return None
    heading, aspect = stretch
    c, s = math.cos(heading), math.sin(heading)
    return np.diag([1.0 / aspect, 1.0]) @ np.array([[c, s], [-s, c]])


def _greedy_halfplanes(
    segs: np.ndarray,
    seed: np.ndarray,
    box: tuple[float, float, float, float],
    T: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Separating half-planes between the seed and every obstacle segment within the box,
    nearest first in the metric |T (z - seed)| (Euclidean without T)."""
    P0, P1 = segs[:, 0], segs[:, 1]
    x_min, y_min, x_max, y_max = box
    active = ~(
        (np.maximum(P0[:, 0], P1[:, 0]) < x_min)
        | (np.minimum(P0[:, 0], P1[:, 0]) > x_max)
        | (np.maximum(P0[:, 1], P1[:, 1]) < y_min)
        | (np.minimum(P0[:, 1], P1[:, 1]) > y_max)
    )
    rows: list[np.ndarray] = []
    rhs: list[float] = []
    while active.any():
        idx = np.flatnonzero(active)
        if T is None:  # the round metric, in its own arithmetic: its regions (and so the
            # default plans) stay bit-identical to those measured before the stretch existed
            qs, dist = _nearest_on_segments(P0[idx], P1[idx], seed)
            j = int(np.argmin(dist))
            q, n = qs[j], (qs[j] - seed) / max(dist[j], 1e-300)
        else:  # nearest in the stretched frame, where the metric ellipse is a circle: the
            # face tangent to it there is a face tangent to the ellipse here
            qs, dist = _nearest_on_segments(
                (P0[idx] - seed) @ T.T, (P1[idx] - seed) @ T.T, np.zeros(2)
            )
            j = int(np.argmin(dist))
            q = seed + np.linalg.solve(T, qs[j])
            n = T.T @ (qs[j] / max(dist[j], 1e-300))
            n /= max(np.hypot(*n), 1e-300)
        if dist[j] <= _ON_LINE:  # seed on the boundary: the edge's outward normal (water left)
            e = P1[idx[j]] - P0[idx[j]]
            n = np.array([e[1], -e[0]]) / max(np.hypot(*e), 1e-300)
        c = float(n @ q)
        rows.append(n)
        rhs.append(c)
        e0 = P0[idx] @ n - c
        e1 = P1[idx] @ n - c
        drop = (e0 >= -_ON_LINE) & (e1 >= -_ON_LINE)
        drop[j] = True
        active[idx[drop]] = False
    A_box, b_box = _box_rows(box)
    A = np.vstack([np.asarray(rows).reshape(-1, 2), A_box])
    b = np.concatenate([np.asarray(rhs, dtype=float), b_box])
    return A, b


@lru_cache(maxsize=16)
def _port_segments(port: Port) -> np.ndarray:
    return port.segments()


def free_region(
    port: Port,
    seed_xy: Sequence[float] | np.ndarray,
    max_halfplanes: int = 16,
    stretch: tuple[float, float] | None = None,
) -> ConvexRegion:
    """Convex free-water region around a seed point (IRIS-like greedy separation).

    Every boundary edge (exterior and holes) is an obstacle segment. Repeatedly the nearest
    remaining segment to the seed gives the half-plane n.z <= n.q (q its nearest point,
    n = (q - seed)/|q - seed|), and every segment wholly on the far side is dropped. With a
    bounding box of the port, the result contains the disk around the seed of radius equal
    to the seed's clearance (unless the face cap below applies), and no boundary edge meets
    its interior, so it lies in the water. ``stretch`` = (heading [rad], aspect >= 1)
    measures "nearest" in the metric of an ellipse that long along the heading instead: the
    region then contains the largest such ellipse around the seed that meets no edge, and
    a corner ahead gives a face along the heading instead of one across it (regions for
    an elongated ship domain moving along a route). Redundant rows are removed. If more than
    ``max_halfplanes`` (>= 6) faces remain, the box is shrunk around the seed until they
    fit (the region gets smaller, never unsafe; a box small enough to meet at most one
    shoreline corner needs at most 6 faces).
    Raises ValueError if the seed is not in the water (or within 1e-9 m of it).
    """
    seed = np.asarray(seed_xy, dtype=float).reshape(2)
    if not np.all(np.isfinite(seed)) or port.water.distance(Point(seed)) > _ON_LINE:
        raise ValueError(f"free_region: seed {seed.tolist()} is not in the water")
    if max_halfplanes < 6:  # a box around a boundary vertex can need 2 + 4 faces
        raise ValueError("free_region: max_halfplanes must be >= 6")
    if stretch is not None and not (all(math.isfinite(v) for v in stretch) and stretch[1] >= 1.0):
        raise ValueError("free_region: stretch must be (finite heading, aspect >= 1)")
    T = _stretch_map(stretch)
    segs = _port_segments(port)
    x_min, y_min, x_max, y_max = port.bounds
    box = (x_min - _BOX_PAD, y_min - _BOX_PAD, x_max + _BOX_PAD, y_max + _BOX_PAD)
    half = max(
        abs(box[0] - seed[0]), abs(box[2] - seed[0]), abs(box[1] - seed[1]), abs(box[3] - seed[1])
    )
    while True:
        A, b = _prune(*_greedy_halfplanes(segs, seed, box, T))
        if len(A) <= max_halfplanes or half < 1e-3:
            return ConvexRegion(A, b, seed.copy())
        half *= 0.7
        box = (seed[0] - half, seed[1] - half, seed[0] + half, seed[1] + half)


# --- corridor -----------------------------------------------------------------------------


def _arc(route: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(route, axis=0).T))])


def _point_at(route: np.ndarray, arc: np.ndarray, s: float) -> np.ndarray:
    return np.array([np.interp(s, arc, route[:, 0]), np.interp(s, arc, route[:, 1])])


def _piece(route: np.ndarray, arc: np.ndarray, s0: float, s1: float) -> LineString:
    inner = route[(arc > s0) & (arc < s1)]
    pts = np.vstack([_point_at(route, arc, s0), inner, _point_at(route, arc, s1)])
    return LineString(pts)


def _inside(inner: ConvexRegion, outer: ConvexRegion) -> bool:
    V = _polygon_vertices(inner.A, inner.b)
    return bool(len(V) > 0 and np.all(outer.contains(V, tol=1e-7)))


def _linked(r0: ConvexRegion, r1: ConvexRegion, piece: LineString, min_overlap: float) -> bool:
    """Consecutive regions overlap by >= min_overlap m^2 and cover the route between them."""
    both = ConvexRegion(np.vstack([r0.A, r1.A]), np.concatenate([r0.b, r1.b]))
    if region_polygon(both).area < min_overlap:
        return False
    union = region_polygon(r0).union(region_polygon(r1)).buffer(1e-7)
    return bool(union.covers(piece))


def corridor(
    port: Port,
    route_xy: np.ndarray | Sequence[Sequence[float]],
    spacing: float,
    max_halfplanes: int = 16,
    min_overlap: float = 0.01,
    aspect: float = 1.0,
) -> list[ConvexRegion]:
    """Convex regions along a route polyline (k, 2) [m], in route order.

    ``aspect`` > 1 grows each region in the metric of an ellipse that long along the
    route's direction at its seed (``free_region``'s ``stretch``).

    Seeds at the route vertices and every ``spacing`` m of arc length (seeds outside the
    water are skipped; an interior seed less than spacing/2 after the previous one and
    inside its region is skipped too, which thins the vertices of rounded corners). A
    region contained in its predecessor is dropped (and a predecessor contained in its
    successor is replaced by it). Consecutive regions are made to overlap by at least
    ``min_overlap`` m^2 and to cover the route between their seeds, by inserting seeds
    halfway along the route where they do not (a warning if a gap cannot be closed).
    """
    route = np.asarray(route_xy, dtype=float).reshape(-1, 2)
    if len(route) == 0 or not np.all(np.isfinite(route)):
        raise ValueError("corridor: route must be a non-empty (k, 2) array of finite numbers")
    if not spacing > 0.0:
        raise ValueError("corridor: spacing must be > 0")
    arc = _arc(route)
    s_all = np.unique(np.concatenate([arc, np.arange(0.0, arc[-1], spacing)]))
    s_all = s_all[np.concatenate([[True], np.diff(s_all) > 1e-9])]
    pts = np.column_stack([np.interp(s_all, arc, route[:, 0]), np.interp(s_all, arc, route[:, 1])])
    ok = np.asarray(shapely.covers(port.water, shapely.points(pts)), dtype=bool)
    if not ok.any():
        raise ValueError("corridor: no route point lies in the water")

    def grow(s: float) -> tuple[float, ConvexRegion]:
        stretch = None
        if aspect > 1.0:
            d = _point_at(route, arc, min(s + 0.5, arc[-1])) - _point_at(
                route, arc, max(s - 0.5, 0.0)
            )
            if np.hypot(*d) > 1e-9:
                stretch = (math.atan2(d[1], d[0]), aspect)
        return s, free_region(port, _point_at(route, arc, s), max_halfplanes, stretch)

    seeds = s_all[ok]
    chain: list[tuple[float, ConvexRegion]] = []
    for n, s in enumerate(seeds):
        inner = 0 < n < len(seeds) - 1
        if (
            inner
            and chain
            and s - chain[-1][0] < 0.5 * spacing
            and chain[-1][1].contains(_point_at(route, arc, float(s)))[0]
        ):
            continue  # e.g. the many vertices of a rounded corner; linking below fills gaps
        item = grow(float(s))
        if chain and _inside(item[1], chain[-1][1]):
            continue
        while chain and _inside(chain[-1][1], item[1]):
            chain.pop()
        chain.append(item)

    k = 0
    while k + 1 < len(chain):
        (s0, r0), (s1, r1) = chain[k], chain[k + 1]
        if _linked(r0, r1, _piece(route, arc, s0, s1), min_overlap):
            k += 1
            continue
        sm = 0.5 * (s0 + s1)
        pm = _point_at(route, arc, sm)
        if s1 - s0 < 1e-3 or not port.water.covers(Point(pm)):
            warnings.warn(
                f"corridor: regions at arc {s0:.3f} m and {s1:.3f} m could not be linked",
                stacklevel=2,
            )
            k += 1
            continue
        chain.insert(k + 1, grow(sm))
    return [r for _, r in chain]


def assign_regions(
    regions: Sequence[ConvexRegion],
    points_xy: np.ndarray | Sequence[Sequence[float]],
    pin_ends: bool = False,
) -> list[int]:
    """Non-decreasing region index per point (e.g. the samples of an initial guess).

    ``points_xy`` is (n, 2), or (n, k, 2) for a shape of k vertices per point (then a
    point's distance is the worst of its vertices). Minimises, over monotone assignments,
    first the total violation sum max(0, d_ij), d_ij = regions[i].signed_distance(point j),
    then prefers the deepest fit (sum d_ij). So each point gets a region containing it
    whenever a monotone choice allows, else the one it violates least. pin_ends forces the
    first point into region 0 and the last into the last region.
    """
    P = np.asarray(points_xy, dtype=float)
    k = P.shape[1] if P.ndim == 3 else 1  # (n, k, 2): a shape per point, e.g. its domain
    P = P.reshape(-1, 2)
    R = len(regions)
    if R == 0:
        raise ValueError("assign_regions: no regions")
    if len(P) == 0:
        return []
    D = region_distances(regions, P).reshape(-1, k, R).max(axis=1)  # (n, R)
    C = 1e6 * np.maximum(D, 0.0) + D
    n = D.shape[0]
    # cost[j, i]: the least cost of points 0..j with point j in region i; its predecessor
    # is the first region i' <= i where cost[j - 1] reaches its running minimum
    cost = np.empty((n, R))
    cost[0] = C[0]
    if pin_ends:
        cost[0, 1:] = np.inf
    for j in range(1, n):
        cost[j] = C[j] + np.minimum.accumulate(cost[j - 1])
    last = R - 1 if pin_ends else int(np.argmin(cost[-1]))
    idx = [last]
    for j in range(n - 1, 0, -1):
        idx.append(int(np.argmin(cost[j - 1, : idx[-1] + 1])))  # first of equal minima
    return idx[::-1]


def region_distances(regions: Sequence[ConvexRegion], points: np.ndarray) -> np.ndarray:
    """``ConvexRegion.signed_distance`` of each of ``points`` (n, 2) [m] to each region,
    (n, R), computed for all regions at once."""
    A = np.vstack([r.A for r in regions])
    b = np.concatenate([r.b for r in regions])
    first = np.cumsum([0] + [r.n_faces for r in regions[:-1]])  # each region's first row
    return np.maximum.reduceat(np.asarray(points, float) @ A.T - b, first, axis=1)


def stacked_halfplanes(
    regions: Sequence[ConvexRegion], assignment: Sequence[int], m: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Per-point padded half-planes: A (n, m, 2), b (n, m), m = max faces if not given."""
    m = max(r.n_faces for r in regions) if m is None else m
    if len(assignment) == 0:
        return np.zeros((0, m, 2)), np.zeros((0, m))
    used = np.unique(assignment)  # each region padded once, then indexed per point
    padded = {int(i): regions[i].padded(m) for i in used}
    A = np.stack([padded[int(i)].A for i in used])
    b = np.stack([padded[int(i)].b for i in used])
    at = np.searchsorted(used, assignment)
    return A[at], b[at]


# --- the planner's corridor ----------------------------------------------------------------

#: Spacing [m] of the corridor's seeds along the route.
CORRIDOR_SPACING = 4.0
#: A warm start keeps the previous corridor while its guess fits it to this [m].
CORRIDOR_REUSE_TOL = 0.02
#: Offset [m] of the half-planes of a sample without a region (they never bind).
UNBOUNDED = 1e5


def _samples(X: np.ndarray, tf: float, S: int) -> list[np.ndarray]:
    """The knot states X (6, N+1) of a trajectory lasting tf [s], interpolated at the S
    uniformly spaced collision samples (lab order)."""
    ts = np.linspace(0.0, tf, S)
    tk = np.linspace(0.0, tf, X.shape[1])
    return [np.interp(ts, tk, X[i]) for i in range(6)]


def sample_domains(X: np.ndarray, tf: float, S: int, dom) -> np.ndarray:
    """The ship domain's vertices (S, k, 2) [m, earth frame] at the S collision samples of
    a trajectory (knots X (6, N+1), tf [s]); ``dom``: DomainParams."""
    x, u, y, v, psi, _ = _samples(X, tf, S)
    return domain_vertices(dom, x, y, psi, u, v)


def sample_assignment(
    regions: list[ConvexRegion], X: np.ndarray, tf: float, S: int, dom
) -> tuple[list[int], float]:
    """Region of each of the S collision samples of a trajectory (knots X (6, N+1), tf
    [s]), monotone along the corridor, and the worst excess [m] of a sample's ship domain
    (``dom``: DomainParams) over its region (the start excluded)."""
    shapes = sample_domains(X, tf, S, dom)
    idx = assign_regions(regions, shapes, pin_ends=False)
    ia = np.asarray(idx)
    fit = max(
        float(np.max(regions[i].signed_distance(shapes[1:][ia[1:] == i])))
        for i in np.unique(ia[1:])
    )
    return idx, fit


def _knot_path(port: Port, X: np.ndarray, route: Callable[[], np.ndarray]) -> np.ndarray:
    """The knot positions of X as a polyline, or ``route()`` where it leaves the water."""
    path = np.column_stack([X[0], X[2]])
    keep = np.concatenate([[True], np.hypot(*np.diff(path, axis=0).T) > 0.05])
    path = path[keep]
    if len(path) < 2 or not port.water.contains(LineString(path)):
        return route()
    return path


def plan_corridor(
    port: Port,
    route: Callable[[], np.ndarray],
    X: np.ndarray,
    tf: float,
    S: int,
    dom,
    options,
    shifted: bool,
    previous: list[ConvexRegion] | None = None,
) -> tuple[list[ConvexRegion], list[int] | None]:
    """Convex free regions for a guess (knots X (6, N+1), tf [s]) and, when known, its
    samples' region assignment (None: assign later). A ``shifted`` guess (a previous
    plan) keeps the ``previous`` corridor while it still fits it (every sample's domain
    within CORRIDOR_REUSE_TOL of its region: growing a corridor costs ~60 ms), else gets
    one grown along its own path; a linear guess one along the route (``route()``, (k, 2)
    [m]: called only when needed). ``options``: the PlannerOptions (halfplanes,
    corridor_aspect)."""
    if shifted and previous is not None:
        idx, fit = sample_assignment(previous, X, tf, S, dom)
        if fit <= CORRIDOR_REUSE_TOL:
            return previous, idx
    path = _knot_path(port, X, route) if shifted else route()
    regions = corridor(
        port,
        path,
        CORRIDOR_SPACING,
        max_halfplanes=options.halfplanes,
        aspect=options.corridor_aspect,
    )
    return regions, None


def sample_halfplanes(
    regions: list[ConvexRegion] | None,
    idx: list[int] | None,
    S: int,
    m: int,
    shapes: Callable[[], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(normals (S, m, 2), offsets (S, m)): each sample's m half-planes, from its region
    ``idx[s]``; the start (data) and every sample without regions get ones that never
    bind. A region of more than m faces gives the m its sample's shape comes nearest to
    or crosses (``shapes()``: the guess's domain vertices at the samples, (S, k, 2),
    ``sample_domains``; called only then): the others are left out of the NLP (the
    verification still checks the water)."""
    if regions is None:
        return np.tile(np.array([1.0, 0.0]), (S, m, 1)), np.full((S, m), UNBOUNDED)
    width = max(m, max(r.n_faces for r in regions))
    normals, offsets = stacked_halfplanes(regions, idx, width)  # (S, width, 2), (S, width)
    if width > m:
        if shapes is None:
            raise ValueError("sample_halfplanes: regions of more than m faces need the shapes")
        reach = np.einsum("swd,skd->swk", normals, shapes()).max(axis=2) - offsets
        keep = np.argsort(-reach, axis=1, kind="stable")[:, :m]
        normals = np.take_along_axis(normals, keep[:, :, None], axis=1)
        offsets = np.take_along_axis(offsets, keep, axis=1)
    normals, offsets = normals.copy(), offsets.copy()
    normals[0] = [1.0, 0.0]  # the start is data: no constraint on it
    offsets[0] = UNBOUNDED
    return normals, offsets
