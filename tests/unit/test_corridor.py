"""Convex-region corridor for the collision constraints (berth_planner_py.corridor)."""

import itertools
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon, box

from berth_planner_py import corridor as co
from berth_planner_py import domain as dm
from berth_planner_py import port as pt
from berth_planner_py import route as rt

EAST = (57.6, 10.0)  # east of the pier (y0 > 6.1), far up the pond
WEST_FACE = (-3.0, -1.0)  # the default berth, alongside the west face


@pytest.fixture(scope="module")
def inukai() -> pt.Port:
    return pt.default_port()


@pytest.fixture(scope="module")
def island() -> pt.Port:
    """40 x 20 m basin with a 6 x 4 m island in the middle."""
    water = box(0.0, 0.0, 40.0, 20.0).difference(box(17.0, 8.0, 23.0, 12.0))
    return pt.Port(name="island", source="test", water=water)


def assert_region_ok(port: pt.Port, r: co.ConvexRegion, disk: bool = True) -> Polygon:
    poly = co.region_polygon(r)
    assert poly.is_valid and poly.area > 0.0
    assert np.allclose(np.hypot(*r.A.T), 1.0)  # unit rows: A z - b is a signed distance
    assert poly.within(port.water.buffer(1e-6))
    assert r.contains(r.seed)[0]
    # the disk of the seed's clearance is inside (every face is at least that far away)
    if disk:  # holds unless the face cap had to shrink the box
        clear = port.water.boundary.distance(Point(r.seed))
        assert r.signed_distance(r.seed)[0] <= -clear + 1e-9
    return poly


# --- free_region --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "seed", [WEST_FACE, EAST, (1.5, 3.0), (0.5, -0.6), (-10.0, 10.0), (30.0, 0.0), (90.0, 17.0),
             (-17.0, -0.5), (-5.0, 7.0), (0.06, 2.5)],
)  # fmt: skip
def test_free_region_inside_water(inukai: pt.Port, seed) -> None:
    r = co.free_region(inukai, seed)
    assert r.n_faces <= 16
    assert_region_ok(inukai, r)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.floats(-17.5, 96.0), st.floats(-22.0, 36.0))
def test_free_region_property(x0: float, y0: float) -> None:
    port = pt.default_port()
    assume(port.water.covers(Point(x0, y0)))
    assert_region_ok(port, co.free_region(port, (x0, y0)))
    r = co.free_region(port, (x0, y0), max_halfplanes=6)
    assert r.n_faces <= 6
    assert_region_ok(port, r, disk=False)


def test_free_region_around_hole(island: pt.Port) -> None:
    for seed in [(15.0, 10.0), (20.0, 5.0), (25.0, 13.0), (2.0, 2.0), (17.0, 7.0)]:
        r = co.free_region(island, seed)
        poly = assert_region_ok(island, r)
        assert not poly.buffer(-1e-6).intersects(box(17.0, 8.0, 23.0, 12.0))


def test_free_region_seed_on_boundary(inukai: pt.Port) -> None:
    segs = inukai.segments()
    face = LineString(next(sg for sg in segs if tuple(sg[0]) == (0.1, -0.1)))  # west face
    seeds = [face.interpolate(5.0).coords[0], *inukai.water.exterior.coords[:-1]]
    for seed in seeds:  # on the west face, and at every vertex of the shoreline
        assert_region_ok(inukai, co.free_region(inukai, seed))
        r = co.free_region(inukai, seed, max_halfplanes=6)
        assert r.n_faces <= 6
        assert_region_ok(inukai, r, disk=False)


def test_free_region_face_cap(inukai: pt.Port) -> None:
    full = co.free_region(inukai, EAST)
    assert full.n_faces == 7
    capped = co.free_region(inukai, EAST, max_halfplanes=6)
    assert capped.n_faces <= 6
    poly = assert_region_ok(inukai, capped, disk=False)
    assert 0.0 < poly.area < co.region_polygon(full).area
    with pytest.raises(ValueError, match=">= 6"):
        co.free_region(inukai, EAST, max_halfplanes=5)


def _largest_ellipse(port: pt.Port, seed, heading: float, aspect: float) -> np.ndarray:
    """Points of the largest ellipse (aspect : 1, long axis along heading) around seed
    that meets no shoreline edge, found by bisection on its size with shapely."""
    th = np.linspace(0.0, 2 * np.pi, 90, endpoint=False)
    c, s = np.cos(heading), np.sin(heading)

    def ellipse(rho: float) -> np.ndarray:
        ex, ey = aspect * rho * np.cos(th), rho * np.sin(th)
        return np.column_stack([seed[0] + c * ex - s * ey, seed[1] + s * ex + c * ey])

    lo, hi = 0.0, 100.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if port.water.covers(Polygon(ellipse(mid))) else (lo, mid)
    return ellipse(0.98 * lo)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(
    st.floats(-17.5, 96.0), st.floats(-22.0, 36.0), st.floats(-np.pi, np.pi), st.floats(1.0, 4.0)
)
def test_stretched_region_holds_the_largest_ellipse(x0, y0, heading, aspect) -> None:
    """Grown in an ellipse's metric, a region lies in the water and contains the largest
    such ellipse around its seed (the disk property of the round metric, stretched)."""
    port = pt.default_port()
    assume(port.water.covers(Point(x0, y0)) and port.water.boundary.distance(Point(x0, y0)) > 0.05)
    r = co.free_region(port, (x0, y0), max_halfplanes=32, stretch=(heading, aspect))
    assert_region_ok(port, r, disk=False)
    assert np.all(r.contains(_largest_ellipse(port, (x0, y0), heading, aspect), tol=1e-7))


def test_stretch_of_aspect_one_is_the_round_metric(inukai: pt.Port) -> None:
    for seed in [EAST, (30.0, 0.0), (42.7, -15.5)]:
        a, b = co.free_region(inukai, seed), co.free_region(inukai, seed, stretch=(2.0, 1.0))
        assert np.allclose(a.A, b.A) and np.allclose(a.b, b.b)
    for bad in [(0.0, 0.5), (float("nan"), 2.0)]:
        with pytest.raises(ValueError, match="stretch"):
            co.free_region(inukai, EAST, stretch=bad)


def test_stretched_region_reaches_past_a_corner_along_the_heading(inukai: pt.Port) -> None:
    """A seed 1.4 m from the north shore just east of its corner (37.45, -15.35), heading
    west past it (feasibility case 175's neighbourhood): the round metric puts a face
    across the heading there, the stretched one a face along it, so the region reaches
    farther ahead (measured 3.5 m against 9.9 m)."""
    seed, heading = np.array([38.8, -14.6]), 2.9
    ahead = seed + np.linspace(0.0, 30.0, 3001)[:, None] * [np.cos(heading), np.sin(heading)]

    def reach(region: co.ConvexRegion) -> float:
        inside = region.contains(ahead)
        return 30.0 if inside.all() else float(np.argmin(inside)) * 0.01

    round_, stretched = (co.free_region(inukai, seed, 8, s) for s in (None, (heading, 3.0)))
    assert_region_ok(inukai, stretched, disk=False)
    assert reach(stretched) > 2.0 * reach(round_)


def test_free_region_rejects_land(inukai: pt.Port) -> None:
    with pytest.raises(ValueError, match="not in the water"):
        co.free_region(inukai, (-10.0, 1.0))  # on the pier


def test_region_helpers() -> None:
    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    r = co.ConvexRegion(A, np.array([2.0, 0.0, 1.0, 0.0]))
    assert co.region_polygon(r).equals(box(0.0, 0.0, 2.0, 1.0))
    assert r.signed_distance([(1.0, 0.5), (3.0, 0.5)]) == pytest.approx([-0.5, 1.0])
    p = r.padded(7)
    assert p.n_faces == 7
    pts = np.random.default_rng(0).uniform(-1, 3, size=(200, 2))
    assert np.array_equal(p.contains(pts), r.contains(pts))
    with pytest.raises(ValueError):
        r.padded(3)


# --- shortest_route -----------------------------------------------------------------------


def test_route_around_pier_tip(inukai: pt.Port) -> None:
    margin = 0.6
    route = rt.shortest_route(inukai, EAST, WEST_FACE, margin)
    assert route[0] == pytest.approx(EAST) and route[-1] == pytest.approx(WEST_FACE)
    assert np.any(route[:, 0] > 0.1)  # rounds the pier tip (x0 ~ 0.1)
    line = LineString(route)
    assert line.within(inukai.water)  # never crosses land
    assert inukai.water.boundary.distance(line) >= margin - 1e-6  # and keeps the margin
    # no longer than necessary: within 1 % of the straight-line distance here
    assert line.length < 1.01 * np.hypot(*np.subtract(EAST, WEST_FACE))


def test_route_from_slip_around_pier(inukai: pt.Port) -> None:
    route = rt.shortest_route(inukai, (-10.0, 10.0), (-10.0, -1.0), 0.6)
    line = LineString(route)
    assert line.within(inukai.water)
    assert route[:, 0].max() > 0.1 + 0.6 - 1e-6  # goes round the tip with the margin
    assert 27.5 < line.length < 30.0  # ~10.9 m to the tip, ~7.5 m round it, ~10.1 m back


def test_straight_route(inukai: pt.Port) -> None:
    route = rt.shortest_route(inukai, (60.0, 0.0), WEST_FACE, 0.5)
    seg = LineString([(60.0, 0.0), WEST_FACE])
    assert max(seg.distance(Point(p)) for p in route) < 1e-9
    assert LineString(route).length == pytest.approx(seg.length)


def test_route_projects_endpoints(inukai: pt.Port) -> None:
    start = (-10.0, -0.4)  # 0.3 m off the west face, inside the 1 m margin
    route = rt.shortest_route(inukai, start, (30.0, 0.0), 1.0)
    assert route[0] == pytest.approx(start)
    assert inukai.water.boundary.distance(Point(route[1])) == pytest.approx(1.0, abs=0.01)
    assert LineString(route[1:]).within(inukai.water.buffer(-0.99))


def test_route_around_island(island: pt.Port) -> None:
    route = rt.shortest_route(island, (10.0, 10.0), (30.0, 10.0), 1.0)
    assert len(route) >= 3
    assert not LineString(route).intersects(box(17.0, 8.0, 23.0, 12.0).buffer(0.99))


def test_route_unreachable(inukai: pt.Port) -> None:
    with pytest.raises(ValueError):
        rt.shortest_route(inukai, EAST, WEST_FACE, 40.0)


def test_route_timing(inukai: pt.Port) -> None:
    rt.shortest_route(inukai, EAST, WEST_FACE, 0.7)  # builds and caches the corner graph
    t = time.perf_counter()
    for _ in range(20):
        route = rt.shortest_route(inukai, EAST, WEST_FACE, 0.7)
    per_call = (time.perf_counter() - t) / 20
    # measured on the 2-core dev machine: ~1 ms per query after caching (~4 ms to build
    # the graph once); the budget is 50 ms. Not asserted, timing is machine dependent.
    assert per_call > 0.0 and len(route) >= 2


# --- corridor and assignment ------------------------------------------------------------


@pytest.mark.parametrize(
    ("start", "goal"),
    [(EAST, WEST_FACE), ((-10.0, 10.0), (-10.0, -1.0)), ((24.0, -5.0), WEST_FACE),
     ((90.0, 20.0), WEST_FACE)],
)  # fmt: skip
@pytest.mark.parametrize("aspect", [1.0, 3.0])
def test_corridor(inukai: pt.Port, start, goal, aspect) -> None:
    route = rt.shortest_route(inukai, start, goal, 0.6)
    regions = co.corridor(inukai, route, spacing=3.0, aspect=aspect)
    assert len(regions) >= 2
    polys = [assert_region_ok(inukai, r, disk=aspect == 1.0) for r in regions]
    for a, b in itertools.pairwise(polys):
        assert a.intersection(b).area >= 0.01  # consecutive regions overlap
    for a, b in itertools.pairwise(regions):
        assert not np.all(a.contains(co.region_polygon(b).exterior.coords, tol=1e-7))
    # the route is covered, and a dense sampling of it is assigned monotonically
    s = np.linspace(0.0, 1.0, 300)
    line = LineString(route)
    pts = np.array([line.interpolate(x, normalized=True).coords[0] for x in s])
    idx = co.assign_regions(regions, pts, pin_ends=True)
    assert idx[0] == 0 and idx[-1] == len(regions) - 1
    assert all(i <= j for i, j in itertools.pairwise(idx))
    assert all(regions[i].contains(p, tol=1e-7)[0] for i, p in zip(idx, pts, strict=True))


def test_corridor_goal_region_holds_minimum_domain(inukai: pt.Port) -> None:
    g = pt.default_goal()
    dom = dm.domain_vertices(dm.DomainParams(3.0, 0.4843, 1 / 47.0, 7.5), g.x, g.y, g.psi, 0, 0)
    regions = co.corridor(inukai, rt.shortest_route(inukai, EAST, (g.x, g.y), 0.6), spacing=3.0)
    assert np.all(regions[-1].contains(dom))


def test_corridor_around_island(island: pt.Port) -> None:
    route = rt.shortest_route(island, (5.0, 10.0), (35.0, 10.0), 1.0)
    regions = co.corridor(island, route, spacing=2.0)
    for r in regions:
        assert_region_ok(island, r)
    idx = co.assign_regions(regions, route)
    assert all(regions[i].contains(p, tol=1e-7)[0] for i, p in zip(idx, route, strict=True))


def test_a_sample_keeps_the_faces_of_its_region_its_domain_comes_nearest() -> None:
    """An octagon of radius 5 m and a sample whose domain (a 1 m square) sits 0.5 m inside
    its east face: with three rows per sample it keeps the east face and its two
    neighbours, the nearest faces; the start never binds; with as many rows as faces
    every face is kept, as without a selection; a 4-face region padded to three rows
    cannot lose a face it crosses."""
    ang = np.arange(8) * np.pi / 4
    octagon = co.ConvexRegion(np.column_stack([np.cos(ang), np.sin(ang)]), np.full(8, 5.0))
    square = np.array([[3.5, -0.5], [4.5, -0.5], [4.5, 0.5], [3.5, 0.5]])
    shapes = np.stack([square, square])  # the start and one sample
    A, b = co.sample_halfplanes([octagon], [0, 0], 2, 3, lambda: shapes)
    assert A.shape == (2, 3, 2) and b.shape == (2, 3)
    kept = {round(float(np.degrees(np.arctan2(n[1], n[0])))) % 360 for n in A[1]}
    assert kept == {0, 45, 315}
    assert np.all(b[0] == co.UNBOUNDED)
    A8, b8 = co.sample_halfplanes([octagon], [0, 0], 2, 8)
    assert np.allclose(A8[1], octagon.A) and np.allclose(b8[1], octagon.b)
    with pytest.raises(ValueError, match="shapes"):
        co.sample_halfplanes([octagon], [0, 0], 2, 3)
    A4 = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    strip = co.ConvexRegion(A4, np.array([4.0, 4.0, 0.3, 4.0]))  # the domain crosses y = 0.3
    _, b3 = co.sample_halfplanes([strip], [0, 0], 2, 3, lambda: shapes)
    assert 0.3 in b3[1].tolist() and 4.0 in b3[1].tolist()


def test_assign_regions_monotone_and_least_violation() -> None:
    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    left = co.ConvexRegion(A, np.array([6.0, 0.0, 2.0, 0.0]))  # x in [0, 6]
    right = co.ConvexRegion(A, np.array([10.0, -4.0, 2.0, 0.0]))  # x in [4, 10]
    pts = [(1, 1), (3, 1), (5, 1), (9, 1), (5, 1), (11, 1)]
    idx = co.assign_regions([left, right], pts)
    assert idx == [0, 0, 0, 1, 1, 1]  # never goes back; the last point violates least there
    # in the overlap the deeper fit wins: x = 4.5 is 0.5 m inside right, 1.5 m inside left
    assert co.assign_regions([left, right], [(4.5, 1.0)]) == [0]
    assert co.assign_regions([left, right], [(5.8, 1.0)]) == [1]
    assert co.assign_regions([left, right], [(5.8, 1.0), (1.0, 1.0)], pin_ends=True) == [0, 1]
    A_k, b_k = co.stacked_halfplanes([left, right], idx, m=6)
    assert A_k.shape == (6, 6, 2) and b_k.shape == (6, 6)
    inside = np.max(np.einsum("kij,kj->ki", A_k, np.asarray(pts, float)) - b_k, axis=1) <= 0
    assert inside.tolist() == [True, True, True, True, True, False]
