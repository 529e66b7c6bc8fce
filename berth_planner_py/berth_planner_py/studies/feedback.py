"""Closed-loop feedback study (docs/studies.md, "Feedback"): the ROS-free closed loop over
the paper's cases with a simulated ship unlike the planner's model, for each kind of
feedback: replanning every T seconds with the plans' commands applied open loop, the same
with the plan tracker between replans, and a single plan (no replanning) either way."""

from __future__ import annotations

import math
import time

import numpy as np

from ..closed_loop import run_closed_loop
from ..errors import InputError
from .cases import PAPER_CASES

#: A replan period this long means one plan only (the loop's horizon is shorter).
ONE_PLAN = math.inf


def feedback_modes(periods) -> list[dict]:
    """The modes compared: each replan period in ``periods`` [s] (inf: one plan, written
    None), open loop and tracked."""
    return [
        {"replan_period": p if math.isfinite(p) else None, "tracking": t}
        for p in periods
        for t in (False, True)
    ]


def run_feedback_study(
    ship: str = "A",
    cases=tuple(PAPER_CASES),
    hulls=(0.9, 1.1),
    periods=(10.0, 2.0, ONE_PLAN),
    max_time: float = 400.0,
    log=print,
) -> dict:
    """One closed-loop run per case, hull factor and mode; rows and a summary per mode
    (berthed count, median berthing time, smallest ship-domain clearance [m] and runs whose
    domain left the water, replans)."""
    if not periods or not all(p > 0 for p in periods):
        raise InputError("periods", f"expected replan periods > 0 s, got {list(periods)}")
    if not hulls or not all(math.isfinite(h) and h > 0 for h in hulls):
        raise InputError("hulls", f"expected hull factors > 0, got {list(hulls)}")
    rows = []
    t0 = time.perf_counter()
    for mode in feedback_modes(periods):
        for hull in hulls:
            for case in cases:
                period = mode["replan_period"]
                r = run_closed_loop(
                    ship,
                    case,
                    max_time if period is None else period,
                    max_time,
                    mismatch={"hull": hull} if hull != 1.0 else None,
                    log=lambda *_: None,
                    tracking=mode["tracking"],
                ).summary
                row = {
                    "case": case,
                    "hull": hull,
                    **mode,
                    "berthed": r["berthed"],
                    "sim_time": round(r["sim_time"], 2),
                    "replans": r["replans"],
                    "min_clearance": round(r["min_clearance"], 3),
                    "final_position_error": r["final_error"].get("position"),
                    "wall_time": round(r["wall_time"], 2),
                }
                rows.append(row)
                log(
                    f"period {period or 'one plan'} s tracked={mode['tracking']} "
                    f"hull {hull:g} case {case}: "
                    f"berthed={row['berthed']} t={row['sim_time']} s replans={row['replans']} "
                    f"clearance={row['min_clearance']} m"
                )
    summary = []
    for mode in feedback_modes(periods):
        mine = [r for r in rows if all(r[k] == v for k, v in mode.items())]
        times = [r["sim_time"] for r in mine if r["berthed"]]
        summary.append(
            {
                **mode,
                "runs": len(mine),
                "berthed": sum(r["berthed"] for r in mine),
                "median_berthing_time": float(np.median(times)) if times else None,
                "min_clearance": min(r["min_clearance"] for r in mine),
                "domain_left_water": sum(r["min_clearance"] <= 0.0 for r in mine),
                "median_replans": float(np.median([r["replans"] for r in mine])),
            }
        )
    return {
        "ship": ship,
        "cases": list(cases),
        "hulls": list(hulls),
        "periods": [p if math.isfinite(p) else None for p in periods],
        "max_time": max_time,
        "rows": rows,
        "summary": summary,
        "wall_time": round(time.perf_counter() - t0, 1),
    }
