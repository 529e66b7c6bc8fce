"""Port geometry: water polygon (holes = islands/piers), GeoJSON in/out, exact inside tests.

Coordinates are (x0, y0) in the MMG earth frame, metres (docs/ship_model.md,
"State and frames"; frames.py).
Orientation is normalised to shapely's ``orient(sign=+1)`` in (x0, y0) coordinates: the
exterior has positive signed area, holes negative. (Drawn the lab's way, x0 up and y0 to
the right, that exterior looks clockwise.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient
from shapely.validation import explain_validity

from .errors import InputError

__all__ = [
    "INUKAI_SOURCE",
    "Berth",
    "BerthFace",
    "DockingPose",
    "Port",
    "PortError",
    "clearance",
    "contains",
    "default_goal",
    "default_port",
    "points_inside",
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


@dataclass(frozen=True)
class Berth:
    """A named docking pose of a port (the ship's midship position and heading at rest)."""

    name: str
    pose: DockingPose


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
    berths: tuple[Berth, ...] = field(default=())

    def __post_init__(self) -> None:
        if not isinstance(self.water, Polygon) or self.water.is_empty:
            raise PortError("water: expected a non-empty shapely Polygon")
        if not self.water.is_valid:
            raise PortError(f"water: invalid polygon ({explain_validity(self.water)})")
        shapely.prepare(self.water)  # speeds up repeated covers/contains tests

    def berth(self, name: str | None = None) -> Berth:
        """The berth ``name``, or the port's only berth when ``name`` is None (InputError
        naming ``berth`` otherwise)."""
        names = [b.name for b in self.berths]
        if name is None:
            if len(self.berths) == 1:
                return self.berths[0]
            if not self.berths:
                raise InputError("berth", f"port {self.name!r} has no berth: give a goal pose")
            raise InputError("berth", f"port {self.name!r} has several berths: name one of {names}")
        for b in self.berths:
            if b.name == name:
                return b
        raise InputError("berth", f"port {self.name!r} has no berth {name!r} (it has {names})")

    @property
    def extent(self) -> float:
        """The larger side [m] of the water's bounding box."""
        x_min, y_min, x_max, y_max = self.water.bounds
        return float(max(x_max - x_min, y_max - y_min))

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


#: The pond's berth "west": alongside the pier's west face (y0 ~ -0.1), midship (x0, y0) =
#: (-3.0, -1.0) m, heading pi (toward -x0), stopped (docs/ship_model.md, "Ship outline and
#: the pond"). The minimum ship domain of either ship (0.75 L = 2.25 m fore/aft, B ~ 0.49
#: m abeam) then keeps about 0.44 m from the pier face (tested).
INUKAI_WEST_BERTH = DockingPose(x=-3.0, y=-1.0, psi=math.pi)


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
        berths=(Berth("west", INUKAI_WEST_BERTH),),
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
    """The pond's berth "west" (``INUKAI_WEST_BERTH``)."""
    return INUKAI_WEST_BERTH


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
