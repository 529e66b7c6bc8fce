"""Run a feasibility study locally (process pool) or on a Dask distributed cluster, and
write its report.

Cases are tasks: each is solved by :func:`feasibility.solve_case` in a worker, results
stream back as they finish and are sorted by case index, so the report depends only on
the seed and the configuration, not on the executor. Timing fields are kept apart
(``timing``) from the outcome fields (``outcomes``) so that two runs can be compared.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from ..ships.model import STATE_NAMES
from .feasibility import (
    PAPER_SHARES,
    StudyConfig,
    config_dict,
    random_case,
    solve_case,
    study_port,
)


def progress_bar(total: int, enabled: bool):
    """A tqdm bar over ``total`` tasks (None when disabled or tqdm is missing)."""
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # optional: plain lines instead of a bar
        return None
    return tqdm(total=total, unit="case", dynamic_ncols=True)


def run_tasks(
    fn: Callable[..., dict],
    tasks: list[tuple],
    workers: int,
    scheduler,
    on_result: Callable[[dict], None],
) -> None:
    """``fn(*task)`` for each task: on a pool of ``workers`` spawned processes (at least
    one), or on the Dask ``scheduler`` (an address or a ``distributed.Client``; a task
    whose worker dies is re-run elsewhere); each result goes to ``on_result`` as it
    finishes. One worker is a process of its own too: a worker starts with the study's
    environment (one BLAS thread, set before it starts), which this process, its BLAS
    already loaded, no longer takes, and a closed loop carries the last bits of the
    arithmetic into its outcomes (docs/studies.md, "Closed-loop study")."""
    if scheduler is not None:
        _run_dask(fn, tasks, scheduler, on_result)
    else:
        # spawn: workers start clean (no CasADi/thread state inherited from the parent)
        workers = max(1, workers)
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            futs = [pool.submit(fn, *task) for task in tasks]
            for f in as_completed(futs):
                on_result(f.result())


def _run_dask(fn, tasks: list[tuple], scheduler, on_result: Callable[[dict], None]) -> None:
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise RuntimeError("--scheduler needs dask.distributed (pip install distributed)") from exc
    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        futs = [
            client.submit(
                fn, *task, pure=False, retries=2, key=f"berth-{fn.__name__}-{i}-{id(tasks)}"
            )
            for i, task in enumerate(tasks)
        ]
        for fut in dask_completed(futs):
            on_result(fut.result())
    finally:
        if client is not scheduler:
            client.close()


def run_study(
    n: int,
    retries: int | None = None,
    seed: int = 0,
    workers: int = 1,
    scheduler=None,
    cfg: StudyConfig | None = None,
    out: Path | None = None,
    progress: bool = True,
    log: Callable[[str], None] = print,
) -> dict:
    """Generate ``n`` cases from ``seed``, solve them (``workers`` processes, or on the
    Dask ``scheduler``), write ``out`` (report.json, report.md, plots, one plan per case)
    and return the report."""
    cfg = cfg or StudyConfig()
    if retries is not None:  # None: the config's own
        cfg = StudyConfig(**{**config_dict(cfg), "retries": retries})
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # one core per case; inherited by local workers
    cases = [random_case(i, seed, cfg) for i in range(n)]
    results: list[dict] = []
    bar = progress_bar(n, progress)
    t0 = time.perf_counter()

    def on_result(rec: dict) -> None:
        results.append(rec)
        if out is not None and rec.get("plan") is not None:
            (out / "cases").mkdir(parents=True, exist_ok=True)
            (out / "cases" / f"{rec['case']}.json").write_text(json.dumps(rec["plan"]))
        if bar is not None:
            bar.update(1)
            bar.set_postfix(feasible=sum(r["feasible"] for r in results))
        elif progress:
            log(
                f"[{len(results)}/{n}] case {rec['case']}: "
                f"{'feasible' if rec['feasible'] else 'infeasible'}"
            )

    run_tasks(solve_case, [(c, cfg) for c in cases], workers, scheduler, on_result)
    if bar is not None:
        bar.close()
    wall = time.perf_counter() - t0
    results.sort(key=lambda r: r["case"])
    report = build_report(
        results, cfg, seed, wall, executor="dask" if scheduler is not None else f"local:{workers}"
    )
    if out is not None:
        write_report(report, results, out)
    return report


def build_report(
    results: list[dict], cfg: StudyConfig, seed: int, wall: float, executor: str
) -> dict:
    n = len(results)
    shares = []
    for k in range(cfg.retries + 1):
        ok = sum(1 for r in results if r["feasible"] and r["attempt"] <= k)
        shares.append(round(100.0 * ok / max(n, 1), 2))
    outcomes = [
        {
            "case": r["case"],
            "start": r["start"],
            "wind_speed": r["wind_speed"],
            "wind_direction_deg": r["wind_direction_deg"],
            "feasible": r["feasible"],
            "attempt": r["attempt"],
            "strategy": r["strategy"],
            "statuses": [a["status"] for a in r["attempts"]],
            "explanation": _explanation(r),
        }
        for r in results
    ]
    first = [r["attempts"][0]["solve_time"] for r in results]
    total = [sum(a["solve_time"] for a in r["attempts"]) for r in results]
    by_strategy: dict[str, int] = {}
    for r in results:
        if r["feasible"]:
            by_strategy[r["strategy"]] = by_strategy.get(r["strategy"], 0) + 1
    attempts = [
        {
            "attempt": k,
            "feasible": sum(1 for r in results if r["feasible"] and r["attempt"] <= k),
            "share": shares[k],
        }
        for k in range(cfg.retries + 1)
    ]
    cases = [
        {
            "id": r["case"],
            "start": dict(zip(STATE_NAMES, r["start"], strict=True)),
            "wind": {"speed": r["wind_speed"], "direction": math.radians(r["wind_direction_deg"])},
            "outcome": "feasible" if r["feasible"] else "infeasible",
            "attempt": r["attempt"],
            "strategy": r["strategy"],
            "plan": f"cases/{r['case']}.json" if r.get("plan") is not None else None,
        }
        for r in results
    ]
    return {
        "schema": "berth_planner/FeasibilityReport/1",
        "seed": seed,
        "n": n,
        "config": config_dict(cfg),
        "attempts": attempts,
        "final_share": shares[-1],
        "wall_time": round(wall, 2),
        "solve_time": distribution(first),
        "cases": cases,
        "feasible_share_after_attempt": shares,
        "paper_share_after_attempt": (
            list(PAPER_SHARES[: cfg.retries + 1])
            if cfg.port is None and cfg.starts == "approach"
            else []  # the paper's shares are of its own starts in the pond
        ),
        "feasible_by_strategy": by_strategy,
        "quality": plan_quality_summary(results),
        "outcomes": outcomes,
        "timing": {
            "executor": executor,
            "wall": round(wall, 2),
            "cpus": os.cpu_count(),
            "first_attempt": distribution(first),
            "all_attempts": distribution(total),
            "per_case": [
                {"case": r["case"], "solve_times": [a["solve_time"] for a in r["attempts"]]}
                for r in results
            ],
        },
    }


def plan_quality_summary(results: list[dict]) -> dict:
    """Quality of the feasible final plans (``acceptance.path_quality`` in their checks):
    path length over the shortest water route (median, worst), the cases whose plan loops
    (and of those, the ones that say no loop-free plan was found), median and max tf [s]."""
    plans = [r["plan"] for r in results if r["feasible"] and r.get("plan") is not None]
    ratios = [p["checks"]["path_ratio"] for p in plans if "path_ratio" in p["checks"]]
    ratios = [x for x in ratios if math.isfinite(x)]
    loops = [r["case"] for r in results if r["feasible"] and r["plan"]["checks"].get("loop")]
    declared = [
        r["case"] for r in results if r["feasible"] and r["plan"]["checks"].get("loop_unavoidable")
    ]
    tf = [p["tf"] for p in plans]
    return {
        "plans": len(plans),
        "path_ratio_median": float(np.median(ratios)) if ratios else None,
        "path_ratio_max": float(np.max(ratios)) if ratios else None,
        "loops": loops,
        "loops_declared_unavoidable": declared,
        "tf_median": float(np.median(tf)) if tf else None,
        "tf_max": float(np.max(tf)) if tf else None,
    }


def _explanation(r: dict) -> dict | None:
    e = r.get("explanation")
    if e is None:
        return None
    return {
        "binding": e["binding"],
        "stops_in_water": e["stops_in_water"],
        "stop_distance": round(e["stop_distance"], 2),
    }


def distribution(values: Iterable[float | None]) -> dict:
    """n, min, p5, median, p95, max and mean of ``values`` (None entries left out; only
    ``n`` when none is left)."""
    a = np.array([v for v in values if v is not None], float)
    if a.size == 0:
        return {"n": 0}
    return {
        "n": int(a.size),
        "min": float(a.min()),
        "p5": float(np.percentile(a, 5)),
        "median": float(np.median(a)),
        "p95": float(np.percentile(a, 95)),
        "max": float(a.max()),
        "mean": float(a.mean()),
    }


def comparable(report: dict) -> dict:
    """The part of a report that must match between executors for the same seed."""
    return {
        k: report[k]
        for k in (
            "seed",
            "n",
            "config",
            "attempts",
            "final_share",
            "feasible_by_strategy",
            "quality",
            "cases",
            "outcomes",
        )
    }


def write_report(report: dict, results: list[dict], out: Path) -> None:
    from ..port_geojson import port_to_geojson

    port, _ = study_port(StudyConfig(**report["config"]))
    out.mkdir(parents=True, exist_ok=True)
    (out / "port.geojson").write_text(json.dumps(port_to_geojson(port)))
    (out / "report.json").write_text(json.dumps(report, indent=1))
    (out / "report.md").write_text(_markdown(report))
    _plots(report, results, out)


def _markdown(rep: dict) -> str:
    t = rep["timing"]
    lines = [
        f"# Feasibility study: ship {rep['config']['ship']}, {_where(rep['config'])}, "
        f"{rep['n']} cases, seed {rep['seed']}",
        "",
        f"Executor {t['executor']}, wall time {t['wall']:.1f} s on {t['cpus']} CPUs.",
        "",
        "| attempt | feasible here (%) | paper (%) |",
        "|---|---|---|",
    ]
    paper = rep["paper_share_after_attempt"]
    for k, s in enumerate(rep["feasible_share_after_attempt"]):
        lines.append(f"| {k} | {s:.1f} | {paper[k] if k < len(paper) else '-'} |")
    f, a = t["first_attempt"], t["all_attempts"]
    if f.get("n"):
        lines += [
            "",
            f"First-attempt solve time: median {f['median']:.1f} s, p95 "
            f"{f['p95']:.1f} s, max {f['max']:.1f} s; all attempts per case: median "
            f"{a['median']:.1f} s, max {a['max']:.1f} s.",
            "",
            f"Feasible by strategy: {rep['feasible_by_strategy']}",
        ]
    q = rep.get("quality")
    if q and q["plans"]:
        lines += [
            "",
            f"Plan quality over the {q['plans']} feasible plans: path length over the shortest "
            f"water route median {q['path_ratio_median']:.3f}, worst {q['path_ratio_max']:.3f}; "
            f"tf median {q['tf_median']:.1f} s, max {q['tf_max']:.1f} s; plans that loop: "
            f"{q['loops'] or 'none'} (declared unavoidable: "
            f"{q['loops_declared_unavoidable'] or 'none'}).",
        ]
    bad = [o for o in rep["outcomes"] if not o["feasible"]]
    if bad:
        lines += [
            "",
            "## Infeasible cases",
            "",
            "| case | start x, u, y, psi | binding | stops in water when braking |",
            "|---|---|---|---|",
        ]
        for o in bad:
            s = o["start"]
            e = o["explanation"] or {}
            lines.append(
                f"| {o['case']} | {s[0]:.1f}, {s[1]:.2f}, {s[2]:.1f}, {s[4]:.2f} | "
                f"{e.get('binding', '')} | {e.get('stops_in_water')} |"
            )
    return "\n".join(lines) + "\n"


def _where(cfg: dict) -> str:
    """Where the study ran, which starts, and the actuator envelope when not the default."""
    hard = {"hard": "random hard starts", "hard_fixed": "the fixed hard starts"}
    kind = hard.get(cfg.get("starts", "approach"))
    if cfg.get("port") is None:
        where = "Inukai pond (" + (kind or "paper's starts") + ")"
    else:
        where = f"port {cfg['port']}, berth {cfg.get('berth') or '(its only one)'}"
        where += f" ({kind})" if kind else ""
    if cfg.get("saturation_profile"):
        where += f", actuator profile {cfg['saturation_profile']}"
    if cfg.get("horizon"):
        where += f", horizon {cfg['horizon']:g} s"
    return where


def _plots(rep: dict, results: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    port, goal = study_port(StudyConfig(**rep["config"]))
    K = rep["config"]["retries"] + 1
    fig, axes = plt.subplots(1, K, figsize=(4.2 * K, 4), squeeze=False)
    for k, ax in enumerate(axes[0]):
        for ring in (port.water.exterior, *port.water.interiors):
            ax.plot(*ring.xy, "k-", lw=0.8)
        ax.plot(goal.x, goal.y, "k*", ms=9)
        for o in rep["outcomes"]:
            ok = o["feasible"] and o["attempt"] <= k
            ax.plot(o["start"][0], o["start"][2], "o", ms=3, color="tab:green" if ok else "tab:red")
            ax.arrow(
                o["start"][0],
                o["start"][2],
                2 * math.cos(o["start"][4]),
                2 * math.sin(o["start"][4]),
                width=0.05,
                color="0.5",
            )
        ax.set_title(f"after attempt {k}: {rep['feasible_share_after_attempt'][k]:.0f} %")
        ax.set_aspect("equal")
        ax.invert_yaxis()  # MMG: y0 to starboard, drawn downwards like the paper
        ax.set_xlabel("x0 [m]")
    axes[0][0].set_ylabel("y0 [m]")
    fig.tight_layout()
    fig.savefig(out / "starts.png", dpi=120)
    plt.close(fig)

    t = [r["attempts"][0]["solve_time"] for r in results]
    u0 = [r["start"][1] for r in results]
    d0 = [r["distance"] for r in results]
    ok = [r["attempts"][0]["feasible"] for r in results]
    col = ["tab:green" if o else "tab:red" for o in ok]
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    ax[0].hist(t, bins=20, color="tab:blue")
    ax[0].set_xlabel("first-attempt solve time [s]")
    ax[0].set_ylabel("cases")
    ax[1].scatter(u0, t, c=col, s=10)
    ax[1].set_xlabel("initial surge speed u [m/s]")
    ax[1].set_ylabel("solve time [s]")
    ax[2].scatter(d0, t, c=col, s=10)
    ax[2].set_xlabel("initial distance to the berth [m]")
    fig.tight_layout()
    fig.savefig(out / "times.png", dpi=120)
    plt.close(fig)
