"""Draw the built-in harbours (model scale, for the 3 m ships A and B) and write them as
port files to berth_planner_py/berth_planner_py/ports/ plus a picture docs/harbours.png.

    python tools/make_harbours.py

Each harbour is a different difficulty (docs/harbours.md). Coordinates are local metres:
x0 "north" (up in the picture), y0 "east" (right), headings clockwise from x0.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from shapely.geometry import Polygon, box
from shapely.geometry.polygon import orient

from berth_planner_py.port import Berth, DockingPose, Port
from berth_planner_py.port_geojson import port_to_geojson

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "berth_planner_py" / "berth_planner_py" / "ports"
SOURCE = "drawn by tools/make_harbours.py (berth planner)"
#: Midship distance [m] from a quay face at a berth: the hull's half-beam (0.24 m) plus
#: room for the ship domain at rest (as the pond's berth, 0.9 m off its pier face).
OFF = 0.9


def slip() -> Port:
    """A slip 8 m wide between two piers off the south side of a 70 x 40 m basin; the
    berth is inside the slip, alongside its east pier, bow toward the slip's head."""
    water = box(0.0, 0.0, 70.0, 40.0).difference(box(0.0, 10.0, 22.0, 16.0))
    water = water.difference(box(0.0, 24.0, 22.0, 30.0))
    berth = Berth("slip", DockingPose(8.0, 24.0 - OFF, math.pi))
    return Port("slip", SOURCE, orient(water, 1.0), berths=(berth,))


def inner_basin() -> Port:
    """An inner basin 30 x 25 m behind an entrance channel 3 m (about 6 beams) wide and
    12 m long, off an outer basin 50 x 45 m; the berth is on the inner basin's west quay."""
    outer = box(42.0, 0.0, 92.0, 45.0)
    channel = box(30.0 - 1e-9, 21.0, 42.0 + 1e-9, 24.0)
    inner = box(0.0, 10.0, 30.0, 35.0)
    water = outer.union(channel).union(inner)
    berth = Berth("inner quay", DockingPose(15.0, 10.0 + OFF, math.pi))
    return Port("inner_basin", SOURCE, orient(Polygon(water.exterior), 1.0), berths=(berth,))


def island() -> Port:
    """An 80 x 50 m basin with an island in the approach and a moored ship (an obstacle)
    along the quay ahead of the berth."""
    water = box(0.0, 0.0, 80.0, 50.0)
    isle = Polygon([(34.0, 18.0), (44.0, 16.0), (48.0, 26.0), (40.0, 32.0), (33.0, 27.0)])
    moored = box(14.0, 0.0, 20.0, 0.6 + 1.2)  # a 6 m vessel moored alongside the quay
    water = water.difference(isle).difference(moored)
    berth = Berth("quay", DockingPose(6.0, OFF, math.pi))
    return Port("island", SOURCE, orient(water, 1.0), berths=(berth,))


def corner() -> Port:
    """An L-shaped basin (60 x 20 m, then 20 x 40 m to the east); the berth is in the
    inner corner's pocket, alongside the south quay of the eastern arm."""
    water = box(0.0, 0.0, 60.0, 20.0).union(box(40.0, 20.0, 60.0, 60.0))
    berth = Berth("corner", DockingPose(40.0 + OFF, 30.0, math.pi / 2))
    return Port("corner", SOURCE, orient(Polygon(water.exterior), 1.0), berths=(berth,))


HARBOURS = (slip, inner_basin, island, corner)


def picture(ports: list[Port], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from berth_planner_py.port import ship_outline

    fig, axes = plt.subplots(1, len(ports), figsize=(4 * len(ports), 4.5))
    for ax, port in zip(axes, ports, strict=True):
        w = port.water
        xs, ys = w.exterior.xy
        ax.fill(ys, xs, color="#d8ecf7")
        ax.plot(ys, xs, "k-", lw=1)
        for hole in w.interiors:
            hx, hy = hole.xy
            ax.fill(hy, hx, color="w")
            ax.plot(hy, hx, "k-", lw=1)
        for b in port.berths:
            o = ship_outline(b.pose.x, b.pose.y, b.pose.psi, 3.0, 0.49)
            ax.fill(o[:, 1], o[:, 0], color="tab:green")
            ax.annotate(b.name, (b.pose.y, b.pose.x), fontsize=8, xytext=(4, 4),
                        textcoords="offset points")  # fmt: skip
        ax.set_title(port.name)
        ax.set_aspect("equal")
        ax.set_xlabel("y0 [m]")
    axes[0].set_ylabel("x0 [m]")
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def main() -> None:
    OUT.mkdir(exist_ok=True)
    ports = [make() for make in HARBOURS]
    for port in ports:
        (OUT / f"{port.name}.geojson").write_text(json.dumps(port_to_geojson(port), indent=1))
    picture(ports, ROOT / "docs" / "harbours.png")


if __name__ == "__main__":
    main()
