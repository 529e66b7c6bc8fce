"""Options that shape the NLP: one NLP is built per (ship, port, options).

See docs/nlp.md for what each option does to the formulation.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..errors import InputError

OBJECTIVES = ("min_time", "paper")
#: NLP solver backends (``solvers/``): IPOPT, and SciPy SLSQP (the benchmark baseline).
SOLVERS = ("ipopt", "slsqp")
CODEGEN = ("auto", "off")
#: Collision formulations: "support" (the planner's: domain inside convex free regions),
#: "winding" (the paper's literal winding-number test at the knots, as an inequality: a
#: benchmark baseline).
COLLISION_FORMULATIONS = ("support", "winding")
#: IPOPT's Hessian of the Lagrangian: L-BFGS (default, measured faster and more robust,
#: decisions.md "Hessian") or the exact one through CasADi's second-order AD.
HESSIANS = ("limited-memory", "exact")
#: When a warm solve (a replan from the planner's own plan) stops early (docs/nlp.md,
#: "Warm start"): "verified", at its first iterate, from the shifted plan on, that passes
#: verification within the early stop's tf caps, settled or not (tried at every iterate
#: whose violation is below ``solvers.monitor.EARLY_STOP_VIOLATION_WARM``); or "settled",
#: once the objective settled or the iterate is nearly stationary (the cold solves'
#: tests, with a shorter window).
WARM_STOPS = ("verified", "settled")
#: Which plans report the open-loop drifts (``verify.open_loop_drifts``: reported, never
#: judged; ~35 ms a plan): "cold" plans only (a replan from the planner's own plan reports
#: them as unknown), "always", or "never".
DRIFT_REPORTS = ("cold", "always", "never")
#: Longest step [s] of the verification's re-simulation: the largest spacing of its fine
#: grid (``verify.FINE_DT`` is this value).
MAX_VERIFY_STEP = 0.25


@dataclass(frozen=True)
class SpeedBand:
    """Speed-reduction band after Inoue (paper's table): u_d = c1 d + c2 (1 - exp(-c3 d)),
    with d = D / L (D distance to the berth point, m) and u = u_d * u_sN [m/s].

    u_sN is not given by the paper; 7.5 m/s is the value at which all six case starts and the
    random generator's base state lie inside the band (docs/nlp.md, "Speed band").
    """

    enabled: bool = True
    u_sN: float = 7.5
    lower: tuple[float, float, float] = (1.50e-3, 1.70e-2, 3.78e-1)
    upper: tuple[float, float, float] = (5.06e-3, 2.04e-2, 1.10)

    def limits(self, D, L: float):
        """(u_min, u_max) [m/s] at distance D [m] (numpy or CasADi)."""
        import casadi as ca

        exp = ca.exp if isinstance(D, (ca.SX, ca.MX)) else np.exp
        d = D / L
        lo = self.u_sN * (self.lower[0] * d + self.lower[1] * (1 - exp(-self.lower[2] * d)))
        hi = self.u_sN * (self.upper[0] * d + self.upper[1] * (1 - exp(-self.upper[2] * d)))
        return lo, hi


@dataclass(frozen=True)
class GoalTolerance:
    """Terminal tolerances of a plan: position [m], heading [rad], speeds u, v [m/s], yaw
    rate [rad/s]. They are tighter than the docking acceptance (``acceptance.DOCKING_ACCEPTANCE``)
    so that a ship following the plan under disturbances still docks."""

    position: float = 0.2
    heading: float = 0.04
    speed: float = 0.015
    yaw_rate: float = 0.005


@dataclass(frozen=True)
class PlannerOptions:
    """Options that shape the NLP (a change means a new NLP)."""

    n_segments: int = 30
    rk4_substeps: int = 4
    objective: str = "min_time"
    speed_band: SpeedBand = field(default_factory=SpeedBand)
    collision_avoidance: bool = True
    solver: str = "ipopt"
    max_solve_time: float = 60.0
    max_iter: int = 800
    tf_min: float = 10.0
    tf_max: float = 2000.0
    max_rk4_step: float = 2.5
    #: The longest plan [s], set directly (the tf bound of every solve); None: the
    #: default max_rk4_step N M, stretched for long routes (docs/nlp.md, "Variables and
    #: scaling").
    horizon: float | None = None
    goal_tolerance: GoalTolerance = field(default_factory=GoalTolerance)
    terminal_hold: bool | None = None  # None: on for ships with a bow thruster
    halfplanes: int = 8  # faces per convex free region (decisions.md, "Collision avoidance")
    #: Collision rows per sample: the faces of its region nearest the guess's ship domain
    #: there (all of them when at least ``halfplanes``, the default; fewer is faster but
    #: lost plans in a narrow slip, docs/decisions.md "Collision avoidance").
    sample_faces: int = 8
    corridor_aspect: float = 1.0  # >1: regions grown along the route (corridor.free_region)
    collision_margin: float = 0.0
    saturation_profile: str | None = None
    codegen: str = "auto"  # "auto": compiled C oracles when a C compiler exists; "off": VM
    early_stop: bool = True  # stop at a verified iterate once the objective has settled
    collision_formulation: str = "support"  # or "winding" (the literal baseline)
    hessian: str = "limited-memory"  # or "exact" (HESSIANS)
    #: A cold solve not ok after this many iterations goes on through the band-free
    #: problem (docs/nlp.md, "Staged cold solve"); 0 or >= max_iter: one solve.
    cold_stage_iter: int = 300
    #: A feasible iterate whose scaled dual infeasibility (``solvers.monitor``) is at
    #: most this goes to the verification without waiting for the objective to settle
    #: (docs/nlp.md, "Early stop"); 0: the settled test only.
    early_stop_dual: float = 0.2
    warm_stop: str = "settled"  # WARM_STOPS
    drifts: str = "cold"  # DRIFT_REPORTS
    #: Step [s] of the verification's re-simulation (at most ``verify.FINE_DT``).
    verify_step: float = 0.25
    #: Threads that evaluate the segments (and their Jacobian) in parallel; 1: serially.
    threads: int = 2

    @property
    def collision_faces(self) -> int:
        """Collision rows per sample in the NLP: ``sample_faces``, at most ``halfplanes``."""
        return min(self.sample_faces, self.halfplanes)

    def validated(self) -> PlannerOptions:
        def bad(name: str, why: str) -> InputError:
            return InputError(f"options.{name}", why)

        if not isinstance(self.n_segments, int) or not 2 <= self.n_segments <= 400:
            raise bad("n_segments", "expected an integer in [2, 400]")
        if not isinstance(self.rk4_substeps, int) or not 1 <= self.rk4_substeps <= 20:
            raise bad("rk4_substeps", "expected an integer in [1, 20]")
        if not isinstance(self.halfplanes, int) or not 6 <= self.halfplanes <= 32:
            raise bad(
                "halfplanes",
                "expected an integer in [6, 32] (a region around a "
                "shoreline corner needs up to 6 faces)",
            )
        if not isinstance(self.sample_faces, int) or not 1 <= self.sample_faces <= 32:
            raise bad("sample_faces", "expected an integer in [1, 32]")
        a = self.corridor_aspect
        if not (_finite(a) and 1.0 <= a <= 10.0):
            raise bad(
                "corridor_aspect",
                "expected a number in [1, 10] (axis ratio of the "
                "ellipse that grows the corridor's regions)",
            )
        c = self.cold_stage_iter
        if isinstance(c, bool) or not isinstance(c, int) or c < 0:
            raise bad("cold_stage_iter", "expected an integer >= 0 (0: no stages)")
        if self.objective not in OBJECTIVES:
            raise bad("objective", f"expected one of {', '.join(OBJECTIVES)}")
        if self.codegen not in CODEGEN:
            raise bad("codegen", f"expected one of {', '.join(CODEGEN)}")
        if self.collision_formulation not in COLLISION_FORMULATIONS:
            raise bad(
                "collision_formulation", f"expected one of {', '.join(COLLISION_FORMULATIONS)}"
            )
        if self.hessian not in HESSIANS:
            raise bad("hessian", f"expected one of {', '.join(HESSIANS)}")
        d = self.early_stop_dual
        if not (_finite(d) and d >= 0):
            raise bad("early_stop_dual", "expected a number >= 0 (0: no stationarity test)")
        if not (_finite(self.verify_step) and 0 < self.verify_step <= MAX_VERIFY_STEP):
            raise bad("verify_step", f"expected seconds in (0, {MAX_VERIFY_STEP:g}]")
        th = self.threads
        if isinstance(th, bool) or not isinstance(th, int) or not 1 <= th <= 64:
            raise bad("threads", "expected an integer in [1, 64]")
        if self.warm_stop not in WARM_STOPS:
            raise bad("warm_stop", f"expected one of {', '.join(WARM_STOPS)}")
        if self.drifts not in DRIFT_REPORTS:
            raise bad("drifts", f"expected one of {', '.join(DRIFT_REPORTS)}")
        if self.solver not in SOLVERS:
            raise bad("solver", f"expected one of {', '.join(SOLVERS)}")
        for name in ("max_solve_time", "tf_min", "tf_max", "max_rk4_step"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise bad(name, "expected a positive number")
        if self.tf_min >= self.tf_max:
            raise bad("tf_min", "must be below tf_max")
        h = self.horizon
        if h is not None and not (_finite(h) and self.tf_min < h <= self.tf_max):
            raise bad("horizon", f"expected seconds in ({self.tf_min:g}, {self.tf_max:g}]")
        if not self.speed_band.u_sN > 0:
            raise bad("speed_band.u_sN", "expected a positive speed [m/s]")
        return self

    @property
    def default_horizon(self) -> float:
        """The base bound on tf [s]: ``horizon``, else max_rk4_step N M."""
        if self.horizon is not None:
            return float(self.horizon)
        return self.max_rk4_step * self.n_segments * self.rk4_substeps

    def to_dict(self) -> dict:
        return asdict(self)


#: Named sets of solver settings (fields of PlannerOptions) that ``bench`` and the
#: feasibility study compare: "default" is PlannerOptions' own; "baseline" the settings
#: before the solver-speed work (docs/decisions.md, "Benchmark"): early stop on a
#: settled objective only, verification at 0.1 s with the drifts for every plan,
#: segments serially; "fast_replan" the defaults with warm solves stopped at their first
#: verified iterate; "six_faces" and "four_faces" the defaults with 6 and 4 collision rows
#: per sample (the faces of its region nearest its guess) instead of every face.
SETTINGS = {
    "default": {},
    "baseline": {
        "early_stop_dual": 0.0,
        "verify_step": 0.1,
        "drifts": "always",
        "threads": 1,
    },
    "fast_replan": {"warm_stop": "verified"},
    "six_faces": {"sample_faces": 6},
    "four_faces": {"sample_faces": 4},
}


def settings_options(name: str, **kw) -> PlannerOptions:
    """PlannerOptions(**kw) with the named SETTINGS (InputError naming ``settings``)."""
    if name not in SETTINGS:
        raise InputError("settings", f"expected one of {', '.join(SETTINGS)}")
    return PlannerOptions(**{**SETTINGS[name], **kw}).validated()


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
