"""Compare two runs of the same study, plan by plan: ``cases`` output folders (caseN_*.json)
or ``feasibility`` output folders (report.json + cases/*.json).

    python tools/compare_runs.py OLD_DIR NEW_DIR

Prints, per plan, both statuses and the largest absolute difference over tf, t, states,
actuators and commands; for a feasibility study, the cases whose outcome, winning attempt
or strategy differ (their plans, with tf, are compared as above). Exit 0 when every plan
and outcome is the same within --tol (default 1e-9), else 1. Used to show that a
refactoring left the behaviour unchanged.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def plan_difference(a: dict, b: dict) -> float:
    """Largest |a - b| over tf, t and every state, actuator and command series."""
    d = max(abs(a["tf"] - b["tf"]), float(np.max(np.abs(np.subtract(a["t"], b["t"])))))
    for group in ("states", "actuators", "commands"):
        for name in a[group]:
            d = max(d, float(np.max(np.abs(np.subtract(a[group][name], b[group][name])))))
    return d


def same_outcome(a: dict, b: dict) -> bool:
    return a["status"] == b["status"] and a["solver"]["init"] == b["solver"]["init"]


def compare_plans(old: Path, new: Path, pattern: str, tol: float) -> bool:
    ok = True
    for fa in sorted(old.glob(pattern)):
        fb = new / fa.name
        if not fb.exists():
            print(f"{fa.name}: missing in {new}")
            ok = False
            continue
        a, b = json.loads(fa.read_text()), json.loads(fb.read_text())
        d = plan_difference(a, b)
        same = same_outcome(a, b) and d <= tol
        print(f"{fa.name}: {a['status']}/{b['status']} tf {a['tf']:.6f} max|diff| {d:.3g}")
        ok &= same
    return ok


def compare_reports(old: Path, new: Path) -> bool:
    ra = {c["id"]: c for c in json.loads((old / "report.json").read_text())["cases"]}
    rb = {c["id"]: c for c in json.loads((new / "report.json").read_text())["cases"]}
    keys = ("outcome", "attempt", "strategy")
    diff = [k for k in sorted(ra) if any(ra[k].get(f) != rb.get(k, {}).get(f) for f in keys)]
    print(f"feasibility: {len(ra)} cases, {len(diff)} with another outcome or attempt: {diff}")
    return not diff and set(ra) == set(rb)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("old", type=Path)
    p.add_argument("new", type=Path)
    p.add_argument("--tol", type=float, default=1e-9)
    args = p.parse_args(argv)
    if (args.old / "report.json").exists():
        ok = compare_reports(args.old, args.new)
        ok &= compare_plans(args.old / "cases", args.new / "cases", "*.json", args.tol)
    else:
        ok = compare_plans(args.old, args.new, "case*.json", args.tol)
    print("same" if ok else "DIFFERENT")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
