"""Feasibility study (paper: "Stochastic Generation of Initial Conditions and Positions").

In the Inukai pond (no ``port`` given), random starts follow the paper's Algorithms 1-3:
the base state (24, 0.29, -5, 0, 3.14, 0)
(lab order x, u, y, v, psi, r) times a random multiplier vector whose heading factor depends
on the quadrant of the position factors; starts whose ship domain leaves the water or whose
surge speed lies outside the speed band are drawn again; wind direction uniform in [0, 360)
degrees and speed uniform in [0, 1] m/s. In any other port (``StudyConfig.port``, a
built-in harbour or a port file, and its ``berth``) the starts come from
``starts.route_start`` (route distance, heading along the route, speed in the band) and the
wind is drawn the same way.

Every case has its own random stream (``SeedSequence(seed).spawn``), so a case's start does
not depend on how many workers run or in which order. A case is a pure function of
(case, config): the same seed gives the same outcomes locally, in a process pool or on a
Dask cluster. "Feasible" means converged (or acceptable) AND verified (docs/nlp.md,
"Statuses").

Recomputations (the paper only changed the control guess) are the core's
(``recovery.recompute``, where each is described), tried in the order of
``StudyConfig.strategies``: by default ``recovery.APPROACH_RECOMPUTATIONS`` for approach
starts and ``recovery.HARD_RECOMPUTATIONS`` for hard starts (``margin_homotopy`` is in
neither: it saved no case of the 200-case studies, docs/decisions.md "Feasibility").
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np
import shapely

from ..actuators import ActuatorLimits
from ..domain import domain_vertices
from ..errors import InputError
from ..plan_message import to_plan_dict
from ..planner import Planner, domain_params
from ..port import DockingPose, Port, default_goal, default_port, ship_outline
from ..port_geojson import load_port
from ..problem import SETTINGS, PlannerOptions, SpeedBand, default_actuators, settings_options
from ..recovery import (
    APPROACH_RECOMPUTATIONS,
    HARD_RECOMPUTATIONS,
    RECOMPUTATIONS,
    check_recomputations,
    recompute,
)
from ..ships.model import IPSI, IU, IV, IX, IY, build_model
from ..simulate import simulate
from .starts import HARD_WIND, POND_HARD_STARTS, hard_start, route_start

#: The paper's base state x (its order x0, u, y0, v_m, psi, r equals our lab order).
BASE_STATE = np.array([24.0, 0.29, -5.0, 0.0, 3.14, 0.0])
#: Algorithm 1 ranges of the multipliers v1, v2, v3, v4, v6.
V_RANGES = {
    "v1": (0.2, 3.0),
    "v2": (0.2, 2.54),
    "v3": (-6.0, 4.0),
    "v4": (0.1, 1.0),
    "v6": (0.1, 1.0),
}
#: Feasible share after each attempt in the paper (first try, then up to 3 recomputations).
PAPER_SHARES = (50.0, 62.5, 71.0, 75.0)
#: The study's recomputations are the core's (``recovery``), under the study's names.
STRATEGIES = RECOMPUTATIONS
DEFAULT_STRATEGIES = APPROACH_RECOMPUTATIONS
HARD_STRATEGIES = HARD_RECOMPUTATIONS
START_KINDS = ("approach", "hard", "hard_fixed")
MAX_DRAWS = 10_000  # rejection-sampling bound per case (Algorithm 2)


@dataclass(frozen=True)
class StudyConfig:
    """What every case is solved with (one NLP per strategy, built once per worker)."""

    ship: str = "A"
    port: str | None = None  # built-in name or port file; None: the pond, paper's starts
    berth: str | None = None  # berth of ``port`` (None: its only berth)
    n_segments: int = 30
    max_solve_time: float = 60.0
    max_iter: int = 800
    #: recomputations after the first attempt (None: 3 for approach starts, as the paper's
    #: study; every strategy for hard starts)
    retries: int | None = None
    #: recomputations, in order (None: DEFAULT_STRATEGIES, or HARD_STRATEGIES for hard starts)
    strategies: tuple[str, ...] | None = None
    #: "approach" (the paper's starts, or route-based ones in a port), "hard" (random hard
    #: starts) or "hard_fixed" (the pond's eight; docs/studies.md, "Hard starts").
    starts: str = "approach"
    saturation_profile: str | None = None  # actuator envelope: "paper", "full", ...
    horizon: float | None = None  # longest plan [s]; None: the planner's default
    settings: str = "default"  # solver settings (``problem.SETTINGS``)

    def __post_init__(self) -> None:
        if self.strategies is None:
            hard = self.starts != "approach"
            object.__setattr__(self, "strategies", HARD_STRATEGIES if hard else DEFAULT_STRATEGIES)
        if self.settings not in SETTINGS:
            raise InputError("settings", f"expected one of {', '.join(SETTINGS)}")
        if self.starts not in START_KINDS:
            raise InputError("starts", f"expected one of {', '.join(START_KINDS)}")
        if self.starts == "hard_fixed" and self.port is not None:
            raise InputError("starts", "the fixed hard starts are the pond's; give no --port")
        # a JSON list or the CLI's comma-separated text: a tuple
        object.__setattr__(self, "strategies", check_recomputations(self.strategies, "strategies"))
        if self.retries is None:
            hard = self.starts != "approach"
            object.__setattr__(self, "retries", len(self.strategies) if hard else 3)
        if isinstance(self.retries, bool) or not isinstance(self.retries, int) or self.retries < 0:
            raise InputError("retries", "expected a whole number of recomputations >= 0")
        if len(self.strategies) < self.retries:
            raise InputError(
                "strategies",
                f"{self.retries} recomputations need as many strategies, "
                f"got {len(self.strategies)}",
            )

    def options(self, **kw) -> PlannerOptions:
        """The planner options of every case, with ``kw`` (a recomputation's) replacing
        any of them."""
        base = {
            "n_segments": self.n_segments,
            "max_solve_time": self.max_solve_time,
            "max_iter": self.max_iter,
            "saturation_profile": self.saturation_profile,
            "horizon": self.horizon,
        }
        return settings_options(self.settings, **{**base, **kw})


def multiplier(rng: np.random.Generator) -> np.ndarray:
    """Algorithm 1: the random multiplier vector v_r (heading factor by quadrant)."""
    u = {k: rng.uniform(*r) for k, r in V_RANGES.items()}
    v1, v3 = u["v1"], u["v3"]
    if v1 <= 1.0 and v3 >= 0.0:
        v5 = rng.uniform(0.5, 0.85)
    elif v1 < 1.0 and v3 < 0.0:
        v5 = rng.uniform(1.35, 1.50)
    elif v1 > 1.0 and v3 < 0.0:
        v5 = rng.uniform(1.0, 1.5)
    else:
        v5 = rng.uniform(0.5, 1.0)
    return np.array([v1, u["v2"], v3, u["v4"], v5, u["v6"]])


def study_port(cfg: StudyConfig) -> tuple[Port, DockingPose]:
    """The study's port and docking pose (the pond and its berth when ``cfg.port`` is None;
    InputError naming ``port`` or ``berth``)."""
    if cfg.port is None:
        return default_port(), default_goal()
    key = (cfg.port, cfg.berth)
    if key not in _PORTS:
        port = load_port(cfg.port)
        _PORTS[key] = (port, port.berth(cfg.berth).pose)
    return _PORTS[key]


_PORTS: dict[tuple, tuple[Port, DockingPose]] = {}


def random_case(index: int, seed: int, cfg: StudyConfig | None = None) -> dict:
    """Case ``index`` of the study with ``seed``: start and wind. In the pond (``cfg.port``
    None) the paper's Algorithms 1-3; elsewhere ``starts.route_start`` and Algorithm 3."""
    cfg = cfg or StudyConfig()
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(index + 1)[index])
    model = build_model(cfg.ship)
    if cfg.starts != "approach":
        return _hard_case(index, rng, model, cfg)
    dom = domain_params(model)
    L = model.params["principal"]["L"]
    k = math.sqrt(model.params.froude_ratio)  # speeds of a scaled ship (docs/scaling.md)
    band = SpeedBand()  # PlannerOptions are the reference copy's
    band = replace(band, u_sN=band.u_sN * k)
    if cfg.port is not None:
        port, goal_pose = study_port(cfg)
        wind = _wind(rng, k)
        limits = ActuatorLimits.from_specs(model.params.actuators)
        wind_rad = (wind[0], math.radians(wind[1]))

        def can_stop(x) -> bool:
            return hard_braking(model, limits, port, x, wind_rad)["stops_in_water"]

        x, draws, D = route_start(rng, port, goal_pose, L, dom, band, admissible=can_stop)
        return _record(index, x, draws, D, wind)
    port = default_port()
    g = default_goal()
    goal = np.array([g.x, g.y])
    draws = 0
    while True:
        draws += 1
        if draws > MAX_DRAWS:
            raise RuntimeError(f"case {index}: no admissible start in {MAX_DRAWS} draws")
        x = multiplier(rng) * BASE_STATE
        shape = shapely.Polygon(domain_vertices(dom, x[IX], x[IY], x[IPSI], x[IU], x[IV]))
        D = float(np.hypot(x[IX] - goal[0], x[IY] - goal[1]))
        lo, hi = band.limits(D, L)
        if port.water.contains(shape) and lo <= x[IU] <= hi:
            break
    return _record(index, x, draws, D, _wind(rng))


def _hard_case(index: int, rng: np.random.Generator, model, cfg: StudyConfig) -> dict:
    """Case ``index`` of a hard-start study: one of POND_HARD_STARTS (``hard_fixed``; the
    seed does not matter) or a random ``hard_start`` with wind up to HARD_WIND."""
    k = math.sqrt(model.params.froude_ratio)
    p = model.params["principal"]
    port, goal = study_port(cfg)
    if cfg.starts == "hard_fixed":
        if index >= len(POND_HARD_STARTS):
            raise InputError("n", f"there are {len(POND_HARD_STARTS)} fixed hard starts")
        x0, y0, psi_deg, ws, wd = POND_HARD_STARTS[index]  # places in the pond
        x = np.array([x0, 0.0, y0, 0.0, math.radians(psi_deg), 0.0])
        D = float(np.hypot(x[IX] - goal.x, x[IY] - goal.y))
        return _record(index, x, 0, D, (ws, wd))
    wind = (float(rng.uniform(0.0, HARD_WIND)) * k, float(rng.uniform(0.0, 360.0)))
    x, draws, D = hard_start(rng, port, goal, p["L"], p["B"], k)
    return _record(index, x, draws, D, wind)


def _wind(rng: np.random.Generator, scale: float = 1.0) -> tuple[float, float]:
    """Algorithm 3: (speed uniform in [0, 1] m/s times ``scale`` (sqrt of a scaled ship's
    Froude ratio, docs/scaling.md), direction uniform in [0, 360) deg)."""
    wind_dir_deg = float(rng.uniform(0.0, 360.0))
    return float(rng.uniform(0.0, 1.0)) * scale, wind_dir_deg


def _record(index: int, x, draws: int, D: float, wind: tuple[float, float]) -> dict:
    """The case record: start, its draws, distance D [m] and wind (m/s, deg)."""
    wind_speed, wind_dir_deg = wind
    return {
        "case": index,
        "start": [float(v) for v in x],
        "wind_speed": wind_speed,
        "wind_direction_deg": wind_dir_deg,
        "draws": draws,
        "distance": D,
    }


# -- solving one case (runs in a worker process) ----------------------------------------
_PLANNERS: dict[tuple, Planner] = {}


def _planner(cfg: StudyConfig) -> Planner:
    """The study's planner (built once per worker; its recomputations' planners are its
    ``variant`` s)."""
    key = (
        cfg.ship,
        cfg.port,
        cfg.berth,
        cfg.n_segments,
        cfg.max_solve_time,
        cfg.max_iter,
        cfg.saturation_profile,
        cfg.horizon,
        cfg.settings,
    )
    if key not in _PLANNERS:
        port, goal = study_port(cfg)
        _PLANNERS[key] = Planner(cfg.ship, port=port, options=cfg.options(), goal=goal)
    return _PLANNERS[key]


def _attempt_record(strategy: str, res, elapsed: float) -> dict:
    return {
        "strategy": strategy,
        "status": res.status,
        "feasible": res.ok,
        "solve_time": round(elapsed, 3),
        "iterations": res.iterations,
        "tf": res.tf,
        "reason": res.reason,
    }


def _request(planner: Planner, case: dict):
    return planner.request(
        case["start"], case["wind_speed"], math.radians(case["wind_direction_deg"])
    )


def braking_check(cfg: StudyConfig, case: dict, duration: float = 120.0) -> dict:
    """Can the start be saved at all? ``hard_braking`` from the case's start in its wind."""
    pl = _planner(cfg)
    wind = (case["wind_speed"], math.radians(case["wind_direction_deg"]))
    return hard_braking(pl.model, pl.limits, pl.port, case["start"], wind, duration)


def hard_braking(model, limits, port: Port, start, wind, duration: float = 120.0) -> dict:
    """Brake as hard as the saturation allows (ship A: both VecTwin blades outboard; ship
    B: full astern) from ``start`` (lab order) in the frozen ``wind`` (m/s, rad) and see
    whether the hull stays in the water until the surge speed is below 0.02 m/s: a dict
    with ``stops_in_water``, ``stop_time`` [s] and ``stop_distance`` [m]."""
    names = limits.names
    a = limits.neutral()
    if "delta_stbd" in names:
        i_s, i_p = names.index("delta_stbd"), names.index("delta_port")
        c = min(limits.hi[i_s], -limits.lo[i_p])
        a[i_s], a[i_p] = c, -c
    elif "n_prop" in names:
        a[names.index("n_prop")] = limits.lo[names.index("n_prop")]
    dt = 0.25
    n = int(duration / dt)
    sim = simulate(model, start, default_actuators(limits), np.tile(a, (n, 1)), dt, wind)
    X = sim.states
    stopped = np.abs(X[:, IU]) < 0.02
    stop = int(np.argmax(stopped)) if np.any(stopped) else n
    p = model.params["principal"]
    inside = all(
        port.water.contains(
            shapely.Polygon(ship_outline(X[k, IX], X[k, IY], X[k, IPSI], p["L"], p["B"]))
        )
        for k in range(0, stop + 1, 4)
    )
    return {
        "stops_in_water": bool(inside),
        "stop_time": float(stop * dt),
        "stop_distance": float(np.hypot(X[stop, IX] - X[0, IX], X[stop, IY] - X[0, IY])),
    }


def _attempt(cfg: StudyConfig, strategy: str | None, case: dict):
    """One attempt: the cold plan (strategy None) or the recomputation ``strategy``
    (``recovery.recompute``)."""
    pl = _planner(cfg)
    req = _request(pl, case)
    return pl.plan(req) if strategy is None else recompute(pl, req, strategy)


def solve_case(case: dict, cfg: StudyConfig) -> dict:
    """All attempts of one case: the cold plan, then the recomputation strategies until one
    is feasible. Returns a JSON-able record including the final plan."""
    import time

    attempts, plan = [], None
    runs = [("linear_guess", None), *[(s, s) for s in cfg.strategies[: cfg.retries]]]
    for label, strategy in runs:
        t0 = time.perf_counter()
        try:
            res = _attempt(cfg, strategy, case)
        except Exception as exc:  # a bug must not end a 200-case study: record it
            attempts.append(
                {
                    "strategy": label,
                    "status": "error",
                    "feasible": False,
                    "solve_time": round(time.perf_counter() - t0, 3),
                    "iterations": 0,
                    "tf": None,
                    "reason": f"error: {type(exc).__name__}: {exc}",
                }
            )
            continue
        attempts.append(_attempt_record(label, res, time.perf_counter() - t0))
        if res.trajectory is not None:
            plan = to_plan_dict(res.trajectory)
        if res.ok:
            break
    ok = attempts[-1]["feasible"]
    record = {
        **case,
        "feasible": ok,
        "attempt": len(attempts) - 1 if ok else None,
        "strategy": attempts[-1]["strategy"] if ok else None,
        "attempts": attempts,
        "plan": plan,
    }
    if not ok:
        record["explanation"] = {"binding": attempts[-1]["reason"], **braking_check(cfg, case)}
    return record


def config_dict(cfg: StudyConfig) -> dict:
    """The config as JSON has it (the strategies a list), so reports compare."""
    return {**asdict(cfg), "strategies": list(cfg.strategies)}
