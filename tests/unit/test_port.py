"""Port geometry, GeoJSON validation and exact inside tests (berth_planner_py.port)."""

import copy
import itertools
import json
import math

import numpy as np
import pytest
from shapely.geometry import Polygon, box

from berth_planner_py import domain as dm
from berth_planner_py import port as pt
from berth_planner_py import port_geojson as pg

SHIP_A = dm.DomainParams(L=3.0, B=0.4843, lam=1 / 47.0, W=7.5)
SHIP_B = dm.DomainParams(L=3.0, B=0.48925, lam=3 / 325, W=7.5)


@pytest.fixture(scope="module")
def inukai() -> pt.Port:
    return pt.default_port()


def square_collection(coords: list) -> dict:
    return {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {},
                "geometry": {"type": "Polygon", "coordinates": coords},
            }
        ],
    }


SQUARE = [[[0.0, 0.0], [20.0, 0.0], [20.0, 10.0], [0.0, 10.0], [0.0, 0.0]]]


# --- default port -----------------------------------------------------------------------


def test_default_port_geometry(inukai: pt.Port) -> None:
    w = inukai.water
    assert isinstance(w, Polygon) and w.is_valid
    assert inukai.name == "inukai"
    assert "NAOE-5thLab/mmg-1p1r-simulator" in inukai.source
    # shoreline polygon 0..19 is 3672.5 m^2 (spec: about 3670); the pier takes about 90 m^2
    assert 3500.0 < w.area < 3670.0
    x_min, y_min, x_max, y_max = w.bounds
    assert x_max - x_min == pytest.approx(113.2, abs=0.5)  # spec: about 113 m by 57 m
    assert y_max - y_min == pytest.approx(57.4, abs=0.5)
    assert w.exterior.is_ccw  # orientation normalised in (x0, y0)
    assert {f.name for f in inukai.berth_faces} == {"west", "east"}


def test_default_port_pier_is_land(inukai: pt.Port) -> None:
    inside = pt.points_inside(
        inukai, [(-10.0, 1.0), (-10.0, 4.5), (-3.0, -1.0), (1.0, 3.0), (-10.0, 10.0)]
    )
    assert inside.tolist() == [False, False, True, True, True]
    # the outer land box and the far shore are not water
    assert not pt.contains(inukai, (-30.0, 30.0))
    assert not pt.contains(inukai, (100.0, -30.0))


# --- ship outline -----------------------------------------------------------------------


def test_ship_outline_heading() -> None:
    o = pt.ship_outline(1.0, 2.0, 0.0, 3.0, 0.5)
    assert o.shape == (5, 2)
    assert o[2] == pytest.approx((2.5, 2.0))  # bow ahead along +x0
    assert o[0] == pytest.approx((-0.5, 1.75))  # aft port corner
    o = pt.ship_outline(0.0, 0.0, math.pi / 2, 3.0, 0.5)
    assert o[2] == pytest.approx((0.0, 1.5))  # heading psi = pi/2: bow toward +y0
    assert o[1] == pytest.approx((0.25, 0.9))  # port side (-y body) maps to +x0
    assert Polygon(o).area == pytest.approx(3.0 * 0.5 * 0.9)


# --- contains / clearance ---------------------------------------------------------------


def test_contains_polygon_and_edges(inukai: pt.Port) -> None:
    # all vertices in water but the polygon straddles the pier tip: not contained
    straddle = [(0.5, -1.0), (0.5, 7.0), (-0.5, 7.0), (-0.5, -1.0)]
    assert pt.points_inside(inukai, straddle).all()
    assert not pt.contains(inukai, straddle)
    assert pt.contains(inukai, pt.ship_outline(-3.0, -1.0, math.pi, 3.0, 0.4843))
    assert pt.contains(inukai, Polygon(pt.ship_outline(30.0, 0.0, 0.3, 3.0, 0.4843)))


def test_clearance_inside(inukai: pt.Port) -> None:
    # a 2 x 0.4 m box whose nearest boundary is the pier's west face (y0 ~ -0.1029 at x0 = -10)
    c = pt.clearance(inukai, box(-11.0, -1.0, -9.0, -0.6))
    assert c == pytest.approx(0.6 - 0.1029, abs=2e-3)


def test_clearance_negative_interior_maximum(inukai: pt.Port) -> None:
    # square entirely inside the west pier arm (y0 -0.103 .. 2.027 at x0 = -10); the
    # deepest point is the arm's centre line (y0 ~ 0.962), not a vertex of the square
    sq = box(-10.2, 0.8, -9.8, 1.2)
    assert not pt.contains(inukai, sq)
    assert pt.clearance(inukai, sq) == pytest.approx(-1.0647, abs=2e-3)


def test_clearance_continuous_and_signed(inukai: pt.Port) -> None:
    # slide a ship sideways into the west face: clearance decreases through zero smoothly
    ys = np.linspace(-1.0, 0.4, 15)
    cs = [pt.clearance(inukai, pt.ship_outline(-8.0, y, math.pi, 3.0, 0.4843)) for y in ys]
    assert all(a > b for a, b in itertools.pairwise(cs))
    for y, c in zip(ys, cs, strict=True):
        expected = -0.1 - (y + 0.4843 / 2)  # face y0 ~ -0.1017 at x0 ~ -8
        assert c == pytest.approx(expected, abs=5e-3)
        assert (c >= 0) == pt.contains(inukai, pt.ship_outline(-8.0, y, math.pi, 3.0, 0.4843))


# --- default goal -----------------------------------------------------------------------


@pytest.mark.parametrize("params", [SHIP_A, SHIP_B], ids=["A", "B"])
def test_default_goal_clear_of_pier(inukai: pt.Port, params: dm.DomainParams) -> None:
    g = pt.default_goal()
    assert (g.x, g.y, g.psi, g.u, g.v, g.r) == (-3.0, -1.0, math.pi, 0.0, 0.0, 0.0)
    assert set(g.to_dict()) == {"x", "y", "psi", "u", "v", "r"}
    dom = dm.domain_vertices(params, g.x, g.y, g.psi, 0.0, 0.0)  # stopped: minimum domain
    assert pt.contains(inukai, dom)
    c = pt.clearance(inukai, dom)
    assert c >= 0.3
    assert c == pytest.approx(0.4385, abs=5e-3)  # to the west face; documented value
    assert pt.contains(inukai, pt.ship_outline(g.x, g.y, g.psi, params.L, params.B))


# --- GeoJSON ------------------------------------------------------------------------------


def test_geojson_round_trip(inukai: pt.Port) -> None:
    gj = pg.port_to_geojson(inukai)
    assert gj["type"] == "FeatureCollection"
    props = gj["properties"]
    assert props["frame"] == "mmg_earth" and props["coordinates"] == "local"
    assert props["name"] == "inukai" and props["source"] == inukai.source
    assert gj["features"][0]["properties"]["kind"] == "water"
    back = pg.port_from_geojson(json.loads(json.dumps(gj)))
    assert back.water.equals_exact(inukai.water, 1e-12)
    assert back.name == inukai.name and back.source == inukai.source
    assert back.berth_faces == inukai.berth_faces and back.berths == inukai.berths
    assert back == inukai


def test_load_port_file_and_hole(tmp_path) -> None:
    hole = [[5.0, 4.0], [5.0, 6.0], [8.0, 6.0], [8.0, 4.0], [5.0, 4.0]]
    gj = square_collection([SQUARE[0], hole])
    path = tmp_path / "port.geojson"
    path.write_text(json.dumps(gj))
    p = pg.load_port(path)
    assert p.source == str(path) and p.name == "custom"
    assert len(p.water.interiors) == 1
    assert p.water.area == pytest.approx(200.0 - 6.0)
    assert not pt.contains(p, (6.0, 5.0))
    assert pg.port_from_geojson(pg.port_to_geojson(p)) == p


def test_bare_polygon_and_feature_and_orientation() -> None:
    cw = [list(reversed(SQUARE[0]))]
    p = pg.port_from_geojson({"type": "Polygon", "coordinates": cw}, name="sq")
    assert p.name == "sq"
    assert p.water.exterior.is_ccw
    f = {
        "type": "Feature",
        "properties": {"name": "feat"},
        "geometry": {"type": "Polygon", "coordinates": SQUARE},
    }
    assert pg.port_from_geojson(f).name == "feat"


def bad(mutate) -> dict:
    gj = copy.deepcopy(square_collection(copy.deepcopy(SQUARE)))
    mutate(gj)
    return gj


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda g: g["features"][0]["geometry"]["coordinates"][0][3].__setitem__(1, float("nan")),
         r"^features\[0\]\.geometry\.coordinates\[0\]\[3\]\[1\]: not a finite number"),
        (lambda g: g["features"][0]["geometry"]["coordinates"][0][2].__setitem__(0, "20"),
         r"^features\[0\]\.geometry\.coordinates\[0\]\[2\]\[0\]: '20' is not of type 'number'"),
        (lambda g: g["features"][0]["geometry"]["coordinates"][0].pop(),
         r"^features\[0\]\.geometry\.coordinates\[0\]: ring not closed"),
        (lambda g: g["features"][0]["geometry"]["coordinates"].__setitem__(
            0, [[0, 0], [1, 0], [0, 0]]),
         r"coordinates\[0\]: .* is too short"),
        (lambda g: g["features"][0]["geometry"]["coordinates"].__setitem__(
            0, [[0, 0], [20, 10], [20, 0], [0, 10], [0, 0]]),
         r"coordinates\[0\]: ring is not simple"),
        (lambda g: g["features"][0]["geometry"]["coordinates"].append(
            [[30, 0], [31, 0], [31, 1], [30, 1], [30, 0]]),
         r"^features\[0\]\.geometry\.coordinates: invalid polygon \(Hole lies outside shell"),
        (lambda g: g["features"][0]["geometry"].__setitem__(
            "coordinates", [[[135.0, 34.0], [135.001, 34.0], [135.001, 34.001], [135.0, 34.0]]]),
         r"looks like longitude/latitude degrees"),
        (lambda g: g["features"][0]["geometry"].__setitem__(
            "coordinates", [[[0, 0], [10, 0], [20, 0], [0, 0]]]),
         r"coordinates(\[0\])?: (ring is not simple|invalid polygon|polygon has zero area)"),
        (lambda g: g["features"].append(copy.deepcopy(g["features"][0])),
         r"^features: expected exactly one water Polygon, found 2"),
        (lambda g: g["features"][0]["properties"].__setitem__("frame", "enu"),
         r"^features\[0\]\.properties\.frame: 'mmg_earth' was expected"),
        (lambda g: g["features"][0]["geometry"].__setitem__("type", "MultiPolygon"),
         r"^features\[0\]\.geometry\.type: 'MultiPolygon' is not one of"),
        (lambda g: g.__setitem__("type", "GeometryCollection"),
         r"^type: 'FeatureCollection' was expected"),
    ],
    ids=["nan", "string", "open", "short", "bowtie", "hole-outside", "degrees", "degenerate",
         "two-polygons", "frame", "multipolygon", "type"],
)  # fmt: skip
def test_geojson_validation(mutate, match: str) -> None:
    with pytest.raises(pt.PortError, match=match):
        pg.port_from_geojson(bad(mutate))


def test_port_error_is_value_error(tmp_path) -> None:
    path = tmp_path / "broken.geojson"
    path.write_text("{not json")
    with pytest.raises(ValueError, match=r"broken\.geojson: not valid JSON"):
        pg.load_port(path)


def test_far_coordinates_warn() -> None:
    utm = [[[500000.0 + x, 3800000.0 + y] for x, y in ring] for ring in SQUARE]
    with pytest.warns(UserWarning, match="100 km"):
        pg.port_from_geojson({"type": "Polygon", "coordinates": utm})
