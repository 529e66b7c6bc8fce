"""Closed-loop study (docs/studies.md, "Closed-loop study"): random starts of the
feasibility study's generator, each run ROS-free to the berth (``closed_loop``) under
disturbances sampled per case (docs/disturbances.md), for one or more kinds of feedback on
the same seeds; a report of what a team testing the stack before sea trials asks: berthed
share, hull contacts, clearance, time to berth against the first plan's tf, final errors,
replans and solve times, failures explained, and a breakdown by disturbance.

A case's draws depend only on the seed and its index (``numpy.random.SeedSequence``),
so the same seed gives the same cases on any executor, and the same outcomes; the
continuous results agree to the last bits of each process's arithmetic (BLAS threads,
compiled or interpreted CasADi), which a closed loop carries along (1e-4 m after 25 s
measured between a local pool and Dask). The study sets ``OMP_NUM_THREADS=1`` for its
workers. Timings are kept apart (``timing``) from the outcomes.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from ..closed_loop import REPLAN_ITERATIONS, run_closed_loop
from ..disturbances import ACTUATOR_FAULTS, Disturbances, from_parameters, sample_errors
from ..errors import InputError
from ..planner import Planner
from ..port import default_port
from ..problem import PlannerOptions
from ..recovery import APPROACH_RECOMPUTATIONS, check_recomputations
from ..ships.model import ERROR_GROUPS, STATE_NAMES, build_model
from .feasibility import StudyConfig, random_case
from .study_runner import distribution, progress_bar, run_tasks

#: The kinds of feedback compared: (tracking, replan period [s] at the 3 m scale).
FEEDBACK = {
    "tracked": (True, 10.0),
    "replan": (False, 10.0),
    "fast_replan": (False, 2.0),
}


@dataclass(frozen=True)
class ClosedLoopConfig:
    """What every case is run with: the ship and feedback, and the ranges the case's
    disturbances are drawn from (defaults: issue "Must show" setting, docs/studies.md).
    Speeds at the 3 m model scale (a scaled ship's by sqrt of its Froude ratio)."""

    ship: str = "A"
    feedback: str = "tracked"
    max_wind: float = 1.0  # mean wind speed uniform in [0, max_wind] m/s (Algorithm 3)
    gust_intensity: float = 0.2
    max_current: float = 0.05  # current speed uniform in [0, max_current] m/s, any direction
    model_error: float = 0.1  # per-group factors uniform in 1 +- model_error
    position_noise: float = 0.02
    heading_noise: float = 0.005
    speed_noise: float = 0.01
    yaw_rate_noise: float = 0.002
    latency: float = 0.2
    odometry_period: float = 0.1
    wind_speed_noise: float = 0.1
    wind_direction_noise: float = 0.05
    current_noise: float = 0.01  # current meter 1-sigma per component, m/s
    plan_current: bool = True  # requests carry the current estimate (False: still water)
    observer: bool = True  # the tracker's commands from the filtered odometry (observer.py)
    fault: str | None = None  # an actuator fault setting in halfway along the first plan
    max_time: float = 500.0
    #: [s, wall] bound of a case's first plan and of each of its recomputations (the
    #: planner's ``max_solve_time``): a backstop above its iteration bounds (``max_iter``
    #: per solve): a first plan through the band-free fallback takes about 60 s with the
    #: workers' one BLAS thread and met the planner's default 60 s (docs/studies.md,
    #: "Replan bound")
    first_plan_solve_time: float = 300.0
    #: [s, wall] bound of every replan after the first plan: a backstop above what the
    #: iteration bound below allows, so that no run depends on the machine's load
    #: (docs/studies.md, "Replan bound")
    replan_solve_time: float = 30.0
    #: bound on the iterations of each solve of those replans: the same runs on any
    #: machine and load (warm replans converge in 5-60 iterations; docs/studies.md)
    replan_iterations: int = REPLAN_ITERATIONS
    n_segments: int = 30  # the planner's N (ship B needs 40: docs/decisions.md)
    sample_faces: int = PlannerOptions.sample_faces  # the planner's collision rows per sample
    #: tried in order while a case's first plan fails (``recovery``), as in the
    #: feasibility study
    recomputations: tuple[str, ...] = APPROACH_RECOMPUTATIONS

    def __post_init__(self) -> None:
        object.__setattr__(self, "recomputations", check_recomputations(self.recomputations))
        if self.feedback not in FEEDBACK:
            raise InputError("feedback", f"{self.feedback!r}: expected one of {list(FEEDBACK)}")
        if self.fault is not None and self.fault not in ACTUATOR_FAULTS:
            raise InputError("fault", f"{self.fault!r}: expected one of {ACTUATOR_FAULTS}")
        PlannerOptions(n_segments=self.n_segments, sample_faces=self.sample_faces).validated()
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not (math.isfinite(v) and v >= 0.0):
                raise InputError(f.name, f"expected a finite value >= 0, got {v}")
        if not 1 <= self.replan_iterations <= 10000:
            raise InputError(
                "replan_iterations", f"expected 1..10000, got {self.replan_iterations}"
            )
        if not 2 <= self.n_segments <= 400:
            raise InputError("n_segments", f"expected 2..400, got {self.n_segments}")
        for name in ("max_time", "odometry_period", "first_plan_solve_time", "replan_solve_time"):
            if getattr(self, name) <= 0.0:
                raise InputError(name, f"expected a value > 0, got {getattr(self, name)}")


def case_disturbances(index: int, seed: int, cfg: ClosedLoopConfig) -> dict:
    """The case's start and wind (``feasibility.random_case``) and its sampled
    disturbances, as a JSON-able record."""
    case = random_case(index, seed, StudyConfig(ship=cfg.ship))
    ss = np.random.SeedSequence([seed, index, 0xD157])
    rng = np.random.default_rng(ss)
    ratio = build_model(cfg.ship).params.froude_ratio
    k = math.sqrt(ratio)
    wind_speed = case["wind_speed"] * cfg.max_wind  # the generator's is uniform in [0, 1]
    return {
        **case,
        "wind_speed": wind_speed,
        "gust_intensity": cfg.gust_intensity,
        "current_speed": float(rng.uniform(0.0, cfg.max_current)) * k,
        "current_direction": float(rng.uniform(0.0, 2.0 * math.pi)),
        "model_errors": sample_errors(rng, cfg.model_error),
        "noise_seed": int(rng.integers(2**31)),
        "fault": cfg.fault,
    }


def disturbances_of(case: dict, cfg: ClosedLoopConfig) -> Disturbances:
    """The :class:`Disturbances` of a case record (:func:`case_disturbances`), built as
    the mock ship builds its own (``disturbances.from_parameters``) from
    :func:`mock_ship_parameters` and :func:`odometry_noise`."""
    model = build_model(cfg.ship)
    k = math.sqrt(model.params.froude_ratio)
    wind = (case["wind_speed"], math.radians(case["wind_direction_deg"]))
    return from_parameters(
        model,
        wind,
        cfg.odometry_period * k,
        noise=odometry_noise(case, cfg),
        **mock_ship_parameters(case, cfg),
    )


def mock_ship_parameters(case: dict, cfg: ClosedLoopConfig) -> dict:
    """The mock ship's disturbance parameters (``demo.run_demo(disturbances=...)``) that
    give it the disturbances of a case record, for the same run over ROS; its odometry
    noise is ``run_demo``'s ``noise`` (:func:`odometry_noise`). The mock ship's odometry
    period is its step (``time_scale`` / ``rate``), not the study's."""
    k = math.sqrt(build_model(cfg.ship).params.froude_ratio)
    return {
        "gust_intensity": case["gust_intensity"],
        "noise_seed": case["noise_seed"],
        "current": [case["current_speed"], case["current_direction"]],
        "model_errors": [case["model_errors"][g] for g in ERROR_GROUPS],
        "odom_latency": cfg.latency * k,
        "wind_noise": [cfg.wind_speed_noise * k, cfg.wind_direction_noise],
        "current_noise": cfg.current_noise * k,
    }


def odometry_noise(case: dict, cfg: ClosedLoopConfig) -> list[float]:
    """The case's odometry noise as the mock ship's ``noise`` (position m, heading rad,
    speed m/s, yaw rate rad/s), scaled with the ship (docs/scaling.md)."""
    k = math.sqrt(build_model(cfg.ship).params.froude_ratio)
    return [
        cfg.position_noise * k**2,
        cfg.heading_noise,
        cfg.speed_noise * k,
        cfg.yaw_rate_noise / k,
    ]


#: The planners a worker built, by what they are built from (:func:`_planner`).
_PLANNERS: dict[tuple, Planner] = {}


def _planner(cfg: ClosedLoopConfig) -> Planner:
    """The study's planner in the pond, built once per worker for all its cases (a build
    takes 0.7-0.9 s; a median case 9 s)."""
    key = (cfg.ship, cfg.n_segments, cfg.sample_faces, cfg.first_plan_solve_time)
    if key not in _PLANNERS:
        bound = cfg.first_plan_solve_time
        options = PlannerOptions(
            n_segments=cfg.n_segments, sample_faces=cfg.sample_faces, max_solve_time=bound
        )
        _PLANNERS[key] = Planner(cfg.ship, port=default_port(), options=options)
    return _PLANNERS[key]


def run_case(case: dict, cfg: ClosedLoopConfig) -> dict:
    """One case closed loop (runs in a worker): the case record plus its outcome."""
    tracking, period = FEEDBACK[cfg.feedback]
    k = math.sqrt(build_model(cfg.ship).params.froude_ratio)
    res = run_closed_loop(
        cfg.ship,
        replan_period=period * k,
        max_time=cfg.max_time * k,
        tracking=tracking,
        disturbances=disturbances_of(case, cfg),
        start=case["start"],
        wind=(case["wind_speed"], math.radians(case["wind_direction_deg"])),
        fault_halfway=cfg.fault,
        replan_solve_time=cfg.replan_solve_time,
        replan_iterations=cfg.replan_iterations,
        plan_current=cfg.plan_current,
        observer=cfg.observer,
        recomputations=cfg.recomputations,
        planner=_planner(cfg),
        log=lambda *_: None,
    )
    s = res.summary
    return {
        **case,
        "feedback": cfg.feedback,
        "berthed": s["berthed"],
        "outcome": s["outcome"],
        "contact": s["contact"],
        "min_clearance": s["hull_clearance"],
        "domain_clearance": s["min_clearance"],
        "time_to_berth": s["time_to_berth"],
        "first_plan_tf": s["first_plan_tf"],
        "first_plan_recomputation": s["first_plan_recomputation"],
        "final_error": s["final_error"],
        "replans": s["replans"],
        "actuator_faults": s["actuator_faults"],
        "solve_time": s["solve_time"],
        "sim_time": s["sim_time"],
        "cpu_time": s["cpu_time"],
        "wall_time": s["wall_time"],
    }


def run_closed_loop_study(
    n: int,
    seed: int = 0,
    feedback: tuple[str, ...] = ("tracked",),
    workers: int = 1,
    scheduler=None,
    cfg: ClosedLoopConfig | None = None,
    out: Path | None = None,
    progress: bool = True,
    log: Callable[[str], None] = print,
) -> dict:
    """``n`` cases from ``seed``, run for each kind of ``feedback`` (the first is the
    report's; all are compared in ``feedback_comparison``), on ``workers`` processes or
    the Dask ``scheduler``; writes ``out`` (report.json, report.md, plots) when given."""
    if n < 1:
        raise InputError("n", f"expected at least one case, got {n}")
    cfg = cfg or ClosedLoopConfig()
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # one core per case, and the same sums everywhere
    modes = [ClosedLoopConfig(**{**asdict(cfg), "feedback": f}) for f in feedback]
    cases = [case_disturbances(i, seed, cfg) for i in range(n)]
    tasks = [(c, m) for m in modes for c in cases]
    bar = progress_bar(len(tasks), progress)
    results: list[dict] = []
    t0 = time.perf_counter()

    def on_result(rec: dict) -> None:
        results.append(rec)
        if bar is not None:
            bar.update(1)
            bar.set_postfix(berthed=sum(r["berthed"] for r in results))
        elif progress:
            log(
                f"[{len(results)}/{len(tasks)}] {rec['feedback']} case {rec['case']}: "
                f"{rec['outcome']}"
            )

    run_tasks(run_case, tasks, workers, scheduler, on_result)
    if bar is not None:
        bar.close()
    wall = time.perf_counter() - t0
    results.sort(key=lambda r: (list(feedback).index(r["feedback"]), r["case"]))
    executor = "dask" if scheduler is not None else f"local:{workers}"
    report = build_report(results, cfg, list(feedback), seed, n, wall, executor)
    if out is not None:
        write_report(report, out)
    return report


def _summary(rows: list[dict]) -> dict:
    """Berthed share, contacts, times and costs of one feedback's rows."""
    ratio = [r["time_to_berth"] / r["first_plan_tf"] for r in rows if r["berthed"]]
    sim = sum(r["sim_time"] for r in rows)
    return {
        "n": len(rows),
        "berthed": sum(r["berthed"] for r in rows),
        "berthed_share": sum(r["berthed"] for r in rows) / max(1, len(rows)),
        "hull_contacts": sum(r["contact"] for r in rows),
        "time_to_berth": distribution(r["time_to_berth"] for r in rows),
        "time_to_berth_over_first_tf": distribution(ratio),
        "min_clearance": distribution(r["min_clearance"] for r in rows),
        "replans": distribution(r["replans"] for r in rows),
        "solve_time_median": distribution(r["solve_time"]["median"] for r in rows),
        "solve_time_max": distribution(r["solve_time"]["max"] for r in rows),
        "cpu_per_simulated_second": sum(r["cpu_time"] for r in rows) / max(sim, 1e-9),
        "outcomes": {o: sum(r["outcome"] == o for r in rows) for o in {r["outcome"] for r in rows}},
        "faults_detected": sum(bool(r["actuator_faults"]) for r in rows),
        "first_plan_recomputed": sum(bool(r["first_plan_recomputation"]) for r in rows),
    }


#: Bins of the per-disturbance breakdown: (field, edges, unit).
BREAKDOWN = (
    ("wind_speed", (0.0, 0.33, 0.67, 1.0), "m/s"),
    ("current_speed", (0.0, 0.017, 0.033, 0.05), "m/s"),
    ("largest_model_error", (0.0, 0.05, 0.075, 0.1), ""),
)


def _breakdown(rows: list[dict]) -> list[dict]:
    out = []
    for name, edges, unit in BREAKDOWN:
        for lo, hi in itertools.pairwise(edges):
            mine = [r for r in rows if lo <= _value(r, name) <= hi + 1e-12]
            if mine:
                out.append(
                    {
                        "disturbance": name,
                        "range": [lo, hi],
                        "unit": unit,
                        "n": len(mine),
                        "berthed": sum(r["berthed"] for r in mine),
                        "contacts": sum(r["contact"] for r in mine),
                    }
                )
    return out


def _value(r: dict, name: str) -> float:
    if name == "largest_model_error":
        return max(abs(f - 1.0) for f in r["model_errors"].values())
    return float(r[name])


def _case_row(r: dict) -> dict:
    return {
        "id": r["case"],
        "start": dict(zip(STATE_NAMES, r["start"], strict=True)),
        "berthed": r["berthed"],
        "outcome": r["outcome"],
        "contact": r["contact"],
        "min_clearance": r["min_clearance"],
        "time_to_berth": r["time_to_berth"],
        "first_plan_tf": r["first_plan_tf"],
        "first_plan_recomputation": r["first_plan_recomputation"],
        "final_error": r["final_error"],
        "replans": r["replans"],
        "actuator_faults": r["actuator_faults"],
        "disturbances": {
            "wind_speed": r["wind_speed"],
            "wind_direction_deg": r["wind_direction_deg"],
            "gust_intensity": r["gust_intensity"],
            "current_speed": r["current_speed"],
            "current_direction": r["current_direction"],
            "model_errors": r["model_errors"],
            "noise_seed": r["noise_seed"],
            "fault": r["fault"],
        },
    }


def build_report(
    results: list[dict],
    cfg: ClosedLoopConfig,
    feedback: list[str],
    seed: int,
    n: int,
    wall: float,
    executor: str,
) -> dict:
    """The report: the first feedback's cases and summary at the top level, every
    feedback's summary in ``feedback_comparison``."""
    by_mode = {f: [r for r in results if r["feedback"] == f] for f in feedback}
    main = by_mode[feedback[0]]
    s = _summary(main)
    return {
        "schema": "berth_planner/ClosedLoopReport/1",
        "n": n,
        "seed": seed,
        "config": {**asdict(cfg), "feedback": feedback[0]},
        "feedback": feedback[0],
        "berthed_share": s["berthed_share"],
        "hull_contacts": s["hull_contacts"],
        "summary": s,
        "breakdown": _breakdown(main),
        "failures": [
            {
                "id": r["case"],
                "outcome": r["outcome"],
                "contact": r["contact"],
                "final_error": r["final_error"],
                "min_clearance": r["min_clearance"],
                "actuator_faults": r["actuator_faults"],
            }
            for r in main
            if not r["berthed"] or r["contact"]
        ],
        "cases": [_case_row(r) for r in main],
        "feedback_comparison": [{"feedback": f, **_summary(rows)} for f, rows in by_mode.items()],
        "cases_by_feedback": {f: [_case_row(r) for r in rows] for f, rows in by_mode.items()},
        "timing": {
            "executor": executor,
            "wall": round(wall, 1),
            "cpus": os.cpu_count(),
            "per_case_wall": {f: [r["wall_time"] for r in rows] for f, rows in by_mode.items()},
        },
    }


def comparable(report: dict) -> dict:
    """The report without its timings (two runs of one seed agree on this)."""
    drop = ("timing",)
    out = {k: v for k, v in report.items() if k not in drop}
    for row in out["feedback_comparison"]:
        row.pop("cpu_per_simulated_second", None)
        for key in ("solve_time_median", "solve_time_max"):
            row.pop(key, None)
    out["summary"] = {
        k: v
        for k, v in out["summary"].items()
        if k not in ("cpu_per_simulated_second", "solve_time_median", "solve_time_max")
    }
    return out


def write_report(report: dict, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.json").write_text(json.dumps(report, indent=1))
    (out / "report.md").write_text(_markdown(report))
    _plots(report, out)


def _fmt(st: dict, key: str = "median", f: str = ".2f") -> str:
    return format(st[key], f) if st.get("n") else "-"


def _markdown(rep: dict) -> str:
    c = rep["config"]
    lines = [
        f"# Closed-loop study: ship {c['ship']}, {rep['n']} random starts in the pond, "
        f"seed {rep['seed']}",
        "",
        f"Disturbances per case: mean wind 0-{c['max_wind']:g} m/s from any direction, "
        f"turbulence intensity {100 * c['gust_intensity']:.0f} % (Davenport), current "
        f"0-{c['max_current']:g} m/s any direction, model errors up to "
        f"{100 * c['model_error']:.0f} % per group, odometry noise "
        f"({c['position_noise']:g} m, {c['heading_noise']:g} rad, {c['speed_noise']:g} m/s, "
        f"{c['yaw_rate_noise']:g} rad/s), latency {c['latency']:g} s every "
        f"{c['odometry_period']:g} s, current meter noise {c['current_noise']:g} m/s; "
        f"fault: {c['fault'] or 'none'}.",
        "",
        "The planner freezes the mean of the current meter's last 30 s at each request."
        if c["plan_current"]
        else "The planner plans in still water (the current meter unused).",
        "The tracker commands from the odometry filtered on the model (observer.py)."
        if c.get("observer", False)
        else "The tracker commands from the raw odometry (no observer).",
        f"First plan: {c['first_plan_solve_time']:g} s wall at most (a backstop above its "
        "iteration bounds). "
        f"Replans after the first plan: at most {c['replan_iterations']} iterations per "
        f"solve, {c['replan_solve_time']:g} s wall. A failed first plan is recomputed with "
        f"{', '.join(c['recomputations']) or 'nothing'} "
        f"({rep['summary']['first_plan_recomputed']} runs' first plans were).",
        "",
        f"Executor {rep['timing']['executor']}, wall time {rep['timing']['wall']:.0f} s on "
        f"{rep['timing']['cpus']} CPUs.",
        "",
        "| feedback | berthed | hull contacts | time to berth / first tf (median) | "
        "min hull clearance [m] (min / median) | replans (median) | CPU per simulated s |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rep["feedback_comparison"]:
        lines.append(
            f"| {row['feedback']} | {row['berthed']}/{row['n']} "
            f"({100 * row['berthed_share']:.1f} %) | {row['hull_contacts']} | "
            f"{_fmt(row['time_to_berth_over_first_tf'])} | "
            f"{_fmt(row['min_clearance'], 'min')} / {_fmt(row['min_clearance'])} | "
            f"{_fmt(row['replans'], 'median', '.0f')} | {row['cpu_per_simulated_second']:.3f} |"
        )
    lines += [
        "",
        f"Runs ({rep['feedback']}) in which an actuator fault was detected: "
        f"{rep['summary']['faults_detected']} of {rep['n']}.",
        "",
        f"## Breakdown ({rep['feedback']})",
        "",
        "| disturbance | range | runs | berthed | contacts |",
        "|---|---|---|---|---|",
    ]
    for b in rep["breakdown"]:
        lines.append(
            f"| {b['disturbance']} | {b['range'][0]:g}-{b['range'][1]:g} {b['unit']} | "
            f"{b['n']} | {b['berthed']} | {b['contacts']} |"
        )
    if rep["failures"]:
        lines += [
            "",
            f"## Not berthed or with contact ({rep['feedback']})",
            "",
            "| case | outcome | contact | hull clearance [m] | final position error [m] | "
            "actuator faults detected |",
            "|---|---|---|---|---|---|",
        ]
        for f in rep["failures"]:
            faults = ", ".join(f"{k} at {v:.0f} s" for k, v in f["actuator_faults"].items())
            lines.append(
                f"| {f['id']} | {f['outcome']} | {f['contact']} | {f['min_clearance']:.2f} | "
                f"{f['final_error'].get('position', float('nan')):.2f} | {faults or '-'} |"
            )
    return "\n".join(lines) + "\n"


def _plots(rep: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..port import default_goal, default_port

    rows = rep["cases"]
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    port, goal = default_port(), default_goal()
    for ring in (port.water.exterior, *port.water.interiors):
        ax[0].plot(*ring.xy, "k-", lw=0.8)
    ax[0].plot(goal.x, goal.y, "k*", ms=9)
    for r in rows:
        s = r["start"]
        col = "tab:red" if r["contact"] else ("tab:green" if r["berthed"] else "tab:orange")
        ax[0].plot(s["x"], s["y"], "o", ms=3, color=col)
    ax[0].set_aspect("equal")
    ax[0].invert_yaxis()
    ax[0].set_title("starts: berthed (green), not (orange), contact (red)")
    ax[1].hist([r["min_clearance"] for r in rows], bins=25, color="tab:blue")
    ax[1].set_xlabel("smallest hull clearance over the run [m]")
    ratio = [r["time_to_berth"] / r["first_plan_tf"] for r in rows if r["berthed"]]
    ax[2].hist(ratio, bins=25, color="tab:green")
    ax[2].set_xlabel("time to berth / first plan's tf")
    fig.tight_layout()
    fig.savefig(out / "closed_loop.png", dpi=120)
    plt.close(fig)
