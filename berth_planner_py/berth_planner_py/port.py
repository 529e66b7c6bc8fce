"""Port geometry: water polygon (holes = islands/piers), GeoJSON in/out, exact inside tests.

Coordinates are (x0, y0) in the MMG earth frame, metres (docs/ship_model.md,
"State and frames"; frames.py).
Orientation is normalised to shapely's ``orient(sign=+1)`` in (x0, y0) coordinates: the
exterior has positive signed area, holes negative. (Drawn the lab's way, x0 up and y0 to
the right, that exterior looks clockwise.)
"""

from __future__ import annotations

import json
import math
import numbers
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LinearRing, LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient
from shapely.validation import explain_validity

from .errors import InputError

__all__ = [
    "INUKAI_SOURCE",
    "BerthFace",
    "DockingPose",
    "Port",
    "PortError",
    "clearance",
    "contains",
    "default_goal",
    "default_port",
    "load_port",
    "points_inside",
    "port_from_geojson",
    "port_to_geojson",
    "ship_outline",
]

FRAME = "mmg_earth"
COORDINATES_NOTE = "coordinates are [x0, y0] in metres"


class PortError(InputError):
    """Invalid port description; the message starts with the offending field/path."""

    def __init__(self, message: str) -> None:
        field, sep, reason = message.partition(": ")
        super().__init__(field if sep else "port", reason if sep else message)


@dataclass(frozen=True)
class BerthFace:
    """A straight berthing face from p0 to p1, (x0, y0) [m]."""

    name: str
    p0: tuple[float, float]
    p1: tuple[float, float]


@dataclass(frozen=True)
class Port:
    """Navigable water of a port.

    water: shapely Polygon in (x0, y0) [m]; exterior = shoreline, holes = piers/islands.
    source: attribution of the geometry.
    """

    name: str
    source: str
    water: Polygon
    berth_faces: tuple[BerthFace, ...] = field(default=())

    def __post_init__(self) -> None:
        if not isinstance(self.water, Polygon) or self.water.is_empty:
            raise PortError("water: expected a non-empty shapely Polygon")
        if not self.water.is_valid:
            raise PortError(f"water: invalid polygon ({explain_validity(self.water)})")
        shapely.prepare(self.water)  # speeds up repeated covers/contains tests

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x0_min, y0_min, x0_max, y0_max) [m]."""
        x_min, y_min, x_max, y_max = self.water.bounds
        return float(x_min), float(y_min), float(x_max), float(y_max)

    def segments(self) -> np.ndarray:
        """All boundary edges (exterior, then holes) as an (M, 2, 2) array [m].

        Water lies to the left of each edge's direction (orientation is normalised).
        """
        rings = [self.water.exterior, *self.water.interiors]
        segs = []
        for ring in rings:
            c = np.asarray(ring.coords, dtype=float)[:, :2]
            segs.append(np.stack([c[:-1], c[1:]], axis=1))
        return np.concatenate(segs, axis=0)


@dataclass(frozen=True)
class DockingPose:
    """Berthing goal in the MMG frame: x, y = (x0, y0) [m] of midship, psi [rad], u, v, r.

    Field names follow the Plan JSON ``goal`` block (docs/ros_interface.md, "JSON messages").
    """

    x: float
    y: float
    psi: float
    u: float = 0.0
    v: float = 0.0
    r: float = 0.0

    def to_dict(self) -> dict[str, float]:
        return {"x": self.x, "y": self.y, "psi": self.psi, "u": self.u, "v": self.v, "r": self.r}


# --- the default port: Inukai pond --------------------------------------------------------

# Inukai pond boundary, (x0, y0) [m]. Source: NAOE-5thLab/mmg-1p1r-simulator
# pyshipsim/obj_obstacle/inukai.py (identical in AmaneSakanashi/test_SI_MMG), as restated
# in docs/ship_model.md, "Ship outline and the pond".
INUKAI_SOURCE = "NAOE-5thLab/mmg-1p1r-simulator pyshipsim/obj_obstacle/inukai.py"

# SURROUNDING vertices 0..19: the shoreline of the water (20..26 are the outer land box).
_INUKAI_SHORE = (
    (-17.404, -0.129),
    (-6.415, -11.812),
    (14.161, -8.581),
    (15.677, -18.325),
    (37.450, -15.347),
    (45.506, -21.619),
    (80.866, -8.148),
    (80.401, -1.094),
    (95.797, 17.218),
    (85.314, 35.801),
    (65.916, 28.996),
    (54.986, 28.871),
    (48.204, 31.124),
    (36.870, 22.788),
    (30.885, 16.476),
    (20.727, 11.136),
    (5.254, 11.688),
    (-5.744, 13.582),
    (-17.256, 13.635),
    (-17.151, 6.107),
)

# BERTH: the pier, 6.2 m wide between y0 = -0.1 and 6.1, tip at x0 ~ 0.1, with a 1 m slot.
_INUKAI_BERTH = (
    (-17.367, 3.028),
    (-17.230, 2.012),
    (0.055, 2.047),
    (0.100, -0.100),
    (-34.877, -0.110),
    (-34.921, 5.960),
    (0.139, 6.101),
    (0.077, 2.931),
)


def _largest_polygon(geom: BaseGeometry) -> Polygon:
    if isinstance(geom, Polygon):
        return geom
    polys = [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon)]
    if not polys:
        raise PortError("water: no polygon left")
    return max(polys, key=lambda g: g.area)


@lru_cache(maxsize=1)
def default_port() -> Port:
    """The Inukai pond (Osaka Univ.): shoreline 0..19 closed across the pier root, minus the pier.

    The pier touches the closing edge, so it becomes a notch of the exterior, not a hole.
    The 1 m slot inside the pier (y0 2.0..3.0, open at the tip) remains water; it is too
    narrow for either model ship (minimum domain 0.97 m wide) and leaves the water shrunk
    by 0.51 m or more (routes with such a margin never enter it). Area ~3582 m^2. Cached.
    """
    water = Polygon(_INUKAI_SHORE).difference(Polygon(_INUKAI_BERTH))
    water = _largest_polygon(shapely.make_valid(water) if not water.is_valid else water)
    water = orient(water, sign=1.0)
    west_face = BerthFace(
        "west", (0.100, -0.100), _face_end(water, (0.100, -0.100), (-34.877, -0.110))
    )
    east_face = BerthFace(
        "east", (0.139, 6.101), _face_end(water, (0.139, 6.101), (-34.921, 5.960))
    )
    return Port(
        name="inukai",
        source=INUKAI_SOURCE,
        water=water,
        berth_faces=(west_face, east_face),
    )


def _face_end(
    water: Polygon, p0: tuple[float, float], p1: tuple[float, float]
) -> tuple[float, float]:
    """Where the pier edge p0 -> p1 leaves the water (at the shoreline closing edge)."""
    edge = LineString([p0, p1]).intersection(water.buffer(1e-9))
    if isinstance(edge, LineString) and not edge.is_empty:
        coords = np.asarray(edge.coords)
        far = coords[np.argmax(np.hypot(*(coords - np.asarray(p0)).T))]
        return (round(float(far[0]), 3), round(float(far[1]), 3))
    return p1


def default_goal() -> DockingPose:
    """Default berthing pose in Inukai pond: alongside the pier's west face (y0 ~ -0.1).

    Midship (x0, y0) = (-3.0, -1.0) m, heading pi (toward -x0), stopped (docs/ship_model.md,
    "Ship outline and the pond"). The minimum ship domain of either ship (0.75 L = 2.25 m
    fore/aft, B ~ 0.49 m abeam) then keeps about 0.44 m from the pier face (tested).
    """
    return DockingPose(x=-3.0, y=-1.0, psi=math.pi)


# --- exact tests ----------------------------------------------------------------------------


def ship_outline(x0, y0, psi, L: float, B: float) -> np.ndarray:
    """The lab's "simple_ship" outline (docs/ship_model.md, "Ship outline and the pond") in
    the earth frame, (5, 2) [m] (inputs of shape S broadcast: S + (5, 2)).

    Body vertices (x/L, y/B): (-0.5,-0.5), (0.3,-0.5), (0.5,0), (0.3,0.5), (-0.5,0.5),
    rotated by psi (clockwise from x0) and translated to midship (x0, y0).
    """
    body = np.array([(-0.5, -0.5), (0.3, -0.5), (0.5, 0.0), (0.3, 0.5), (-0.5, 0.5)])
    xb, yb = body[:, 0] * L, body[:, 1] * B
    x0, y0, psi = (np.asarray(a, float)[..., None] for a in (x0, y0, psi))
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([x0 + xb * c - yb * s, y0 + xb * s + yb * c], axis=-1)


def _as_geometry(geom: BaseGeometry | Sequence[Sequence[float]] | np.ndarray) -> BaseGeometry:
    """Shapely geometry as is; an (n, 2) array is a polygon if n >= 3, else points; (2,) a point."""
    if isinstance(geom, BaseGeometry):
        return geom
    arr = np.asarray(geom, dtype=float)
    if arr.ndim == 1 and arr.shape == (2,):
        return Point(arr)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"expected a shapely geometry or an (n, 2) array, got shape {arr.shape}")
    if len(arr) >= 3:
        poly = Polygon(arr)
        if not poly.is_valid:
            raise ValueError(f"vertices do not form a valid polygon ({explain_validity(poly)})")
        return poly
    return shapely.MultiPoint(arr)


def points_inside(port: Port, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    """Per point (n, 2) [m]: True where it lies in the water (boundary counts as inside)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    return np.asarray(shapely.covers(port.water, shapely.points(pts)), dtype=bool)


def contains(port: Port, geom: BaseGeometry | Sequence[Sequence[float]] | np.ndarray) -> bool:
    """Exact test: the geometry lies in the water (touching the boundary counts as inside).

    ``geom``: a shapely geometry, or an (n, 2) array of vertices (n >= 3: the polygon they
    close, so edges are tested too; n < 3: the points), or a single (2,) point.
    """
    return bool(port.water.covers(_as_geometry(geom)))


def clearance(
    port: Port, geom: BaseGeometry | Sequence[Sequence[float]] | np.ndarray, tol: float = 1e-4
) -> float:
    """Signed clearance [m] of a polygon (or points) from the water boundary.

    Inside (covered by the water): the minimum distance to the boundary, >= 0.
    Otherwise: minus the largest distance from any point of the geometry to the water, i.e.
    how deep the geometry reaches into land (equals -distance when it is entirely outside).
    The two branches meet continuously at 0 (touching). The negative branch is found by
    bisection on buffers of the water, to within ``tol`` [m].
    """
    g = _as_geometry(geom)
    water = port.water
    if water.covers(g):
        return float(water.boundary.distance(g))
    coords = np.asarray(shapely.get_coordinates(g), dtype=float)
    lo = float(np.max(shapely.distance(water, shapely.points(coords))))
    # the deepest point is usually a vertex; check that first
    if water.buffer(lo + 0.5 * tol, quad_segs=64).covers(g):
        return -lo
    diam = float(np.max(np.ptp(coords, axis=0))) * math.sqrt(2.0)
    hi = lo + diam + tol
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if water.buffer(mid, quad_segs=64).covers(g):
            hi = mid
        else:
            lo = mid
    return -0.5 * (lo + hi)


# --- GeoJSON ------------------------------------------------------------------------------


def port_to_geojson(port: Port) -> dict[str, Any]:
    """FeatureCollection: one water Polygon feature plus one LineString per berth face."""
    props = {
        "frame": FRAME,
        "units": "m",
        "coordinates": COORDINATES_NOTE,
        "name": port.name,
        "source": port.source,
    }

    def ring(r: LinearRing) -> list[list[float]]:
        return [[float(x), float(y)] for x, y, *_ in r.coords]

    features: list[dict[str, Any]] = [
        {
            "type": "Feature",
            "properties": {"role": "water", **props},
            "geometry": {
                "type": "Polygon",
                "coordinates": [ring(port.water.exterior)]
                + [ring(h) for h in port.water.interiors],
            },
        }
    ]
    for face in port.berth_faces:
        features.append(
            {
                "type": "Feature",
                "properties": {"role": "berth_face", "name": face.name},
                "geometry": {"type": "LineString", "coordinates": [list(face.p0), list(face.p1)]},
            }
        )
    # RFC 7946 allows foreign members; the collection-level properties repeat the frame note
    return {"type": "FeatureCollection", "properties": props, "features": features}


def load_port(path: str | Path, name: str | None = None) -> Port:
    """Read a port from a GeoJSON file (see port_from_geojson)."""
    p = Path(path)
    try:
        obj = json.loads(p.read_text(encoding="utf-8"))
    except OSError as e:
        raise PortError(f"{p}: cannot read ({e.strerror or e})") from e
    except json.JSONDecodeError as e:
        raise PortError(f"{p}: not valid JSON (line {e.lineno}, column {e.colno}: {e.msg})") from e
    return port_from_geojson(obj, name=name, source=str(p))


def port_from_geojson(obj: Any, name: str | None = None, source: str | None = None) -> Port:
    """Build a validated Port from parsed GeoJSON.

    Accepts a FeatureCollection with exactly one Polygon feature (plus optional LineString
    features with ``properties.role == "berth_face"``; other LineString/Point features are
    ignored), a single Polygon Feature, or a bare Polygon geometry. Coordinates are
    [x0, y0] in metres (MMG earth frame); a third value per position is ignored.

    Checks: rings closed with >= 4 positions of finite numbers, each ring simple, the
    polygon valid (shapely) with area > 0. ``properties.frame`` / ``units``, when present,
    must be "mmg_earth" / "m". Decision on units: an extent below 1 m in both directions
    with all values inside [-180, 180] x [-90, 90] is rejected as longitude/latitude
    degrees (no real berth fits in 1 m); coordinates beyond 1e5 m only warn (shift to a
    local origin for good NLP scaling). Orientation is normalised, holes kept.
    Raises PortError naming the path, e.g. "features[0].geometry.coordinates[0][3]: ...".
    """
    if not isinstance(obj, dict):
        raise PortError("(root): expected a GeoJSON object")
    kind = obj.get("type")
    props: dict[str, Any] = {}
    faces: list[BerthFace] = []
    if kind == "FeatureCollection":
        props.update(_props(obj, "properties", check=True))
        feats = obj.get("features")
        if not isinstance(feats, list):
            raise PortError("features: expected a list of Features")
        water_at: list[int] = []
        for i, f in enumerate(feats):
            fpath = f"features[{i}]"
            gtype = _feature_geometry(f, fpath).get("type")
            if gtype == "Polygon":
                water_at.append(i)
            elif gtype == "LineString":
                fprops = _props(f, f"{fpath}.properties")
                if fprops.get("role") == "berth_face":
                    faces.append(_berth_face(f, fpath, len(faces)))
            elif gtype != "Point":
                raise PortError(
                    f"{fpath}.geometry.type: {gtype!r} not supported (one water Polygon, "
                    "optional LineString berth faces)"
                )
        if len(water_at) != 1:
            raise PortError(
                f"features: expected exactly one Polygon feature, found {len(water_at)}"
            )
        i = water_at[0]
        props.update(_props(feats[i], f"features[{i}].properties", check=True))
        geom, gpath = feats[i]["geometry"], f"features[{i}].geometry"
    elif kind == "Feature":
        geom, gpath = _feature_geometry(obj, "(root)"), "geometry"
        props.update(_props(obj, "properties", check=True))
    elif kind == "Polygon":
        geom, gpath = obj, ""
    else:
        raise PortError(f"type: expected FeatureCollection, Feature or Polygon, got {kind!r}")

    if geom.get("type") != "Polygon":
        raise PortError(f"{_join(gpath, 'type')}: expected 'Polygon', got {geom.get('type')!r}")
    water = _parse_polygon(geom.get("coordinates"), _join(gpath, "coordinates"))
    return Port(
        name=str(name or props.get("name") or "custom"),
        source=str(props.get("source") or source or "user GeoJSON"),
        water=water,
        berth_faces=tuple(faces),
    )


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def _props(obj: dict[str, Any], path: str, check: bool = False) -> dict[str, Any]:
    p = obj.get("properties")
    if p is None:
        return {}
    if not isinstance(p, dict):
        raise PortError(f"{path}: expected an object or null")
    if check:
        _check_frame(p, path)
    return p


def _feature_geometry(f: Any, path: str) -> dict[str, Any]:
    if not isinstance(f, dict) or f.get("type") != "Feature":
        raise PortError(f"{path}: expected a Feature object")
    g = f.get("geometry")
    if not isinstance(g, dict):
        raise PortError(f"{path}.geometry: expected a geometry object")
    return g


def _check_frame(props: dict[str, Any], path: str) -> None:
    frame = props.get("frame")
    if frame is not None and frame != FRAME:
        raise PortError(
            f"{path}.frame: {frame!r} not supported; give [x0, y0] in metres in the {FRAME!r} frame"
        )
    units = props.get("units")
    if units is not None and units not in ("m", "metre", "meter", "metres", "meters"):
        raise PortError(f"{path}.units: {units!r} not supported; coordinates must be metres")


def _number(v: Any, path: str) -> float:
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(float(v)):
        raise PortError(f"{path}: not a finite number ({v!r})")
    return float(v)


def _position(p: Any, path: str) -> tuple[float, float]:
    if not isinstance(p, (list, tuple)) or len(p) not in (2, 3):
        raise PortError(f"{path}: expected a position [x0, y0]")
    return _number(p[0], f"{path}[0]"), _number(p[1], f"{path}[1]")


def _parse_ring(coords: Any, path: str) -> list[tuple[float, float]]:
    if not isinstance(coords, list):
        raise PortError(f"{path}: expected a list of positions")
    pts = [_position(p, f"{path}[{j}]") for j, p in enumerate(coords)]
    if len(pts) < 4:
        raise PortError(f"{path}: a ring needs at least 4 positions (closed), got {len(pts)}")
    if pts[0] != pts[-1]:
        raise PortError(f"{path}: ring not closed (first {list(pts[0])} != last {list(pts[-1])})")
    ring = LinearRing(pts)
    if not ring.is_simple:
        raise PortError(f"{path}: ring is not simple ({explain_validity(Polygon(pts))})")
    return pts


def _parse_polygon(coords: Any, path: str) -> Polygon:
    if not isinstance(coords, list) or not coords:
        raise PortError(f"{path}: expected a non-empty list of rings")
    rings = [_parse_ring(r, f"{path}[{i}]") for i, r in enumerate(coords)]
    poly = Polygon(rings[0], rings[1:])
    if not poly.is_valid:
        raise PortError(f"{path}: invalid polygon ({explain_validity(poly)})")
    if not poly.area > 0.0:
        raise PortError(f"{path}: polygon has zero area")
    x_min, y_min, x_max, y_max = poly.bounds
    if (
        x_max - x_min < 1.0
        and y_max - y_min < 1.0
        and max(abs(x_min), abs(x_max)) <= 180.0
        and max(abs(y_min), abs(y_max)) <= 90.0
    ):
        raise PortError(
            f"{path}: extent {x_max - x_min:.3g} x {y_max - y_min:.3g} looks like "
            "longitude/latitude degrees; coordinates must be [x0, y0] in metres"
        )
    if max(abs(x_min), abs(x_max), abs(y_min), abs(y_max)) > 1e5:
        warnings.warn(
            f"{path}: coordinates beyond 100 km from the origin; shift them to a local "
            "origin near the berth for good numerical scaling",
            stacklevel=3,
        )
    return orient(poly, sign=1.0)


def _berth_face(f: dict[str, Any], path: str, k: int) -> BerthFace:
    coords = f["geometry"].get("coordinates")
    cpath = f"{path}.geometry.coordinates"
    if not isinstance(coords, list) or len(coords) != 2:
        raise PortError(f"{cpath}: a berth face is a LineString of exactly 2 positions")
    p0 = _position(coords[0], f"{cpath}[0]")
    p1 = _position(coords[1], f"{cpath}[1]")
    name = (f.get("properties") or {}).get("name") or f"face{k}"
    return BerthFace(str(name), p0, p1)
