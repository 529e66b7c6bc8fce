"""Command line ``berth-planner``: parses, calls a library function, writes files.

Exit codes: 0 ok; 1 planned but infeasible/failed (JSON still written); 2 bad input (one
clear line on stderr).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
from pathlib import Path

from .errors import InputError


def _wind_given(args) -> bool:
    return any(v is not None for v in (args.wind_speed, args.wind_dir, args.wind_dir_deg))


def _wind(args) -> tuple[float, float]:
    """(speed [m/s], direction [rad]) from --wind-speed and --wind-dir or --wind-dir-deg
    (calm when none is given); a direction without a speed is an error, not calm."""
    if args.wind_dir_deg is not None and args.wind_dir is not None:
        raise InputError("wind_dir", "give --wind-dir (rad) or --wind-dir-deg, not both")
    if args.wind_speed is None:
        if _wind_given(args):
            raise InputError("wind_speed", "a wind direction was given without --wind-speed")
        return (0.0, 0.0)
    if not (math.isfinite(args.wind_speed) and args.wind_speed >= 0.0):
        raise InputError("wind_speed", "expected a finite speed >= 0 m/s")
    d = math.radians(args.wind_dir_deg) if args.wind_dir_deg is not None else (args.wind_dir or 0.0)
    if not math.isfinite(d):
        raise InputError("wind_dir", "expected a finite direction")
    return (args.wind_speed, d)


def _add_wind(p: argparse.ArgumentParser) -> None:
    p.add_argument("--wind-speed", type=float, default=None, help="true wind speed [m/s]")
    p.add_argument(
        "--wind-dir",
        type=float,
        default=None,
        help="direction the wind blows FROM, clockwise from x0 [rad]",
    )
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
    print(
        f"simulated {args.duration:g} s: x={s[0]:.3f} u={s[1]:.4f} y={s[2]:.3f} "
        f"v={s[3]:.4f} psi={s[4]:.4f} r={s[5]:.5f} -> {args.out}"
    )
    return 0


def _options(args):
    from .problem import PlannerOptions, SpeedBand

    kw = {}
    if getattr(args, "n_segments", None) is not None:
        kw["n_segments"] = args.n_segments
    if getattr(args, "max_solve_time", None) is not None:
        kw["max_solve_time"] = args.max_solve_time
    if getattr(args, "objective", None) is not None:
        kw["objective"] = args.objective
    if getattr(args, "saturation_profile", None) is not None:
        kw["saturation_profile"] = args.saturation_profile
    if getattr(args, "no_speed_limit", False):
        kw["speed_band"] = SpeedBand(enabled=False)
    if getattr(args, "no_collision", False):
        kw["collision_avoidance"] = False
    if getattr(args, "hessian", None) is not None:
        kw["hessian"] = args.hessian
    if getattr(args, "solver", None) is not None:
        kw["solver"] = args.solver
    for name in ("halfplanes", "sample_faces", "corridor_aspect", "horizon"):
        if getattr(args, name, None) is not None:
            kw[name] = getattr(args, name)
    return PlannerOptions(**kw).validated()


def _port_goal(args):
    """The port (``--port`` file or the pond) and the docking pose: ``--goal``, else the
    port's berth ``--berth`` (or its only berth)."""
    from .port import DockingPose, default_port
    from .port_geojson import load_port

    port = load_port(args.port) if getattr(args, "port", None) else default_port()
    if getattr(args, "goal", None):
        if getattr(args, "berth", None):
            raise InputError("berth", "give --berth or --goal, not both")
        parts = args.goal.split(",")
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            raise InputError("goal", f"expected x,y,psi numbers, got {args.goal!r}") from None
        if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
            raise InputError("goal", "expected three finite numbers x,y,psi (m, m, rad)")
        return port, DockingPose(*vals)
    return port, port.berth(getattr(args, "berth", None)).pose


def _read_warm_start(path: str, planner):
    """The warm start in a Plan file of this planner's ship and n_segments."""
    from berth_msgs_json import MessageError

    from .plan_message import from_plan_dict
    from .trajectory import WarmStart

    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise InputError("warm_start", f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        traj = from_plan_dict(json.loads(text))
    except (json.JSONDecodeError, MessageError) as exc:
        raise InputError("warm_start", f"{path} is not a Plan: {exc}") from None
    n = planner.options.n_segments
    if set(traj.actuator_names) != set(planner.limits.names) or traj.X.shape[1] != n + 1:
        raise InputError("warm_start", "not a Plan of this ship with the same n_segments")
    return WarmStart.from_trajectory(traj, planner.limits.names)


def cmd_plan(args) -> int:
    from . import simulation_io as sio
    from .plan_message import to_plan_dict
    from .planner import Planner
    from .studies.cases import PAPER_CASES, case_request

    port, goal = _port_goal(args)
    planner = Planner(args.ship, port=port, options=_options(args), goal=goal)
    if (args.case is None) == (args.start is None):
        raise InputError("start", "give exactly one of --case or --start")
    if args.case is not None:
        if args.case not in PAPER_CASES:
            raise InputError("case", f"expected 1..{len(PAPER_CASES)}")
        req = case_request(planner, args.case)
        if _wind_given(args):  # the case's own wind unless one is given
            w = _wind(args)
            req = planner.request(req.start, w[0], w[1])
    else:
        w = _wind(args)
        req = planner.request(sio.parse_start(args.start), w[0], w[1])
    warm = None
    if args.warm_start and args.cold_guess is not None:
        raise InputError("cold_guess", "a --warm-start replaces the cold guess: give one of them")
    if args.warm_start:
        warm = _read_warm_start(args.warm_start, planner)
        req = planner.request(req.start, req.wind_speed, req.wind_direction, stamp=warm.stamp)
    if args.current is not None:
        req = dataclasses.replace(req, current=_current_vector(args.current))
    res = planner.plan(req, warm_start=warm, cold_guess=args.cold_guess or "route")
    if res.status == "rejected":
        raise InputError("request", res.reason)
    _write_json(args.out, to_plan_dict(res.trajectory))
    if args.plot:
        from .plots import plot_plan

        plot_plan(res.trajectory, planner.port, args.plot, planner.dom)
    print(
        f"{res.status}: tf={res.tf:.1f} s, solve {res.solve_time:.2f} s, "
        f"{res.iterations} iterations, init {res.trajectory.solver.init} -> {args.out}"
    )
    if not res.ok:
        print(f"reason: {res.reason}", file=sys.stderr)
    return 0 if res.ok else 1


def cmd_cases(args) -> int:
    from .studies.cases import run_cases

    rows = run_cases(args.ship, Path(args.out), _options(args), plot=not args.no_plots)
    ok = sum(r["status"] in ("optimal", "feasible") for r in rows)
    print(f"{ok}/{len(rows)} solved and verified -> {args.out}/summary.md")
    return 0 if ok == len(rows) else 1


def cmd_harbours(args) -> int:
    from .studies.harbour_cases import run_harbour_cases

    rows = run_harbour_cases(Path(args.out), args.ship, _options(args))
    ok = sum(r["status"] in ("optimal", "feasible") for r in rows)
    print(f"{ok}/{len(rows)} solved and verified -> {args.out}/summary.md")
    return 0 if ok == len(rows) else 1


def cmd_demo(args) -> int:
    from .studies.cases import PAPER_CASES
    from .studies.harbour_cases import harbour_scenario

    if args.case not in PAPER_CASES:
        raise InputError("case", f"expected 1..{len(PAPER_CASES)}")
    if args.port is not None:
        harbour_scenario(args.port)  # a built-in harbour with a scenario, or InputError
    where = f"paper case {args.case}" if args.port is None else f"harbour {args.port}"
    try:
        noise = [float(v) for v in args.noise.split(",")]
    except ValueError:
        raise InputError(
            "noise", f"expected 4 comma-separated numbers, got {args.noise!r}"
        ) from None
    if args.no_ros and args.kill_planner_after is not None:
        raise InputError("kill_planner_after", "a planner process to kill exists only over ROS")
    for flag in ("kill_ship_after", "odom_gap"):
        if args.no_ros and getattr(args, flag) is not None:
            raise InputError(flag, "a ROS demo option (the loop without ROS has no processes)")
    if args.no_ros and args.hold_after:
        raise InputError("hold_after", "holding after berthing is a ROS demo option")
    start, wind, params, noise, study = _demo_disturbances(args, noise)
    if study is not None:  # the study's start, wind and disturbances, the demo's replans
        where = f"closed-loop study case {args.study_case}"
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if not args.no_ros:
        try:
            from berth_planner_ros.demo import run_demo
        except ImportError as exc:
            raise InputError(
                "ros",
                f"the ROS demo needs rclpy and berth_planner_ros ({exc}); "
                "use --no-ros for the in-process loop",
            ) from None
        print(
            f"closed-loop berthing demo over ROS 2: ship {args.ship}, {where}, mock ship "
            f"and planner as separate processes, replanning every {args.replan_period:g} s"
        )
        try:
            s = run_demo(
                out,
                args.case,
                args.ship,
                args.replan_period,
                args.max_time,
                args.time_scale,
                args.model_mismatch,
                noise=noise,
                harbour=args.port,
                kill_planner_after=args.kill_planner_after,
                planner_down=args.planner_down,
                kill_ship_after=args.kill_ship_after,
                ship_down=args.ship_down,
                hold_after=args.hold_after,
                tracking=not args.no_tracking,
                odom_gap=_pair("odom_gap", args.odom_gap) if args.odom_gap else None,
                start=start,
                wind=wind,
                disturbances=params,
            )
        except RuntimeError as exc:  # a node process died: its log is named in the message
            print(f"berth-planner demo: {exc}", file=sys.stderr)
            return 1
        return 0 if s["berthed"] else 1
    from .closed_loop import run_closed_loop, trajectory_doc
    from .plan_message import to_plan_dict
    from .plots import plot_closed_loop

    print(
        f"closed-loop berthing demo: ship {args.ship}, {where}, replanning "
        f"every {args.replan_period:g} s (simulated ship, no ROS)"
    )
    mismatch = {"hull": args.model_mismatch} if args.model_mismatch != 1.0 else None
    if study is not None:  # exactly the study's case
        from .studies.closed_loop_study import disturbances_of

        dist = disturbances_of(*study)
    else:
        from .closed_loop import TRACK_PERIOD
        from .disturbances import from_parameters
        from .ships.model import build_model
        from .studies.harbour_cases import scenario

        model = build_model(args.ship)
        period = TRACK_PERIOD * math.sqrt(model.params.froude_ratio)
        mean_wind = wind or scenario(args.case, args.port)[2]  # the gusts' mean wind
        dist = from_parameters(model, mean_wind, period, noise=noise, **params)
    res = run_closed_loop(
        args.ship,
        args.case,
        args.replan_period,
        args.max_time,
        mismatch=mismatch,
        harbour=args.port,
        tracking=not args.no_tracking,
        disturbances=dist,
        start=start,
        wind=wind,
    )
    _write_json(str(out / "summary.json"), res.summary)
    _write_json(str(out / "trajectory.json"), trajectory_doc(res, args.ship))
    if res.plans:
        _write_json(str(out / "last_plan.json"), to_plan_dict(res.plans[-1]))
    plot_closed_loop(res, res.port, out / "trajectory.png", res.dom)
    s = res.summary
    print(
        f"berthed={s['berthed']} final error {s['final_error']} after {s['sim_time']:.0f} s "
        f"simulated, {s['replans']} replans (median solve {s['solve_time']['median']:.2f} s), "
        f"wall {s['wall_time']:.0f} s -> {out}/summary.json"
    )
    return 0 if s["berthed"] else 1


def cmd_deadlines(args) -> int:
    from .studies.deadlines import run_deadlines

    try:
        budgets = tuple(float(v) for v in args.budgets.split(",") if v)
    except ValueError:
        raise InputError("budgets", f"expected seconds like 0.1,2, got {args.budgets!r}") from None
    if not budgets or not all(math.isfinite(b) and b > 0 for b in budgets):
        raise InputError("budgets", "expected positive, finite seconds")
    doc = run_deadlines(args.ship, budgets)
    _write_json(args.out, doc)
    print(f"{'':5} {'budget':>7} {'median':>8} {'max':>8} {'overshoot':>10} {'<=10 %':>7}")
    for kind in ("cold", "warm"):
        for r in doc[kind]:
            print(
                f"{kind:5} {r['budget']:7.2f} {r['wall_median']:8.3f} {r['wall_max']:8.3f} "
                f"{r['overshoot_max']:10.3f} {r['within_10_percent']:7.2f}"
            )
    print(f"-> {args.out}")
    return 0


def _demo_disturbances(args, noise: list[float]):
    """(start, wind, mock-ship disturbance parameters, odometry noise, (case, config) of
    a closed-loop study case or None) of the demo's disturbance options: ``--study-case
    SEED:INDEX`` (that case's start, wind and disturbances) or ``--gusts``,
    ``--current``, ``--model-errors``, ``--odom-latency`` about the paper case's wind."""
    from .ships.model import ERROR_GROUPS

    own = [f for f in ("gusts", "current", "model_errors", "odom_latency") if getattr(args, f)]
    if args.study_case:
        from .studies.closed_loop_study import (
            ClosedLoopConfig,
            case_disturbances,
            mock_ship_parameters,
            odometry_noise,
        )

        if own or args.port is not None:
            raise InputError(
                "study_case",
                f"brings its own start and disturbances (drop --{own[0] if own else 'port'})",
            )
        try:
            seed, index = (int(v) for v in args.study_case.split(":"))
        except ValueError:
            raise InputError(
                "study_case", f"expected SEED:INDEX like 2026:3, got {args.study_case!r}"
            ) from None
        if index < 0:
            raise InputError("study_case", f"expected a case index >= 0, got {index}")
        cfg = ClosedLoopConfig(ship=args.ship)
        case = case_disturbances(index, seed, cfg)
        wind = (case["wind_speed"], math.radians(case["wind_direction_deg"]))
        params = mock_ship_parameters(case, cfg)
        return case["start"], wind, params, odometry_noise(case, cfg), (case, cfg)
    params: dict = {}
    if args.gusts:
        params["gust_intensity"] = _number("gusts", args.gusts, 0.0, 1.0)
    if args.current:
        speed, direction_deg = _pair("current", args.current)
        if not (math.isfinite(speed) and 0.0 <= speed <= 2.0):
            raise InputError("current", f"expected a speed 0-2 m/s, got {speed}")
        params["current"] = [speed, math.radians(direction_deg)]
    if args.model_errors:
        factors = dict.fromkeys(ERROR_GROUPS, 1.0)
        for item in args.model_errors.split(","):
            group, _, value = item.partition("=")
            if group not in factors:
                raise InputError(
                    "model_errors", f"{group!r}: expected groups of {', '.join(ERROR_GROUPS)}"
                )
            factors[group] = _number(f"model_errors.{group}", value, 0.1, 10.0)
        params["model_errors"] = list(factors.values())
    if args.odom_latency:
        params["odom_latency"] = _number("odom_latency", args.odom_latency, 0.0, 10.0)
    if args.noise_seed:
        params["noise_seed"] = int(args.noise_seed)
    return None, None, params, noise, None


def _number(field: str, text, lo: float, hi: float) -> float:
    """A number in [lo, hi], or InputError naming ``field``."""
    try:
        v = float(text)
    except ValueError:
        raise InputError(field, f"expected a number, got {text!r}") from None
    if not (math.isfinite(v) and lo <= v <= hi):
        raise InputError(field, f"expected {lo:g}..{hi:g}, got {v:g}")
    return v


def _current_vector(text: str) -> tuple[float, float]:
    """(c_x, c_y) [m/s, MMG earth] of ``--current SPEED,DIR_DEG`` (the direction it sets
    toward, clockwise from x0), or InputError naming ``current``."""
    speed, direction_deg = _pair("current", text)
    if not (math.isfinite(speed) and speed >= 0.0 and math.isfinite(direction_deg)):
        raise InputError("current", f"expected a speed >= 0 m/s and a finite angle, got {text!r}")
    d = math.radians(direction_deg)
    return speed * math.cos(d), speed * math.sin(d)


def _pair(field: str, text: str) -> tuple[float, float]:
    """Two comma-separated numbers, or InputError naming ``field``."""
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(field, f"expected two numbers like 30,5, got {text!r}") from None
    return a, b


def cmd_feedback(args) -> int:
    from .studies.cases import PAPER_CASES
    from .studies.feedback import ONE_PLAN, run_feedback_study

    def numbers(field: str, text: str) -> tuple[float, ...]:
        try:
            return tuple(ONE_PLAN if v == "once" else float(v) for v in text.split(",") if v)
        except ValueError:
            raise InputError(field, f"expected numbers like 10,2,once, got {text!r}") from None

    cases = tuple(int(v) for v in numbers("cases", args.cases))
    if not cases or not all(c in PAPER_CASES for c in cases):
        raise InputError("cases", f"expected paper cases 1..{len(PAPER_CASES)}, got {args.cases!r}")
    doc = run_feedback_study(
        args.ship, cases, numbers("hulls", args.hulls), numbers("periods", args.periods)
    )
    _write_json(args.out, doc)
    for s in doc["summary"]:
        period = s["replan_period"] or "one plan"
        print(
            f"replan {period!s:>8} tracked={s['tracking']!s:5} berthed {s['berthed']}/"
            f"{s['runs']} median t {s['median_berthing_time']} s, min clearance "
            f"{s['min_clearance']} m, domain off the water in {s['domain_left_water']}"
        )
    print(f"-> {args.out}")
    return 0


def cmd_soak(args) -> int:
    try:
        from berth_planner_ros.soak import run_soak
    except ImportError as exc:
        raise InputError("ros", f"the soak needs rclpy and berth_planner_ros ({exc})") from None
    print(
        f"soak: {args.replans} consecutive replans through the planner node, ship "
        f"{args.ship}, paper case {args.case}, mock ship at time scale {args.time_scale:g}"
    )
    doc = run_soak(Path(args.out), args.replans, args.every, args.time_scale, args.case, args.ship)
    s = doc["summary"]
    print(
        f"after {s['warmup_replans']} replans of warm-up: RSS {s['rss_growth_percent']:+.1f} % "
        f"({s['rss_growth_kib_per_replan']:+.1f} KiB/replan), fds {s['fd_growth']:+d}, "
        f"threads {s['thread_growth']:+d}, solve-time slope "
        f"{s['solve_slope_ms_per_100']} ms/100 replans; {s['statuses']} -> {args.out}/soak.json"
    )
    return 0


def cmd_keygen(args) -> int:
    from .signing import load_signer, write_key_pair

    private, public = write_key_pair(args.out)
    print(f"key {load_signer(private).key_id}: {private} (private, 0600), {public}")
    print("planner: -p signing_key:=PRIVATE   follower: -p trusted_keys:=PUBLIC")
    return 0


def cmd_bench(args) -> int:
    from .problem import PlannerOptions, settings_options
    from .studies.bench import run_bench

    try:
        scaling = tuple(int(v) for v in args.scaling.split(",") if v)
    except ValueError:
        raise InputError("scaling", f"expected integers like 25,50, got {args.scaling!r}") from None
    try:
        cases = tuple(int(v) for v in args.cases.split(",") if v)
        bcases = tuple(int(v) for v in args.baseline_cases.split(",") if v)
    except ValueError:
        raise InputError("cases", "expected case numbers like 1,6") from None
    if not set(cases) | set(bcases) <= set(range(1, 7)) or not set(bcases) <= set(cases):
        raise InputError("baseline_cases", "expected paper cases 1-6, a subset of --cases")
    names = tuple(v.strip() for v in args.settings.split(",") if v.strip())
    for name in names:
        settings_options(name)  # an unknown name: exit 2 naming --settings
    if not names:
        raise InputError("settings", "expected names like baseline,default")
    for field, count in (("study", args.study), ("warm_draws", args.warm_draws)):
        if count < 0:
            raise InputError(field, "expected a count >= 0")
    doc = run_bench(
        args.ship,
        cases=cases,
        scaling=scaling,
        settings=names,
        warm_draws=args.warm_draws,
        study_n=args.study,
        study_seed=args.study_seed,
        baseline_cases=bcases,
        baseline_cap=args.baseline_cap,
        hessian=args.hessian or PlannerOptions.hessian,
        exact_reference=not args.no_exact_reference,
    )
    _write_json(args.out, doc)
    head = f"{'':17} {'n':>3} {'success':>8} {'median':>8} {'p95':>8} {'max':>8} {'it':>5}"
    print(head + f" {'ms/it':>6} {'verify':>7}")
    for name, per in doc["per_settings"].items():
        for kind in ("cold", "warm"):
            s = per["summary"][kind]
            it = s["iterations"].get("median", float("nan"))
            per_it = 1e3 * s["time_per_iteration"].get("median", float("nan"))
            ver = 1e3 * s["verification_time"].get("median", float("nan"))
            print(
                f"{name + ' ' + kind:17} {s['n']:3d} {s['success']:8.2f} {s['median']:8.3f} "
                f"{s['p95']:8.3f} {s['max']:8.3f} {it:5.0f} {per_it:6.1f} {ver:5.1f}ms"
            )
        if "cold_tf_vs_first_max_abs_percent" in per["summary"]:
            d = per["summary"]["cold_tf_vs_first_max_abs_percent"]
            print(f"{'':17} cold tf within {d:.2f} % of {names[0]}'s")
        if "study" in per:
            st = per["study"]
            f = st["first_attempt"]
            print(
                f"{'':17} study: {st['feasible_share_after_attempt'][0]:.1f} % first "
                f"attempt; first-attempt median {f['median']:.2f} s, p95 {f['p95']:.2f} s, "
                f"max {f['max']:.2f} s"
            )
    rows = []
    if "cold_exact_hessian" in doc["planner"]:
        rows.append(("exact-H", doc["planner"]["cold_exact_hessian"]))
    rows += [(k, v) for k, v in doc["baselines"].items()]
    for name, s in rows:
        print(
            f"{name:17} {s['n']:3d} {s['success']:8.2f} {s['median']:8.2f} {s['p95']:8.2f} "
            f"{s['max']:8.2f}"
        )
    for r in doc["scaling"]:
        print(
            f"N={r['n_segments']:<4d} {r['status']:9} {r['median']:8.2f} s "
            f"{r['iterations']:5d} it {1e3 * r['time_per_iteration']:7.1f} ms/it"
        )
    print(f"-> {args.out}")
    return 0


def _add_planner_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ship", default="A", help="A, B or a ship YAML file")
    p.add_argument("--n-segments", type=int, help="multiple-shooting segments N")
    p.add_argument("--max-solve-time", type=float, help="[s]")
    p.add_argument("--objective", choices=["min_time", "paper"])
    p.add_argument(
        "--saturation-profile",
        help="actuator envelope: 'paper' (the paper's artificial saturation, the default), "
        "'full' (the hardware ranges) or another profile of the ship file",
    )
    p.add_argument(
        "--horizon", type=float, help="longest plan [s] (default: 2.5 s x N x 4, stretched)"
    )
    p.add_argument("--halfplanes", type=int, help="faces per convex free region (6-32)")
    p.add_argument(
        "--sample-faces",
        type=int,
        help="collision rows per sample: the faces of its region nearest the guess (1-32)",
    )
    p.add_argument(
        "--corridor-aspect",
        type=float,
        help="grow the free regions with ellipses this much longer along the "
        "route (1 = circles, the default)",
    )
    from .problem import SOLVERS

    p.add_argument("--solver", choices=SOLVERS, help="NLP solver backend: ipopt (default) or slsqp")
    _add_hessian(p)


def _add_hessian(p: argparse.ArgumentParser) -> None:
    from .problem import HESSIANS

    p.add_argument(
        "--hessian",
        choices=HESSIANS,
        help="IPOPT's Hessian: L-BFGS (default) or exact second derivatives",
    )


def cmd_feasibility(args) -> int:
    from .ships.params import load_ship
    from .studies.feasibility import StudyConfig, study_port
    from .studies.starts import POND_HARD_STARTS
    from .studies.study_runner import run_study

    if args.n < 1:
        raise InputError("n", "expected at least one case")
    cfg = StudyConfig(
        ship=args.ship,
        port=args.port,
        berth=args.berth,
        n_segments=args.n_segments,  # checks the names
        max_solve_time=args.max_solve_time,
        retries=args.retries,  # checked against the strategies
        strategies=args.strategies,  # None: the default for its kind of starts
        starts=args.starts,
        saturation_profile=args.saturation_profile,
        horizon=args.horizon,
        settings=args.settings,
    )
    cfg.options()  # a bad horizon, and below a bad profile: exit 2 before any worker starts
    load_ship(cfg.ship, cfg.saturation_profile)
    if args.starts == "hard_fixed" and args.n > len(POND_HARD_STARTS):
        raise InputError("n", f"there are {len(POND_HARD_STARTS)} fixed hard starts")
    if args.workers < 1:
        raise InputError("workers", "expected at least one worker")
    if args.scheduler is not None and not args.scheduler.startswith(
        ("tcp://", "tls://", "inproc://")
    ):
        raise InputError("scheduler", "expected a Dask address such as tcp://HOST:8786")
    if args.berth is not None and args.port is None:
        raise InputError("berth", "names a berth of --port; give --port too")
    if args.port is not None:
        study_port(cfg)  # a bad port or berth: exit 2 before any worker starts
    out = Path(args.out)
    rep = run_study(args.n, cfg.retries, args.seed, args.workers, args.scheduler, cfg, out)
    shares = ", ".join(f"{s:.1f} %" for s in rep["feasible_share_after_attempt"])
    paper = (
        " (paper: 50, 62.5, 71, 75 %)" if args.port is None and args.starts == "approach" else ""
    )
    print(
        f"feasible after each attempt: {shares}{paper}; "
        f"wall {rep['timing']['wall']:.0f} s -> {out / 'report.md'}"
    )
    return 0


def cmd_closed_loop_study(args) -> int:
    from .studies.closed_loop_study import FEEDBACK, ClosedLoopConfig, run_closed_loop_study

    if args.n < 1:
        raise InputError("n", "expected at least one case")
    if args.workers < 1:
        raise InputError("workers", "expected at least one worker")
    if args.scheduler is not None and not args.scheduler.startswith(
        ("tcp://", "tls://", "inproc://")
    ):
        raise InputError("scheduler", "expected a Dask address such as tcp://HOST:8786")
    feedback = tuple(f.strip() for f in args.feedback.split(",") if f.strip())
    if not feedback or len(set(feedback)) < len(feedback):
        raise InputError("feedback", f"expected distinct names from {list(FEEDBACK)}")
    cfg = ClosedLoopConfig(
        ship=args.ship,
        feedback=feedback[0],
        max_wind=args.max_wind,
        gust_intensity=args.gust_intensity,
        max_current=args.max_current,
        model_error=args.model_error,
        latency=args.latency,
        fault=args.fault,
        n_segments=args.n_segments,
        sample_faces=args.sample_faces,
        plan_current=not args.no_current_estimate,
        observer=not args.no_observer,
        replan_iterations=args.replan_iterations,
        recomputations=args.recomputations,  # comma-separated: checked by the config
    )
    for f in feedback[1:]:
        ClosedLoopConfig(feedback=f)  # checks the name
    out = Path(args.out)
    rep = run_closed_loop_study(
        args.n, args.seed, feedback, args.workers, args.scheduler, cfg, out, not args.no_progress
    )
    for row in rep["feedback_comparison"]:
        print(
            f"{row['feedback']}: berthed {row['berthed']}/{row['n']}, hull contacts "
            f"{row['hull_contacts']}, time to berth / first tf median "
            f"{row['time_to_berth_over_first_tf'].get('median', float('nan')):.2f}"
        )
    print(f"wall {rep['timing']['wall']:.0f} s -> {out / 'report.md'}")
    return 0


def cmd_validate(args) -> int:
    from .studies.validate import run_validation

    if not args.time_cap > 0:
        raise InputError("time_cap", "expected a positive number of seconds")
    if not (math.isfinite(args.wind_speed) and args.wind_speed >= 0.0):
        raise InputError("wind_speed", "expected a finite speed >= 0 m/s")
    if not math.isfinite(args.wind_dir_deg):
        raise InputError("wind_dir_deg", "expected a finite angle in degrees")
    rep = run_validation(
        args.ship,
        Path(args.out),
        args.time_cap,
        args.seed,
        n_segments=args.n_segments,
        wind=(args.wind_speed, math.radians(args.wind_dir_deg)),
    )
    print(
        f"CMA-ES cost {rep['cmaes']['cost']:.1f} in {rep['cmaes']['time']:.0f} s; planner "
        f"(linear guess) {rep['planner_linear']['cost']:.1f} in "
        f"{rep['planner_linear']['time']:.1f} s; from CMA-ES "
        f"{rep['planner_from_cmaes']['cost']:.1f}; speed-up "
        + (f"{rep['speedup']:.0f}x" if rep["speedup"] else "none (no verified plan of ours)")
        + f" -> {args.out}/report.json"
    )
    return 0


def _width(text: str) -> tuple[str, float]:
    name, _, value = text.partition("=")
    try:
        return name.strip(), float(value)
    except ValueError:
        raise InputError("width", f"expected NAME=VALUE, got {text!r}") from None


def cmd_fidelity(args) -> int:
    from .fidelity.report import fidelity_report, markdown
    from .ships import build_model

    n = args.points
    if not (16 <= n <= 2**20 and n & (n - 1) == 0):
        raise InputError("points", "expected a power of two in [16, 1048576] (a Sobol sequence)")
    model = build_model(args.ship)
    if model.params.froude_ratio != 1.0:
        raise InputError("ship", "the published model is written at the ships' own scale")
    widths = dict(_width(w) for w in args.width or [])
    rep = fidelity_report(model, n, args.seed, runs=not args.no_runs, widths=widths)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tag = "".join(f"_{k}{v:g}" for k, v in widths.items())
    stem = f"fidelity_ship{model.name}{tag}"
    (out / f"{stem}.json").write_text(json.dumps(rep, indent=1) + "\n")
    text = markdown(rep)
    (out / f"{stem}.md").write_text(text)
    print(text, end="")
    print(f"-> {out / stem}.md, {out / stem}.json")
    return 0 if rep["meets_target"] else 1


def build_parser() -> argparse.ArgumentParser:
    from .problem import PlannerOptions
    from .recovery import APPROACH_RECOMPUTATIONS, HARD_RECOMPUTATIONS, RECOMPUTATIONS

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

    p = sub.add_parser("plan", help="plan one berthing trajectory")
    _add_planner_options(p)
    p.add_argument("--case", type=int, help="one of the paper's six cases")
    p.add_argument("--start", help="x,u,y,v,psi,r (m, m/s, m, m/s, rad, rad/s)")
    _add_wind(p)
    p.add_argument(
        "--current",
        help="SPEED,DIR_DEG: a uniform current [m/s] setting toward DIR_DEG, clockwise from x0 "
        "(default: still water)",
    )
    p.add_argument("--goal", help="docking pose x,y,psi (m, m, rad); default: the port's berth")
    p.add_argument(
        "--port",
        help="port GeoJSON file (docs/port_format.md) or a built-in port: inukai (the "
        "default pond), slip, inner_basin, island, corner (docs/harbours.md)",
    )
    p.add_argument("--berth", help="name of the port's berth (default: its only one)")
    p.add_argument("--no-speed-limit", action="store_true", help="no speed-reduction band")
    p.add_argument("--no-collision", action="store_true", help="no collision avoidance")
    p.add_argument("--warm-start", help="previous Plan JSON to start from")
    p.add_argument(
        "--cold-guess",
        choices=["route", "astern"],
        help="the guess without --warm-start: route (default, the linear guess) or astern "
        "(stern first out of a slip, then ahead; docs/nlp.md, 'Initial guess and route')",
    )
    p.add_argument("--out", required=True)
    p.add_argument("--plot")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("harbours", help="a fixed scenario in each built-in harbour")
    _add_planner_options(p)
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_harbours)

    p = sub.add_parser("cases", help="the paper's six cases, with and without speed band")
    _add_planner_options(p)
    p.add_argument("--out", required=True)
    p.add_argument("--no-plots", action="store_true")
    p.set_defaults(func=cmd_cases)

    p = sub.add_parser("demo", help="closed-loop berthing demo (receding horizon)")
    p.add_argument("--ship", default="A")
    p.add_argument("--case", type=int, default=6, help="paper case (default 6)")
    p.add_argument(
        "--port",
        help="a built-in harbour (slip, inner_basin, island, corner): its scenario "
        "(docs/harbours.md) instead of a paper case",
    )
    p.add_argument("--replan-period", type=float, default=10.0, help="[s] of simulated time")
    p.add_argument("--max-time", type=float, default=600.0, help="[s] of simulated time")
    p.add_argument(
        "--time-scale",
        type=float,
        default=1.0,
        help="simulated seconds per wall second of the mock ship (ROS demo)",
    )
    p.add_argument(
        "--model-mismatch",
        type=float,
        default=1.0,
        help="factor on the simulated ship's hull coefficients",
    )
    p.add_argument(
        "--noise",
        default="0,0,0,0",
        help="odometry noise 1-sigma 'position,heading,speed,yaw_rate' [m, rad, m/s, rad/s]",
    )
    p.add_argument(
        "--kill-planner-after",
        type=int,
        help="fault injection (ROS demo): SIGKILL the planner process after this many plans, "
        "start it again --planner-down s later (docs/ros_interface.md, 'Faults')",
    )
    p.add_argument(
        "--planner-down", type=float, default=8.0, help="[s] wall time the killed planner is down"
    )
    p.add_argument(
        "--kill-ship-after",
        type=int,
        help="fault injection (ROS demo): SIGKILL the mock ship after this many plans, "
        "start it again --ship-down s later (a new simulation from the start)",
    )
    p.add_argument("--ship-down", type=float, default=3.0, help="[s] wall time the ship is down")
    p.add_argument(
        "--hold-after",
        type=float,
        default=0.0,
        help="[s] of simulated time the ROS demo goes on after berthing, replanning "
        "(station keeping at the berth; summary.json 'hold')",
    )
    p.add_argument(
        "--no-ros", action="store_true", help="run the loop in this process instead of over ROS 2"
    )
    p.add_argument(
        "--odom-gap",
        help="fault injection (ROS demo): 'START,DURATION' s of simulated time after the "
        "first plan without odometry, wind and actuator reports",
    )
    p.add_argument(
        "--gusts",
        help="turbulence intensity of Davenport gusts about the case's mean wind, e.g. 0.2 "
        "(docs/disturbances.md)",
    )
    p.add_argument(
        "--current",
        help="'SPEED,DIR_DEG': a uniform, slowly varying current [m/s] setting toward DIR_DEG "
        "(clockwise from x0)",
    )
    p.add_argument(
        "--model-errors",
        help="force factors of the simulated ship per group, e.g. 'hull=1.1,rudder=0.9' "
        "(hull, added_mass, propeller, rudder, bow_thruster, wind)",
    )
    p.add_argument("--odom-latency", help="[s] odometry latency of the simulated ship")
    p.add_argument("--noise-seed", type=int, help="seed of the gusts, current and noise")
    p.add_argument(
        "--study-case",
        help="'SEED:INDEX': the start, wind and disturbances of that closed-loop study case",
    )
    p.add_argument(
        "--no-tracking",
        action="store_true",
        help="the ship applies its plans' commands open loop (no plan tracker: docs/tracking.md)",
    )
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("feasibility", help="stochastic feasibility study (paper Alg. 1-3)")
    p.add_argument("--ship", default="A")
    p.add_argument(
        "--port",
        help="built-in harbour or port file (default: the pond with the paper's random "
        "starts; any port given: route-based random starts, docs/studies.md)",
    )
    p.add_argument("--berth", help="berth of --port (default: its only berth)")
    p.add_argument("--n", type=int, default=200, help="number of random cases")
    p.add_argument(
        "--retries",
        type=int,
        help="recomputations after the first attempt, at most as many as strategies "
        "(default: 3 as in the paper; for --starts hard or hard_fixed: all four)",
    )
    p.add_argument(
        "--strategies",
        help="recomputation strategies in order, comma-separated, from "
        f"{', '.join(RECOMPUTATIONS)} (default: {','.join(APPROACH_RECOMPUTATIONS)}; for "
        f"--starts hard or hard_fixed: {','.join(HARD_RECOMPUTATIONS)})",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="local worker processes"
    )
    p.add_argument("--scheduler", help="Dask scheduler address (tcp://HOST:PORT)")
    p.add_argument("--n-segments", type=int, default=30)
    p.add_argument("--max-solve-time", type=float, default=60.0, help="[s] per attempt")
    p.add_argument(
        "--starts",
        choices=["approach", "hard", "hard_fixed"],
        default="approach",
        help="approach (default); hard: random starts at rest or slow next to a quay, the "
        "bow away from the berth; hard_fixed: the pond's eight such starts "
        "(docs/studies.md, 'Hard starts')",
    )
    p.add_argument(
        "--saturation-profile", help="actuator envelope: paper (default), full, or another"
    )
    p.add_argument("--horizon", type=float, help="longest plan [s] (default: the planner's)")
    p.add_argument(
        "--settings",
        default="default",
        help="solver settings: default, or baseline (before the speed work; docs/studies.md)",
    )
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_feasibility)

    p = sub.add_parser(
        "closed-loop-study",
        help="random starts run closed loop under gusts, current, model error, sensing, faults",
    )
    p.add_argument("--ship", default="A")
    p.add_argument("--n", type=int, default=200, help="number of random starts")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--feedback",
        default="tracked",
        help="comma-separated kinds of feedback, run on the same seeds: tracked (tracker, "
        "replan every 10 s), replan (open loop, every 10 s), fast_replan (open loop, 2 s); "
        "the first is the report's",
    )
    p.add_argument("--max-wind", type=float, default=1.0, help="[m/s] mean wind up to")
    p.add_argument("--gust-intensity", type=float, default=0.2, help="turbulence intensity")
    p.add_argument("--max-current", type=float, default=0.05, help="[m/s] current up to")
    p.add_argument("--model-error", type=float, default=0.1, help="per-group errors up to")
    p.add_argument("--latency", type=float, default=0.2, help="[s] odometry latency")
    p.add_argument(
        "--no-current-estimate",
        action="store_true",
        help="plan in still water whatever the current (the current meter unused)",
    )
    p.add_argument(
        "--no-observer",
        action="store_true",
        help="the tracker commands from the raw odometry, not the model-filtered estimate",
    )
    p.add_argument(
        "--fault",
        choices=("thruster_stops", "rudder_sticks", "propeller_reduced"),
        help="an actuator fault setting in halfway along the first plan",
    )
    p.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="local worker processes"
    )
    p.add_argument("--scheduler", help="Dask scheduler address (tcp://HOST:PORT)")
    p.add_argument("--n-segments", type=int, default=30, help="the planner's N (ship B: 40)")
    p.add_argument(
        "--sample-faces",
        type=int,
        default=PlannerOptions.sample_faces,
        help="the planner's collision rows per sample (PlannerOptions.sample_faces)",
    )
    p.add_argument(
        "--recomputations",
        default=",".join(APPROACH_RECOMPUTATIONS),
        help="tried in order while a run's first plan fails, comma-separated, from "
        f"{', '.join(RECOMPUTATIONS)} ('' for none; default %(default)s)",
    )
    p.add_argument(
        "--replan-iterations",
        type=int,
        default=60,
        help="iterations of each replan solve after the first plan (reproducible runs)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_closed_loop_study)

    p = sub.add_parser("validate", help="CMA-ES against the planner (paper's validation)")
    p.add_argument("--ship", default="A")
    p.add_argument("--time-cap", type=float, default=120.0, help="CMA-ES wall time [s]")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--n-segments", type=int, default=30, help="the planner's N")
    p.add_argument(
        "--wind-speed",
        type=float,
        default=0.0,
        help="[m/s] (default calm, as the paper's validation)",
    )
    p.add_argument("--wind-dir-deg", type=float, default=0.0, help="[deg] the wind comes from")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser(
        "deadlines", help="benchmark: plan-call wall time against short solve budgets"
    )
    p.add_argument("--ship", default="A")
    p.add_argument("--budgets", default="0.1,0.3,2,15", help="[s] comma-separated budgets")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_deadlines)

    p = sub.add_parser(
        "feedback-study",
        help="closed loop (no ROS) per kind of feedback: replan periods, open loop or tracked",
    )
    p.add_argument("--ship", default="A")
    p.add_argument("--cases", default="1,2,3,4,5,6", help="paper cases")
    p.add_argument("--hulls", default="0.9,1.1", help="factors on the simulated hull")
    p.add_argument(
        "--periods", default="10,2,once", help="replan periods [s]; 'once': a single plan"
    )
    p.add_argument("--out", required=True, help="JSON file")
    p.set_defaults(func=cmd_feedback)
    p = sub.add_parser("soak", help="benchmark: consecutive replans through the planner node (ROS)")
    p.add_argument("--ship", default="A")
    p.add_argument("--case", type=int, default=6, help="paper case the ship starts from")
    p.add_argument("--replans", type=int, default=1000)
    p.add_argument("--every", type=int, default=50, help="replans between samples")
    p.add_argument("--time-scale", type=float, default=5.0, help="of the mock ship")
    p.add_argument("--out", required=True, help="directory: soak.json, logs/, keys/")
    p.set_defaults(func=cmd_soak)

    p = sub.add_parser("keygen", help="a key pair for signed plans (docs/ros_interface.md)")
    p.add_argument("--out", required=True, help="directory of the two PEM files")
    p.set_defaults(func=cmd_keygen)

    p = sub.add_parser(
        "fidelity", help="the smoothed model against the published piecewise model, per force"
    )
    p.add_argument("--ship", default="A", help="A, B or a ship YAML file at its own scale")
    p.add_argument("--points", type=int, default=16384, help="Sobol points (a power of two)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-runs", action="store_true", help="skip the steady runs (faster)")
    p.add_argument(
        "--width",
        action="append",
        metavar="NAME=VALUE",
        help="try a smoothing width instead of the model's (W_JS=0.03; repeatable)",
    )
    p.add_argument("--out", default="fidelity")
    p.set_defaults(func=cmd_fidelity)

    p = sub.add_parser("bench", help="planner timings (cold, warm, against N)")
    p.add_argument("--ship", default="A")
    p.add_argument("--scaling", default="25,50,100,200", help="N values, e.g. 25,50")
    p.add_argument(
        "--settings",
        default="baseline,default,fast_replan",
        help="solver settings to compare, the first the tf reference (docs/studies.md)",
    )
    p.add_argument("--warm-draws", type=int, default=3, help="warm replans per case")
    p.add_argument(
        "--study", type=int, default=200, help="feasibility cases per settings (0: none)"
    )
    p.add_argument("--study-seed", type=int, default=2026)
    p.add_argument("--cases", default="1,2,3,4,5,6", help="paper cases to time")
    p.add_argument(
        "--baseline-cases",
        default="1,2,3,4,5,6",
        help="cases for the SLSQP and winding-number baselines ('' = none)",
    )
    p.add_argument("--baseline-cap", type=float, default=120.0, help="[s] per baseline plan")
    _add_hessian(p)
    p.add_argument(
        "--no-exact-reference",
        action="store_true",
        help="skip the cold solves with the exact Hessian (comparison)",
    )
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_bench)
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
