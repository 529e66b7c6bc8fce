"""A fixed scenario per built-in harbour (docs/harbours.md): ship A from a start in the
open water to the harbour's berth, in a 0.5 m/s wind from 45 degrees. The harbours'
counterpart of the paper's six cases."""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..plan_message import to_plan_dict
from ..planner import Planner
from ..port_geojson import load_port
from ..problem import PlannerOptions

#: harbour -> start (lab order x0, u, y0, v, psi, r: m, m/s, m, m/s, rad, rad/s)
HARBOUR_STARTS = {
    "slip": (60.0, 0.25, 20.0, 0.0, math.pi, 0.0),
    "inner_basin": (58.0, 0.25, 22.5, 0.0, math.pi, 0.0),
    "island": (70.0, 0.25, 25.0, 0.0, math.pi, 0.0),
    "corner": (10.0, 0.25, 10.0, 0.0, 0.0, 0.0),
}
#: Wind of every scenario: speed [m/s], direction it blows from [rad].
HARBOUR_WIND = (0.5, math.radians(45.0))


def harbour_scenario(name: str):
    """(port, start, wind) of a built-in harbour's scenario (InputError naming ``port``
    for another name)."""
    from ..errors import InputError

    if name not in HARBOUR_STARTS:
        raise InputError(
            "port", f"expected a built-in harbour with a scenario, one of {list(HARBOUR_STARTS)}"
        )
    return load_port(name), HARBOUR_STARTS[name], HARBOUR_WIND


def scenario(case: int, harbour: str | None = None):
    """(port, start, wind (speed m/s, direction rad)) of a paper case in the pond, or of a
    built-in ``harbour``'s scenario when one is named (the demo and the closed loop)."""
    if harbour is not None:
        return harbour_scenario(harbour)
    from ..port import default_port
    from .cases import PAPER_CASES

    start, wind_dir_deg, wind_speed = PAPER_CASES[case]
    return default_port(), start, (wind_speed, math.radians(wind_dir_deg))


def run_harbour_cases(
    out: Path | None, ship: str = "A", options: PlannerOptions | None = None, log=print
) -> list[dict]:
    """Plan every harbour's scenario; write each plan, a figure and summary.md to ``out``
    (None: nothing written). Returns one row per harbour."""
    from ..plots import plot_plan

    rows = []
    for name, start in HARBOUR_STARTS.items():
        port = load_port(name)
        planner = Planner(ship, port=port, options=options)
        res = planner.plan(planner.request(start, *HARBOUR_WIND))
        q = res.trajectory.checks if res.trajectory is not None else {}
        row = {"harbour": name, "berth": port.berth().name, "status": res.status, "tf": res.tf}
        row |= {"solve_time": res.solve_time, "iterations": res.iterations}
        row |= {k: q.get(k) for k in ("path_ratio", "turning", "loop", "min_clearance")}
        rows.append(row)
        log(f"{name}: {res.status} tf={res.tf or float('nan'):.1f} s solve={res.solve_time:.2f} s")
        if out is not None and res.trajectory is not None:
            out.mkdir(parents=True, exist_ok=True)
            (out / f"{name}.json").write_text(json.dumps(to_plan_dict(res.trajectory)))
            plot_plan(res.trajectory, port, out / f"{name}.png", planner.dom)
    if out is not None:
        lines = ["| harbour | berth | status | tf [s] | solve [s] | path ratio | loop |"]
        lines.append("|---|---|---|---|---|---|---|")
        for r in rows:
            tf = "-" if r["tf"] is None else f"{r['tf']:.1f}"
            ratio = "-" if r["path_ratio"] is None else f"{r['path_ratio']:.3f}"
            lines.append(
                f"| {r['harbour']} | {r['berth']} | {r['status']} | {tf} | "
                f"{r['solve_time']:.2f} | {ratio} | {r['loop']} |"
            )
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.md").write_text("\n".join(lines) + "\n")
    return rows
