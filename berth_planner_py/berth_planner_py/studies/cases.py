"""The paper's six harbour-entry and berth-approach cases (its table of initial conditions).

Each start is (x0, u, y0, v_m, psi, r) in the paper's order; wind gamma_T in degrees
(the direction it blows from, clockwise from x0) and U_T in m/s.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from ..planner import Planner
from ..problem import PlannerOptions, SpeedBand

# Mwange et al., Table "Summary of Initial Conditions for the Simulation Cases".
PAPER_CASES = {
    1: ((60.0, 0.74, 0.0, 0.0, 3.14, 0.0), 0.0, 1.0),
    2: ((55.2, 0.58, -6.0, 0.0, 2.36, 0.0), 45.0, 0.75),
    3: ((57.6, 0.58, 10.0, 0.0, 3.93, 0.0), 250.0, 0.5),
    4: ((52.8, 0.47, -10.0, 0.0, 1.57, 0.0), 45.0, 0.25),
    5: ((24.0, 0.34, 6.0, 0.0, 3.77, 0.0), 90.0, 0.5),
    6: ((28.8, 0.29, 0.0, 0.0, 3.14, 0.0), 315.0, 0.75),
}


def case_request(planner: Planner, case: int, stamp: float = 0.0):
    """The PlanRequest of a paper case for ``planner`` (wind converted to rad)."""
    (x, u, y, v, psi, r), wdir_deg, wspeed = PAPER_CASES[case]
    return planner.request([x, u, y, v, psi, r], wspeed, math.radians(wdir_deg), stamp)


def run_cases(
    ship: str,
    out: Path,
    options: PlannerOptions | None = None,
    cases=tuple(PAPER_CASES),
    plot: bool = True,
    log=print,
) -> list[dict]:
    """Plan every case with and without the speed band; write plans, plots and summaries."""
    from ..plan_message import to_plan_dict
    from ..plots import plot_plan
    from ..port_geojson import port_to_geojson

    out.mkdir(parents=True, exist_ok=True)
    base = options or PlannerOptions()
    rows = []
    for band_on in (True, False):
        opts = PlannerOptions(**{**base.__dict__, "speed_band": SpeedBand(enabled=band_on)})
        planner = Planner(ship, options=opts)
        if band_on:
            (out / "port.geojson").write_text(json.dumps(port_to_geojson(planner.port)))
        for c in cases:
            res = planner.plan(case_request(planner, c))
            tag = f"case{c}_{'band' if band_on else 'noband'}"
            ck = res.checks.to_dict() if res.checks else {}
            row = {
                "case": c,
                "ship": ship,
                "speed_band": band_on,
                "status": res.status,
                "tf": res.tf,
                "solve_time": round(res.solve_time, 3),
                "iterations": res.iterations,
                "min_clearance": ck.get("min_clearance"),
                "max_defect": ck.get("max_defect"),
                "reason": res.reason,
            }
            rows.append(row)
            log(
                f"{tag}: {res.status} tf={res.tf or float('nan'):.1f} s "
                f"solve={res.solve_time:.2f} s it={res.iterations}"
            )
            if res.trajectory is not None:
                (out / f"{tag}.json").write_text(json.dumps(to_plan_dict(res.trajectory)))
                if plot:
                    plot_plan(res.trajectory, planner.port, out / f"{tag}.png", planner.dom)
    cols = [
        "case",
        "ship",
        "speed_band",
        "status",
        "tf",
        "solve_time",
        "iterations",
        "min_clearance",
        "max_defect",
    ]
    with open(out / "summary.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    lines = [
        f"# Paper cases, ship {ship}",
        "",
        "| case | band | status | tf [s] | solve [s] | iterations | min clearance [m] "
        "| max defect [m] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:

        def f(v, fmt):
            return "-" if v is None else format(v, fmt)

        lines.append(
            f"| {r['case']} | {'on' if r['speed_band'] else 'off'} | {r['status']} "
            f"| {f(r['tf'], '.1f')} | {f(r['solve_time'], '.2f')} | "
            f"{r['iterations']} | {f(r['min_clearance'], '.3f')} | "
            f"{f(r['max_defect'], '.2e')} |"
        )
    bad = [r for r in rows if r["status"] not in ("optimal", "feasible")]
    if bad:
        lines += ["", "## Not solved", ""]
        lines += [
            f"- case {r['case']} band {'on' if r['speed_band'] else 'off'}: {r['reason']}"
            for r in bad
        ]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    return rows
