"""Ports as GeoJSON files: read (validated, errors naming the feature and field) and write.

The format is documented in docs/port_format.md; its structure is the JSON Schema
``schemas/port.schema.json`` shipped with the package. A FeatureCollection holds

- one ``water`` Polygon (holes: piers, islands), and optional ``obstacle`` Polygons that are
  taken out of it (moored ships, pontoons);
- ``berth`` Points (name, ``heading_deg``: the docking pose at rest) and ``berth_face``
  LineStrings; a face with ``side`` and ``offset`` also defines the berth alongside it.

Coordinates are in the local metric frame ([x0, y0] in m, x0 "north", headings clockwise
from x0) or, with ``"coordinates": "lonlat"`` and an ``origin``, RFC 7946 longitude and
latitude, converted to that frame around the origin (headings are then compass headings).
"""

from __future__ import annotations

import json
import math
import numbers
import warnings
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from shapely.geometry import LinearRing, Point, Polygon
from shapely.geometry.polygon import orient
from shapely.validation import explain_validity

from .errors import InputError
from .port import FRAME, Berth, BerthFace, DockingPose, Port, PortError, default_port

#: Metres per degree of latitude on the WGS 84 mean sphere (6371008.8 m radius).
METRES_PER_DEGREE = 6371008.8 * math.pi / 180.0
COORDINATE_SYSTEMS = ("local", "lonlat")
#: Positions converted from lon/lat are rounded to this many decimals of a metre (1 um,
#: far below a chart's accuracy and far above the conversion's rounding error).
LONLAT_DECIMALS = 6
KINDS = ("water", "obstacle", "berth", "berth_face")


@lru_cache(maxsize=1)
def port_schema() -> dict:
    """The JSON Schema of a port file."""
    text = resources.files("berth_planner_py").joinpath("schemas/port.schema.json").read_text()
    return json.loads(text)


def builtin_ports() -> tuple[str, ...]:
    """Names of the built-in ports: the pond ("inukai") and the harbours of
    docs/harbours.md (package files ``ports/<name>.geojson``)."""
    files = resources.files("berth_planner_py").joinpath("ports").iterdir()
    names = sorted(f.name.removesuffix(".geojson") for f in files if f.name.endswith(".geojson"))
    return ("inukai", *names)


def load_port(path: str | Path, name: str | None = None) -> Port:
    """Read a port from a GeoJSON file (see :func:`port_from_geojson`), or a built-in port
    by name (``builtin_ports``) when no such file exists."""
    p = Path(path)
    if not p.exists() and str(path) in builtin_ports():
        if str(path) == "inukai":
            return default_port()
        ref = resources.files("berth_planner_py").joinpath(f"ports/{path}.geojson")
        return port_from_geojson(json.loads(ref.read_text()), name=name, source=None)
    if not p.exists() and p.suffix == "":
        raise InputError(
            "port",
            f"{str(path)!r} is neither a built-in port ({', '.join(builtin_ports())}) "
            "nor a port file",
        )
    try:
        obj = json.loads(p.read_text(encoding="utf-8"))
    except OSError as e:
        raise InputError("port", f"{p}: cannot read ({e.strerror or e})") from e
    except json.JSONDecodeError as e:
        raise InputError(
            "port", f"{p}: not valid JSON (line {e.lineno}, column {e.colno}: {e.msg})"
        ) from e
    return port_from_geojson(obj, name=name, source=str(p))


def port_from_geojson(obj: Any, name: str | None = None, source: str | None = None) -> Port:
    """A validated Port from parsed GeoJSON: a FeatureCollection (docs/port_format.md), a
    single Polygon Feature or a bare Polygon geometry (water only). Raises PortError
    naming the path, e.g. "features[2].properties.heading_deg: ..."."""
    if isinstance(obj, dict) and obj.get("type") == "Polygon":
        obj = {"type": "Feature", "properties": {}, "geometry": obj}
    if isinstance(obj, dict) and obj.get("type") == "Feature":
        props = dict(obj.get("properties") or {})
        feature = {**obj, "properties": {"kind": "water", **props}}
        obj = {"type": "FeatureCollection", "properties": props, "features": [feature]}
    _check_schema(obj)
    props = obj.get("properties") or {}
    to_local = _converter(props)
    feats = obj["features"]
    kinds = [_kind(f) for f in feats]
    water_at = [i for i, k in enumerate(kinds) if k == "water"]
    if len(water_at) != 1:
        raise PortError(f"features: expected exactly one water Polygon, found {len(water_at)}")
    i = water_at[0]
    water = _parse_polygon(feats[i]["geometry"]["coordinates"], i, to_local)
    for j in (j for j, k in enumerate(kinds) if k == "obstacle"):
        obstacle = _parse_polygon(feats[j]["geometry"]["coordinates"], j, to_local)
        water = _subtract(water, obstacle, j)
    faces, berths = [], []
    for j, f in enumerate(feats):
        if kinds[j] == "berth_face":
            face, berth = _berth_face(f, j, len(faces), to_local)
            faces.append(face)
            berths += [berth] if berth is not None else []
        elif kinds[j] == "berth":
            berths.append(_berth_point(f, j, to_local))
    _check_berths(berths, water)
    water_props = feats[i].get("properties") or {}
    return Port(
        name=str(name or props.get("name") or water_props.get("name") or "custom"),
        source=str(props.get("source") or water_props.get("source") or source or "user GeoJSON"),
        water=orient(water, sign=1.0),
        berth_faces=tuple(faces),
        berths=tuple(berths),
    )


def port_to_geojson(port: Port) -> dict[str, Any]:
    """The port as a FeatureCollection in the local frame (read back by port_from_geojson)."""
    props = {"coordinates": "local", "frame": FRAME, "units": "m"}
    props |= {"name": port.name, "source": port.source}

    def ring(r) -> list[list[float]]:
        return [[float(x), float(y)] for x, y, *_ in r.coords]

    rings = [ring(port.water.exterior)] + [ring(h) for h in port.water.interiors]
    features: list[dict[str, Any]] = [_feature("Polygon", rings, kind="water")]
    for face in port.berth_faces:
        line = [list(face.p0), list(face.p1)]
        features.append(_feature("LineString", line, kind="berth_face", name=face.name))
    for b in port.berths:
        heading = math.degrees(b.pose.psi)
        point = [b.pose.x, b.pose.y]
        features.append(_feature("Point", point, kind="berth", name=b.name, heading_deg=heading))
    return {"type": "FeatureCollection", "properties": props, "features": features}


def _feature(gtype: str, coordinates, **props) -> dict[str, Any]:
    return {
        "type": "Feature",
        "properties": props,
        "geometry": {"type": gtype, "coordinates": coordinates},
    }


# --- checks -----------------------------------------------------------------------------


def _path(parts) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "(root)"


def _check_schema(obj: Any) -> None:
    import jsonschema

    validator = jsonschema.Draft202012Validator(port_schema())
    errors = sorted(validator.iter_errors(obj), key=lambda e: (len(e.absolute_path), e.message))
    if errors:
        e = jsonschema.exceptions.best_match(errors)
        raise PortError(f"{_path(e.absolute_path)}: {e.message}")


#: The kind of a feature that does not name one (``kind``, or ``role`` as older files say).
DEFAULT_KINDS = {"Polygon": "water", "LineString": "berth_face", "Point": "berth"}


def _kind(f: dict) -> str:
    p = f.get("properties") or {}
    kind = p.get("kind", p.get("role"))
    return kind if kind is not None else DEFAULT_KINDS[f["geometry"]["type"]]


def _converter(props: dict):
    """Positions of the file -> local (x0, y0) [m], and heading_deg -> psi [rad]."""
    system = props.get("coordinates", "local")
    if system == "local":
        return lambda lon_x, lat_y: (lon_x, lat_y)
    lon0, lat0 = props["origin"]
    east = METRES_PER_DEGREE * math.cos(math.radians(lat0))

    def lonlat(lon: float, lat: float) -> tuple[float, float]:
        # x0 north, y0 east, kept to LONLAT_RESOLUTION: the same port drawn in metres gives
        # the same positions, hence the same corridor and the same plan
        x, y = (lat - lat0) * METRES_PER_DEGREE, (lon - lon0) * east
        return round(x, LONLAT_DECIMALS), round(y, LONLAT_DECIMALS)

    return lonlat


def _number(v: Any, path: str) -> float:
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(float(v)):
        raise PortError(f"{path}: not a finite number ({v!r})")
    return float(v)


def _position(p: Any, path: str, to_local) -> tuple[float, float]:
    return to_local(_number(p[0], f"{path}[0]"), _number(p[1], f"{path}[1]"))


def _parse_ring(coords: list, path: str, to_local) -> list[tuple[float, float]]:
    pts = [_position(p, f"{path}[{j}]", to_local) for j, p in enumerate(coords)]
    if pts[0] != pts[-1]:
        raise PortError(f"{path}: ring not closed (first {list(pts[0])} != last {list(pts[-1])})")
    if not LinearRing(pts).is_simple:
        raise PortError(f"{path}: ring is not simple ({explain_validity(Polygon(pts))})")
    return pts


def _parse_polygon(coords: list, i: int, to_local) -> Polygon:
    path = f"features[{i}].geometry.coordinates"
    rings = [_parse_ring(r, f"{path}[{k}]", to_local) for k, r in enumerate(coords)]
    poly = Polygon(rings[0], rings[1:])
    if not poly.is_valid:
        raise PortError(f"{path}: invalid polygon ({explain_validity(poly)})")
    if not poly.area > 0.0:
        raise PortError(f"{path}: polygon has zero area")
    x_min, y_min, x_max, y_max = poly.bounds
    if x_max - x_min < 1.0 and y_max - y_min < 1.0 and max(map(abs, poly.bounds)) <= 180.0:
        raise PortError(
            f"{path}: extent {x_max - x_min:.3g} x {y_max - y_min:.3g} m looks like "
            'longitude/latitude degrees: say so with "coordinates": "lonlat" and an origin'
        )
    if max(map(abs, poly.bounds)) > 1e5:
        warnings.warn(
            f"{path}: coordinates beyond 100 km from the origin; shift them to a local "
            "origin near the berth for good numerical scaling",
            stacklevel=4,
        )
    return poly


def _subtract(water: Polygon, obstacle: Polygon, j: int) -> Polygon:
    rest = water.difference(obstacle)
    parts = [g for g in getattr(rest, "geoms", [rest]) if isinstance(g, Polygon) and g.area > 0]
    if len(parts) != 1:
        raise PortError(
            f"features[{j}].geometry: the obstacle splits the water into {len(parts)} parts"
        )
    return parts[0]


def _name(f: dict, j: int, default: str) -> str:
    name = (f.get("properties") or {}).get("name")
    return str(name) if name is not None else default


def _berth_point(f: dict, j: int, to_local) -> Berth:
    props = f["properties"]
    x, y = _position(f["geometry"]["coordinates"], f"features[{j}].geometry.coordinates", to_local)
    psi = math.radians(_number(props["heading_deg"], f"features[{j}].properties.heading_deg"))
    return Berth(_name(f, j, f"berth{j}"), DockingPose(x, y, psi))


def _berth_face(f: dict, j: int, k: int, to_local) -> tuple[BerthFace, Berth | None]:
    """The face, and the berth alongside it when ``side`` and ``offset`` are given: midship
    ``offset`` m off the face's middle on ``side`` (left or right of p0 -> p1), the bow
    toward p1."""
    path = f"features[{j}].geometry.coordinates"
    coords = f["geometry"]["coordinates"]
    p0, p1 = (_position(c, f"{path}[{n}]", to_local) for n, c in enumerate(coords))
    if math.dist(p0, p1) < 1e-6:
        raise PortError(f"{path}: the berth face has zero length")
    props = f.get("properties") or {}
    face = BerthFace(_name(f, j, f"face{k}"), p0, p1)
    if "side" not in props:
        return face, None
    off = _number(props["offset"], f"features[{j}].properties.offset")
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    n = math.hypot(dx, dy)
    # left of the direction (dx, dy) in (x0 north, y0 east), seen from above: (dy, -dx)
    sign = 1.0 if props["side"] == "left" else -1.0
    nx, ny = sign * dy / n, -sign * dx / n
    mid = (0.5 * (p0[0] + p1[0]) + off * nx, 0.5 * (p0[1] + p1[1]) + off * ny)
    name = str(props.get("berth", face.name))
    return face, Berth(name, DockingPose(mid[0], mid[1], math.atan2(dy, dx)))


def _check_berths(berths: list[Berth], water: Polygon) -> None:
    """Berth names unique, every berth's midship in the water."""
    seen: set[str] = set()
    for b in berths:
        if b.name in seen:
            raise PortError(f"features: two berths are named {b.name!r}")
        seen.add(b.name)
        if not water.contains(Point(b.pose.x, b.pose.y)):
            raise PortError(
                f"berth {b.name!r}: midship x0={b.pose.x:.2f}, y0={b.pose.y:.2f} m is not in "
                "the water"
            )
