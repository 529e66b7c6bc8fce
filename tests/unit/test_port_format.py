"""The port file format (docs/port_format.md): berths, berth faces, obstacles, lon/lat
files, and one clear error for each kind of bad file."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

from berth_planner_py.errors import InputError
from berth_planner_py.planner import Planner
from berth_planner_py.port import PortError
from berth_planner_py.port_geojson import METRES_PER_DEGREE, port_from_geojson, port_to_geojson

#: A 60 x 30 m basin (x0 0..60 "north", y0 0..30 "east") with a quay along y0 = 0.
BASIN = [[0.0, 0.0], [60.0, 0.0], [60.0, 30.0], [0.0, 30.0], [0.0, 0.0]]


def feature(gtype, coordinates, **props):
    return {
        "type": "Feature",
        "properties": props,
        "geometry": {"type": gtype, "coordinates": coordinates},
    }


def harbour(*extra, **props) -> dict:
    return {
        "type": "FeatureCollection",
        "properties": {"name": "basin", **props},
        "features": [feature("Polygon", [BASIN], kind="water"), *extra],
    }


BERTH = feature("Point", [20.0, 2.0], kind="berth", name="quay", heading_deg=0.0)


def test_a_berth_point_is_the_docking_pose():
    port = port_from_geojson(harbour(BERTH))
    b = port.berth()
    assert b.name == "quay" and (b.pose.x, b.pose.y, b.pose.psi) == (20.0, 2.0, 0.0)
    assert port.berth("quay") is b


def test_a_berth_face_with_side_and_offset_defines_the_berth_alongside():
    face = feature(
        "LineString", [[10.0, 0.0], [30.0, 0.0]], kind="berth_face", name="q", side="right",
        offset=1.5, berth="alongside",
    )  # fmt: skip
    port = port_from_geojson(harbour(face))
    (b,) = port.berths
    # along +x0 (north); its right hand side is +y0 (east), the water here
    assert b.name == "alongside"
    assert (b.pose.x, b.pose.y) == pytest.approx((20.0, 1.5))
    assert b.pose.psi == pytest.approx(0.0)
    assert port.berth_faces[0].name == "q"


def test_obstacles_are_taken_out_of_the_water():
    moored = feature(
        "Polygon", [[[40, 10], [50, 10], [50, 12], [40, 12], [40, 10]]], kind="obstacle"
    )
    port = port_from_geojson(harbour(BERTH, moored))
    assert port.water.area == pytest.approx(60 * 30 - 20)
    assert len(port.water.interiors) == 1


def lonlat_harbour(lon0: float, lat0: float) -> dict:
    """``harbour(BERTH)`` drawn in lon/lat around (lon0, lat0)."""
    east = METRES_PER_DEGREE * math.cos(math.radians(lat0))

    def lonlat(x, y):
        return [lon0 + y / east, lat0 + x / METRES_PER_DEGREE]

    gj = harbour(
        feature("Point", lonlat(20.0, 2.0), kind="berth", name="quay", heading_deg=0.0),
        coordinates="lonlat",
        origin=[lon0, lat0],
    )
    gj["features"][0]["geometry"]["coordinates"] = [[lonlat(x, y) for x, y in BASIN]]
    return gj


def test_a_lonlat_file_gives_the_same_port_as_local_metres():
    port = port_from_geojson(lonlat_harbour(135.0, 34.0))
    local = port_from_geojson(harbour(BERTH))
    assert port.water.equals_exact(local.water, 0.0) and port.berths == local.berths


def test_the_written_file_reads_back():
    port = port_from_geojson(harbour(BERTH))
    assert port_from_geojson(json.loads(json.dumps(port_to_geojson(port)))) == port


def bad(mutate) -> dict:
    gj = copy.deepcopy(harbour(BERTH))
    mutate(gj)
    return gj


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda g: g["features"][1]["properties"].pop("heading_deg"),
         r"^features\[1\]\.properties: 'heading_deg' is a required property"),
        (lambda g: g["features"][1]["properties"].__setitem__("kind", "buoy"),
         r"^features\[1\]\.properties\.kind: 'berth' was expected"),
        (lambda g: g["features"][1]["geometry"].__setitem__("coordinates", [70.0, 2.0]),
         r"^berth 'quay': midship x0=70.00, y0=2.00 m is not in the water"),
        (lambda g: g["features"].append(copy.deepcopy(g["features"][1])),
         r"^features: two berths are named 'quay'"),
        (lambda g: g["properties"].__setitem__("coordinates", "lonlat"),
         r"^properties: 'origin' is a required property"),
        (lambda g: g["properties"].__setitem__("coordinates", "utm"),
         r"^properties\.coordinates: 'utm' is not one of"),
        (lambda g: g["features"].append(feature(
            "LineString", [[0, 0], [5, 0]], kind="berth_face", side="left")),
         r"^features\[2\]\.properties: 'offset' is a dependency of 'side'"),
        (lambda g: g["features"].append(feature(
            "Polygon", [[[-1, 10], [61, 10], [61, 12], [-1, 12], [-1, 10]]], kind="obstacle")),
         r"^features\[2\]\.geometry: the obstacle splits the water into 2 parts"),
        (lambda g: g["features"][0]["properties"].__setitem__("kind", "obstacle"),
         r"^features: expected exactly one water Polygon, found 0"),
    ],
    ids=["no-heading", "point-kind", "berth-on-land", "same-name", "lonlat-no-origin",
         "coordinates", "face-side-no-offset", "split", "no-water"],
)  # fmt: skip
def test_each_bad_file_gets_its_own_error(mutate, match):
    with pytest.raises(PortError, match=match):
        port_from_geojson(bad(mutate))


def test_berth_selection_names_the_choices():
    two = port_from_geojson(
        harbour(BERTH, feature("Point", [40.0, 2.0], kind="berth", name="b2", heading_deg=180))
    )
    assert two.berth("b2").pose.psi == pytest.approx(math.pi)
    with pytest.raises(InputError, match=r"^berth: .*several berths: name one of \['quay', 'b2'\]"):
        two.berth()
    with pytest.raises(InputError, match=r"^berth: .*has no berth 'b3'"):
        two.berth("b3")
    with pytest.raises(InputError, match=r"^berth: .*has no berth: give a goal pose"):
        port_from_geojson(harbour()).berth()


def test_a_port_at_another_scale_than_the_ship():
    tiny = copy.deepcopy(
        harbour(feature("Point", [1.0, 1.0], kind="berth", name="b", heading_deg=0))
    )
    tiny["features"][0]["geometry"]["coordinates"] = [[[x / 10, y / 10] for x, y in BASIN]]
    with pytest.raises(InputError, match=r"^port: 'basin' is 6 m across, 2 ship lengths"):
        Planner("A", port=port_from_geojson(tiny))
    huge = copy.deepcopy(harbour(BERTH))
    huge["features"][0]["geometry"]["coordinates"] = [[[x * 200, y * 200] for x, y in BASIN]]
    with pytest.warns(UserWarning, match="ship lengths"):
        Planner("A", port=port_from_geojson(huge))


def test_plan_cli_goes_to_the_named_berth_and_refuses_a_port_without_one(tmp_path, capsys):
    from berth_planner_py.cli import main

    bare = tmp_path / "bare.geojson"
    bare.write_text(json.dumps(harbour()))
    out = str(tmp_path / "plan.json")
    code = main(["plan", "--port", str(bare), "--start", "40,0.1,15,0,3.14,0", "--out", out])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "berth: port 'basin' has no berth" in err[0]
    named = tmp_path / "named.geojson"
    named.write_text(json.dumps(harbour(BERTH)))
    code = main(["plan", "--port", str(named), "--berth", "nope", "--start", "40,0,15,0,0,0",
                 "--out", out])  # fmt: skip
    assert code == 2 and "has no berth 'nope'" in capsys.readouterr().err


def test_the_documented_example_is_a_valid_port():
    import re
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "port_format.md").read_text()
    port = port_from_geojson(json.loads(re.search(r"```json\n(.*?)```", doc, re.S).group(1)))
    assert [b.name for b in port.berths] == ["quay", "north"]
    assert port.water.area == pytest.approx(60 * 30 - 20)


def test_a_lonlat_port_and_the_same_port_in_metres_give_the_same_plan():
    gj = lonlat_harbour(4.3, 51.9)
    plans = []
    for port in (port_from_geojson(gj), port_from_geojson(harbour(BERTH))):
        pl = Planner("A", port=port)
        res = pl.plan(pl.request((40.0, 0.2, 15.0, 0.0, math.pi, 0.0)))
        assert res.ok, res.reason
        plans.append(res.trajectory)
    a, b = plans
    assert a.tf == b.tf and np.array_equal(a.X, b.X) and np.array_equal(a.A, b.A)
