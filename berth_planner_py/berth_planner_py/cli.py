"""Command line ``berth-planner``: parses, calls a library function, writes files.

Exit codes: 0 ok; 1 planned but infeasible/failed (JSON still written); 2 bad input (one
clear line on stderr).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from .errors import InputError


def _wind(args) -> tuple[float, float]:
    if args.wind_dir_deg is not None and args.wind_dir is not None:
        raise InputError("wind_dir", "give --wind-dir (rad) or --wind-dir-deg, not both")
    d = math.radians(args.wind_dir_deg) if args.wind_dir_deg is not None else (
        args.wind_dir or 0.0)
    return (args.wind_speed, d)


def _add_wind(p: argparse.ArgumentParser) -> None:
    p.add_argument("--wind-speed", type=float, default=0.0, help="true wind speed [m/s]")
    p.add_argument("--wind-dir", type=float, default=None,
                   help="direction the wind blows FROM, clockwise from x0 [rad]")
    p.add_argument("--wind-dir-deg", type=float, default=None, help="same, in degrees")


def _write_json(path: str, doc: dict) -> None:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(doc, allow_nan=False))


def cmd_simulate(args) -> int:
    from . import simulation_io as sio
    from .ships import build_model

    model = build_model(args.ship)
    start = sio.parse_start(args.start)
    if (args.hold is None) == (args.commands is None):
        raise InputError("hold", "give exactly one of --hold or --commands")
    hold = sio.parse_hold(model, args.hold) if args.hold is not None else None
    wind = _wind(args)
    res = sio.run(model, start, args.duration, args.dt, hold, args.commands, wind)
    doc = sio.to_json(model, res, wind, args.dt)
    _write_json(args.out, doc)
    if args.plot:
        from .plots import plot_simulation

        plot_simulation(doc, args.plot)
    s = res.states[-1]
    print(f"simulated {args.duration:g} s: x={s[0]:.3f} u={s[1]:.4f} y={s[2]:.3f} "
          f"v={s[3]:.4f} psi={s[4]:.4f} r={s[5]:.5f} -> {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="berth-planner", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("simulate", help="integrate the ship model (RK4, fixed step)")
    p.add_argument("--ship", default="A", help="A, B or a ship YAML file")
    p.add_argument("--start", required=True, help="x,u,y,v,psi,r (m, m/s, m, m/s, rad, rad/s)")
    p.add_argument("--hold", help="actuator values name=value,... (rad, rps; name_deg=deg)")
    p.add_argument("--commands", help="JSON file: {t, commands{name: [...]}} or a Plan")
    p.add_argument("--duration", type=float, required=True, help="[s]")
    p.add_argument("--dt", type=float, default=0.05, help="integration step [s]")
    _add_wind(p)
    p.add_argument("--out", required=True)
    p.add_argument("--plot")
    p.set_defaults(func=cmd_simulate)
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        return int(args.func(args))
    except InputError as exc:
        print(f"berth-planner {args.cmd}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
