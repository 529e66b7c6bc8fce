"""The planner: problem + transcription + solver + verification behind one call.

``Planner`` builds the NLP once per (ship, port, options); each :meth:`Planner.plan` call
only computes the route/corridor, the initial guess (linear, or the previous plan shifted
to the request time) and the parameters, solves with a time bound, verifies the result and
returns a Plan dictionary (``berth_msgs_json`` Plan layout). Bad requests never raise: they
come back with status ``rejected`` and the reason.
"""

from __future__ import annotations

import math
import time
import uuid
from dataclasses import dataclass, field

import numpy as np
import shapely

from .actuators import ActuatorLimits
from .corridor import assign_regions, corridor, shortest_route, stacked_halfplanes
from .domain import DomainParams, domain_vertices
from .errors import InputError
from .guess import (
    Guess,
    linear_guess,
    shifted_guess,
    surge_balanced_actuators,
    turn_then_straight,
)
from .port import DockingPose, Port, default_goal, default_port, ship_outline
from .problem import (
    BAND_MARGIN,
    BAND_RECOVERY_TIME,
    DOMAIN_RECOVERY_HOLD,
    DOMAIN_RECOVERY_SLACK,
    DOMAIN_RECOVERY_TIME,
    PlannerOptions,
    PlanRequest,
    band_allowance,
    check_request,
    domain_allowance,
)
from .ships.model import IPSI, IU, IV, IX, IY, STATE_NAMES, build_model
from .transcription import Transcription
from .verify import Checks, open_loop_drifts, verify

CORRIDOR_SPACING = 4.0  # m between corridor seeds along the route
ROUTE_MARGIN = 1.0  # m kept from land by the guide route (about the domain's half-width)
GUESS_TURN_RADIUS = 6.0  # m, turning radius of the guessed path (ship A turns at ~4 m)
#: A warm start keeps the previous corridor while its guess fits it to this [m].
CORRIDOR_REUSE_TOL = 0.02
#: Early stop (PlannerOptions.early_stop): (window [iterations], relative objective decrease
#: over the window below which the objective counts as settled, minimum iterations), for
#: cold and warm solves (decisions.md, "Early stop").
EARLY_STOP_COLD = (30, 5e-4, 40)  # plateaus (decisions.md, "Early stop")
EARLY_STOP_WARM = (5, 1e-3, 3)


@dataclass
class PlanResult:
    """What :meth:`Planner.plan` returns. ``plan`` is the Plan dict (None when rejected)."""

    status: str
    reason: str
    plan: dict | None = None
    checks: Checks | None = None
    solve_time: float = 0.0
    iterations: int = 0
    tf: float | None = None
    stats: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status in ("optimal", "feasible")


@dataclass
class _Solution:
    t: np.ndarray
    X: np.ndarray
    A: np.ndarray
    stamp: float
    regions: list | None = None  # the corridor it was solved in


def domain_params(model) -> DomainParams:
    p = model.params
    return DomainParams(
        L=p["principal"]["L"], B=p["principal"]["B"], lam=p["domain"]["lambda"], W=p["domain"]["W"]
    )


class Planner:
    """Online berthing planner for one ship in one port with fixed options."""

    def __init__(
        self,
        ship: str = "A",
        port: Port | None = None,
        options: PlannerOptions | None = None,
        goal: DockingPose | None = None,
        mismatch: dict | None = None,
    ) -> None:
        self.options = (options or PlannerOptions()).validated()
        self.model = build_model(ship, self.options.saturation_profile, mismatch)
        self.limits = ActuatorLimits.from_specs(self.model.params.actuators)
        self.port = port or default_port()
        self.goal = goal or default_goal()
        self.dom = domain_params(self.model)
        self.L = self.model.params["principal"]["L"]
        self.B = self.model.params["principal"]["B"]
        self._tr: Transcription | None = None
        self.last: _Solution | None = None
        self.last_valid_plan: dict | None = None
        self.build_time = 0.0

    # -- set-up -------------------------------------------------------------------------
    @property
    def transcription(self) -> Transcription:
        if self._tr is None:
            t0 = time.perf_counter()
            w = self.port.water
            rings = [np.asarray(w.exterior.coords)] + [np.asarray(h.coords) for h in w.interiors]
            self._tr = Transcription(self.model, self.limits, self.dom, self.options, rings)
            self._tr.solver(warm=False)
            self.build_time = time.perf_counter() - t0
        return self._tr

    def prepare(self) -> float:
        """Build the NLP and both solvers now (the slow part); returns seconds taken."""
        t0 = time.perf_counter()
        self.transcription.solver(warm=True)
        return time.perf_counter() - t0

    def request(
        self,
        start,
        wind_speed: float = 0.0,
        wind_direction: float = 0.0,
        stamp: float = 0.0,
        goal: DockingPose | None = None,
        start_actuators=None,
    ) -> PlanRequest:
        return PlanRequest(
            tuple(float(s) for s in start),
            goal or self.goal,
            wind_speed,
            wind_direction,
            stamp,
            None if start_actuators is None else tuple(start_actuators),
        )

    # -- checks of the request ------------------------------------------------------------
    def _check(self, req: PlanRequest) -> None:
        check_request(req, self.model.n_act)
        s = req.start
        hull = shapely.Polygon(ship_outline(s[IX], s[IY], s[IPSI], self.L, self.B))
        if not self.port.water.contains(hull):
            raise InputError(
                "start",
                f"the ship at x={s[IX]:.2f}, y={s[IY]:.2f} m is not inside the port's water",
            )
        g = req.goal
        dom = shapely.Polygon(domain_vertices(self.dom, g.x, g.y, g.psi, 0.0, 0.0))
        if not self.port.water.contains(dom):
            raise InputError(
                "goal",
                f"the ship domain at the docking pose x={g.x:.2f}, "
                f"y={g.y:.2f} m is not inside the port's water",
            )
        if abs(s[IU]) > 1.5 or abs(s[IV]) > 1.0 or abs(s[5]) > 0.5:
            raise InputError(
                "start",
                "speed outside the low-speed model's range "
                "(|u| <= 1.5 m/s, |v| <= 1 m/s, |r| <= 0.5 rad/s)",
            )

    # -- the call ---------------------------------------------------------------------
    def plan(
        self,
        req: PlanRequest,
        warm: bool | None = None,
        previous: dict | None = None,
        time_budget: float | None = None,
    ) -> PlanResult:
        """Plan from ``req``. ``warm``: None = warm-start when a previous solution exists;
        ``previous``: a Plan dict to warm-start from (e.g. read from a file);
        ``time_budget`` [s]: a tighter wall-time bound than ``max_solve_time`` for this
        call (e.g. an online replan while the ship follows its current plan)."""
        try:
            self._check(req)
        except InputError as exc:
            return PlanResult("rejected", str(exc))
        t_start = time.perf_counter()
        tr = self.transcription
        o = self.options
        N = o.n_segments
        a0 = self._start_actuators(req)
        tf_hi = min(o.tf_max, o.max_rk4_step * N * o.rk4_substeps)
        tf_bounds = (o.tf_min, tf_hi)
        route = self._route(req)
        guess = None
        prev = self._previous(previous)
        if (warm is None or warm) and prev is not None:
            guess = shifted_guess(
                prev.t, prev.X, prev.A, req.stamp - prev.stamp, req, a0, tf_bounds
            )
            # a plan handed in (a file, another problem's solution in a homotopy) may be
            # far from this problem's solution: the cold solver, started from it
            guess.warm = previous is None
        if guess is None:
            guess = linear_guess(
                req,
                route,
                N,
                self._neutral(a0),
                o.speed_band,
                self.L,
                tf_bounds,
                0.5 * o.goal_tolerance.position,
            )
            guess.A = surge_balanced_actuators(
                self.model, self.limits, guess.X, guess.tf, (req.wind_speed, req.wind_direction)
            )
            guess.A[:, 0] = a0
        regions = assignment = None
        if o.collision_avoidance and o.collision_formulation == "support":
            regions, assignment = self._corridor(guess, route, prev)
        result = None
        # one bound for the whole call, the corridor re-assignment included
        budget = (
            o.max_solve_time
            if time_budget is None
            else min(o.max_solve_time, max(time_budget, 0.0))
        )
        deadline = t_start + budget
        for attempt in range(2):
            P = self._parameters(req, guess, regions, assignment)
            assignment = None  # a retry re-assigns along the failed iterate
            excess = self._domain_excess(req, P, float(np.clip(guess.tf, *tf_bounds)))
            V, stats = self._solve(req, guess, P, a0, tf_bounds, deadline, excess)
            X, A, tf = tr.layout.unpack(V, tr.a_scale)
            result = self._finish(req, X, A, tf, V, P, stats, guess.init, t_start, excess, regions)
            out_of_time = time.perf_counter() > deadline - 0.1 * budget
            if result.ok or regions is None or attempt == 1 or out_of_time:
                break
            # re-assign the corridor regions along the failed iterate and try once more
            guess = Guess(X, A, tf, guess.init + "+reassign", warm=True)
        return result

    # -- helpers --------------------------------------------------------------------------
    def _corridor(self, guess: Guess, route: np.ndarray, prev: _Solution | None):
        """Convex free regions along the path the guess follows, and the guess's samples'
        region assignment (None: assign later). A warm start keeps the previous plan's
        corridor while the shifted guess still fits it (every sample's domain within
        CORRIDOR_REUSE_TOL of its region): growing a corridor costs ~60 ms."""
        o = self.options
        shifted = guess.init == "previous"  # a previous plan (ours or handed in)
        if shifted and prev is not None and prev.regions is not None:
            idx, fit = self._assign(prev.regions, guess)
            if fit <= CORRIDOR_REUSE_TOL:
                return prev.regions, idx
        path = self._guess_path(guess, route) if shifted else route
        return corridor(
            self.port, path, CORRIDOR_SPACING, max_halfplanes=o.halfplanes, aspect=o.corridor_aspect
        ), None

    def _assign(self, regions, guess: Guess) -> tuple[list[int], float]:
        """Region of each collision sample of the guess (monotone along the corridor) and
        the worst excess [m] of a sample's domain over its region (the start excluded)."""
        tr = self.transcription
        ts = np.linspace(0.0, guess.tf, tr.S)
        tk = np.linspace(0.0, guess.tf, tr.N + 1)
        Xs = [np.interp(ts, tk, guess.X[i]) for i in range(6)]
        shapes = domain_vertices(self.dom, Xs[IX], Xs[IY], Xs[IPSI], Xs[IU], Xs[IV])
        idx = assign_regions(regions, shapes, pin_ends=False)
        ia = np.asarray(idx)
        fit = max(
            float(np.max(regions[i].signed_distance(shapes[1:][ia[1:] == i])))
            for i in np.unique(ia[1:])
        )
        return idx, fit

    def _guess_path(self, guess: Guess, route: np.ndarray) -> np.ndarray:
        """The guess's knot positions as a polyline, or the route where it leaves the water."""
        path = np.column_stack([guess.X[IX], guess.X[IY]])
        keep = np.concatenate([[True], np.hypot(*np.diff(path, axis=0).T) > 0.05])
        path = path[keep]
        if len(path) < 2 or not self.port.water.contains(shapely.LineString(path)):
            return route
        return path

    def _route(self, req: PlanRequest) -> np.ndarray:
        """Guide route: turn from the start heading toward the shortest water route, then
        follow it (falls back to the shortest route where the turn would leave the water)."""
        p = np.array([req.start[IX], req.start[IY]])
        g = np.array([req.goal.x, req.goal.y])
        route = shortest_route(self.port, p, g, margin=ROUTE_MARGIN)
        arc = turn_then_straight(p, req.start[IPSI], route[1], GUESS_TURN_RADIUS)
        if arc is None:
            return route
        arc = arc[:-1]
        path = shapely.LineString(arc).buffer(0.5 * self.B)
        if not self.port.water.contains(path):
            return route
        rest = shortest_route(self.port, arc[-1], g, margin=ROUTE_MARGIN)
        return np.vstack([arc, rest[1:]])

    def _neutral(self, a0: np.ndarray) -> np.ndarray:
        n = self.limits.neutral()
        if (
            "n_prop" in self.limits.names
            and self.limits.fixed[self.limits.names.index("n_prop")] is None
        ):
            n[self.limits.names.index("n_prop")] = (
                0.5 * self.limits.hi[self.limits.names.index("n_prop")]
            )
        return n

    def _start_actuators(self, req: PlanRequest) -> np.ndarray:
        if req.start_actuators is None:
            a0 = self._neutral(self.limits.neutral())
        else:
            a0 = np.array(req.start_actuators, dtype=float)
        a0 = np.clip(a0, self.limits.lo, self.limits.hi)
        for i, f in enumerate(self.limits.fixed):
            if f is not None:
                a0[i] = f
        return a0

    def _previous(self, plan: dict | None) -> _Solution | None:
        if plan is None:
            return self.last
        try:
            t = np.asarray(plan["t"], float)
            X = np.stack([np.asarray(plan["states"][n], float) for n in STATE_NAMES])
            A = np.stack([np.asarray(plan["actuators"][n], float) for n in self.limits.names])
            if X.shape[1] != self.options.n_segments + 1 or A.shape[1] != X.shape[1]:
                return None
            return _Solution(t, X, A, float(plan.get("stamp", 0.0)))
        except (KeyError, TypeError, ValueError):
            return None

    def _parameters(
        self, req: PlanRequest, guess: Guess, regions, assignment: list[int] | None = None
    ) -> np.ndarray:
        """NLP parameters: goal, wind, and each collision sample's half-planes (its region
        from ``assignment``, or assigned along the guess here)."""
        tr = self.transcription
        m, S = tr.m, tr.S
        if regions is not None:
            idx = assignment if assignment is not None else self._assign(regions, guess)[0]
            Ahp, bhp = stacked_halfplanes(regions, idx, m)  # (S, m, 2), (S, m)
            Ahp, bhp = Ahp.copy(), bhp.copy()
            Ahp[0] = [1.0, 0.0]  # the start is data: no constraint on it
            bhp[0] = 1e5
        else:
            Ahp = np.tile(np.array([1.0, 0.0]), (S, m, 1))
            bhp = np.full((S, m), 1e5)
        Amat = np.concatenate([Ahp[s] for s in range(S)], axis=1)  # (m, 2S)
        g = req.goal
        # the terminal heading constraint is linear: put the goal on the guess's branch
        psi_goal = g.psi + 2 * np.pi * np.round((guess.X[IPSI, -1] - g.psi) / (2 * np.pi))
        head = [g.x, g.y, psi_goal, req.wind_speed, req.wind_direction]
        return np.concatenate([head, Amat.ravel(order="F"), bhp.ravel()])

    def _domain_excess(self, req: PlanRequest, P: np.ndarray, tf: float) -> float:
        """How far [m] the start's ship domain reaches past the free regions of the
        collision samples of the first DOMAIN_RECOVERY_HOLD s (of a plan lasting ``tf``;
        0 when inside): the recovery allowance of this request."""
        tr = self.transcription
        if tr.domain_f is None:
            return 0.0
        m, S = tr.m, tr.S
        Amat = P[5 : 5 + 2 * S * m].reshape((m, 2 * S), order="F")
        b = P[5 + 2 * S * m :].reshape((m, S), order="F")
        n = int(np.clip(DOMAIN_RECOVERY_HOLD / (tf / (S - 1)), 1, S - 1))
        x0 = np.array(req.start)
        g = [
            np.asarray(tr.domain_f(x0, Amat[:, 2 * s : 2 * s + 2], b[:, s])).ravel()
            for s in range(1, n + 1)
        ]
        return max(float(np.max(g)), 0.0)

    def _bounds(self, req: PlanRequest, a0: np.ndarray, tf_bounds) -> tuple:
        tr = self.transcription
        N = tr.N
        x0 = np.array(req.start)
        xmin, ymin, xmax, ymax = self.port.water.bounds
        lo = np.array([xmin - 5, -0.3, ymin - 5, -0.5, x0[IPSI] - 4 * np.pi, -0.3])
        hi = np.array([xmax + 5, 1.5, ymax + 5, 0.5, x0[IPSI] + 4 * np.pi, 0.3])
        Xlo = np.tile(lo[:, None], (1, N + 1))
        Xhi = np.tile(hi[:, None], (1, N + 1))
        Xlo[:, 0] = Xhi[:, 0] = x0
        tol = self.options.goal_tolerance
        for i, v in ((IU, tol.speed), (IV, tol.speed), (5, tol.yaw_rate)):
            Xlo[i, N], Xhi[i, N] = -v, v
        Alo = np.tile(self.limits.lo[:, None], (1, N + 1))
        Ahi = np.tile(self.limits.hi[:, None], (1, N + 1))
        for i, f in enumerate(self.limits.fixed):
            if f is not None:
                Alo[i], Ahi[i] = f, f
        Alo[:, 0] = Ahi[:, 0] = a0
        lbx = tr.layout.pack(Xlo, Alo, tf_bounds[0], tr.a_scale)
        ubx = tr.layout.pack(Xhi, Ahi, tf_bounds[1], tr.a_scale)
        return lbx, ubx

    def _solve(
        self, req, guess: Guess, P, a0, tf_bounds, deadline: float = math.inf, excess: float = 0.0
    ):
        tr = self.transcription
        o = self.options
        lbx, ubx = self._bounds(req, a0, tf_bounds)
        x0 = tr.layout.pack(guess.X, guess.A, float(np.clip(guess.tf, *tf_bounds)), tr.a_scale)
        x0 = np.clip(x0, lbx, ubx)
        warm = guess.warm
        solver = tr.solver(warm=warm)
        ubg = self._ubg(req, float(np.clip(guess.tf, *tf_bounds)), guess.X, excess)
        args = {"x0": x0, "p": P, "lbx": lbx, "ubx": ubx, "lbg": tr.lbg, "ubg": ubg}
        accepted: list = []

        def accept(x: np.ndarray) -> bool:
            X, A, tf = tr.layout.unpack(x, tr.a_scale)
            ch = self._verify(
                req, np.linspace(0.0, tf, o.n_segments + 1), X, A, excess, drifts=False
            )
            accepted[:] = [x.copy(), ch]
            return ch.passed

        window, tol, min_iter = EARLY_STOP_WARM if warm else EARLY_STOP_COLD
        tr.monitor.arm(
            deadline,
            accept if o.early_stop else None,
            tr.lbg,
            ubg,
            tf_bounds[1],
            window=window,
            tol=tol,
            min_iter=min_iter,
            tf_ref=guess.tf if guess.init.startswith("previous") else math.inf,
        )
        t0 = time.perf_counter()
        sol = solver(**args)
        stats = dict(solver.stats())
        stats["wall"] = time.perf_counter() - t0
        stats["warm"] = warm
        stats["monitor"] = tr.monitor.reason
        V = np.asarray(sol["x"]).ravel()
        if tr.monitor.reason == "settled" and accepted and np.array_equal(accepted[0], V):
            stats["checks"] = accepted[1]  # verified in the callback: not again
        return V, stats

    def _verify(
        self,
        req,
        t: np.ndarray,
        X: np.ndarray,
        A: np.ndarray,
        excess: float = 0.0,
        drifts: bool = True,
    ) -> Checks:
        o = self.options
        return verify(
            self.model,
            self.limits,
            self.port,
            self.dom,
            o.speed_band,
            o.goal_tolerance,
            req,
            t,
            X,
            A,
            o.collision_avoidance,
            excess,
            drifts,
        )

    def _ubg(self, req, tf: float, X: np.ndarray, excess: float = 0.0) -> np.ndarray:
        """Upper constraint bounds of this request: the band's upper limit lowered by the
        planning margin (a fraction of the limit along the trajectory X (6, N+1) over
        [0, tf], the guess or the solution); both limits relaxed near the start when the
        ship starts outside the band; the ship domain allowed ``excess`` [m] past the water
        near the start (``domain_allowance``) when the start's domain is already past it."""
        tr = self.transcription
        ubg = tr.ubg.copy()
        if excess > 0.0 and "collision" in tr.g_index:
            a, b = tr.g_index["collision"]
            ts = tf * np.arange(tr.S) / (tr.S - 1)  # sample-major, m half-planes each
            ubg[a:b] = np.repeat(domain_allowance(excess, ts), tr.m)
        band = self.options.speed_band
        if "speed_band" not in tr.g_index:
            return ubg
        a, _ = tr.g_index["speed_band"]
        s, g = req.start, req.goal
        lo0, hi0 = band.limits(math.hypot(s[IX] - g.x, s[IY] - g.y), self.L)
        t = tf * np.arange(1, tr.S) / (tr.S - 1)  # times of the band samples
        tk = np.linspace(0.0, tf, X.shape[1])
        D = np.hypot(np.interp(t, tk, X[IX]) - g.x, np.interp(t, tk, X[IY]) - g.y)
        margin = BAND_MARGIN * band.limits(D, self.L)[1]
        ubg[a : a + 2 * (tr.S - 1) : 2] = 10.0 * band_allowance(s[IU] - hi0, t, margin)
        ubg[a + 1 : a + 2 * (tr.S - 1) : 2] = 10.0 * band_allowance(lo0 - s[IU], t)
        return ubg

    def _violations(self, V, P, ubg) -> dict[str, float]:
        tr = self.transcription
        g = np.asarray(tr.g_fn(V, P)).ravel()
        out = {}
        for name, (a, b) in tr.g_index.items():
            v = np.maximum(g[a:b] - ubg[a:b], tr.lbg[a:b] - g[a:b])
            out[name] = float(np.max(v)) if v.size else 0.0
        return out

    def _finish(
        self,
        req,
        X,
        A,
        tf,
        V,
        P,
        stats,
        init,
        t_start,
        excess: float = 0.0,
        regions: list | None = None,
    ) -> PlanResult:
        o = self.options
        N = o.n_segments
        t = np.linspace(0.0, tf, N + 1)
        ret = stats.get("return_status", "unknown")
        if ret == "User_Requested_Stop" and stats.get("monitor") == "deadline":
            ret = "Maximum_Wall_Time_Exceeded"  # max_solve_time of the whole call
        elif ret == "User_Requested_Stop" and stats.get("monitor") == "settled":
            ret = "Stopped_Early_Objective_Settled"
        iters = int(stats.get("iter_count", 0))
        checks = stats.get("checks")
        if checks is None:
            checks = self._verify(req, t, X, A, excess)
        else:  # verified during the solve, without the (reported-only) drifts
            checks.open_loop_drift, checks.open_loop_drift_lagged = open_loop_drifts(
                self.model, self.limits, req, t, X, A
            )
        viol = self._violations(V, P, self._ubg(req, tf, X, excess))
        worst = max(viol, key=viol.get)
        if ret == "Solve_Succeeded" and checks.passed:
            status, reason = "optimal", "converged; verification passed"
        elif checks.passed and ret == "Stopped_Early_Objective_Settled":
            status, reason = (
                "feasible",
                ("stopped early: verified iterate, objective settled; verification passed"),
            )
        elif checks.passed and ret in (
            "Solved_To_Acceptable_Level",
            "Maximum_Wall_Time_Exceeded",
            "Maximum_Iterations_Exceeded",
            "Search_Direction_Becomes_Too_Small",
        ):
            status, reason = "feasible", f"{ret}; the iterate passed verification"
        elif ret in ("Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility"):
            status = "infeasible"
            reason = f"{ret}; most violated constraint: {worst} ({viol[worst]:.3g})"
        else:
            status = "infeasible" if ret.startswith("Solve") else "failed"
            why = "; ".join(checks.failures()) or ret
            reason = f"{ret}; {why}; most violated constraint: {worst} ({viol[worst]:.3g})"
        solve_time = time.perf_counter() - t_start
        plan = self._plan_dict(
            req, t, X, A, tf, status, reason, checks, iters, solve_time, viol[worst], init, excess
        )
        res = PlanResult(
            status,
            reason,
            plan,
            checks,
            solve_time,
            iters,
            tf,
            {
                "return_status": ret,
                "violations": viol,
                "init": init,
                "nlp_time": stats.get("wall", 0.0),
                "warm": stats.get("warm"),
            },
        )
        if res.ok:
            self.last = _Solution(t, X, A, req.stamp, regions)
            self.last_valid_plan = plan
        return res

    def _plan_dict(
        self,
        req,
        t,
        X,
        A,
        tf,
        status,
        reason,
        checks,
        iters,
        solve_time,
        max_violation,
        init,
        excess: float = 0.0,
    ) -> dict:
        o = self.options
        names = self.limits.names
        g = req.goal
        band = o.speed_band
        problem = {
            "ship": {
                "name": self.model.name,
                "L": self.L,
                "B": self.B,
                "source": self.model.params.source,
            },
            "port": {"name": self.port.name, "source": self.port.source},
            "start": dict(zip(STATE_NAMES, map(float, req.start), strict=True)),
            "goal": {"x": g.x, "y": g.y, "psi": g.psi, "u": 0.0, "v": 0.0, "r": 0.0},
            "goal_tolerance": {
                "position": o.goal_tolerance.position,
                "heading": o.goal_tolerance.heading,
                "speed": o.goal_tolerance.speed,
                "yaw_rate": o.goal_tolerance.yaw_rate,
            },
            "wind": {"speed": req.wind_speed, "direction": req.wind_direction},
            "speed_band": {
                "enabled": band.enabled,
                "u_sN": band.u_sN,
                "lower": list(band.lower),
                "upper": list(band.upper),
                "distance": "euclidean distance of midship to the goal point",
                "d": "D / L",
                "planning_margin_fraction": BAND_MARGIN,
                "recovery_time": BAND_RECOVERY_TIME,
                "recovery": "a start outside the band may return to it linearly "
                "over recovery_time [s]",
            },
            "ship_domain": {
                "lambda": self.dom.lam,
                "W": self.dom.W,
                "U_min": self.dom.U_min,
                "U_max": self.dom.U_max,
                "n_vertices": self.dom.n_vertices,
                "recovery": {
                    "excess0": excess,
                    "hold": DOMAIN_RECOVERY_HOLD,
                    "time": DOMAIN_RECOVERY_TIME,
                    "slack": DOMAIN_RECOVERY_SLACK,
                    "rule": "when excess0 > 0 the domain may reach past "
                    "the water by excess0 + slack [m] until hold"
                    " [s], then linearly less, 0 at time [s]",
                },
            },
            "actuator_limits": {
                n: {
                    "min": float(self.limits.lo[i]),
                    "max": float(self.limits.hi[i]),
                    "rate": float(self.limits.plan_rate[i]),
                }
                for i, n in enumerate(names)
            },
            "options": {
                "objective": o.objective,
                "n_segments": o.n_segments,
                "rk4_substeps": o.rk4_substeps,
                "solver": o.solver,
                "speed_limit": band.enabled,
                "collision_avoidance": o.collision_avoidance,
                "max_solve_time": o.max_solve_time,
                "terminal_hold": self.transcription.terminal_hold,
                "early_stop": o.early_stop,
                "collision_formulation": o.collision_formulation,
                "hessian": o.hessian,
                "saturation_profile": self.model.params.saturation_profile,
            },
        }
        return {
            "schema": "berth_msgs_json/Plan/1",
            "plan_id": uuid.uuid4().hex[:12],
            "stamp": float(req.stamp),
            "frame": "mmg_earth",
            "ship": self.model.name,
            "status": status,
            "message": reason,
            "wind": {"speed": req.wind_speed, "direction": req.wind_direction},
            "t": t.tolist(),
            "states": {n: X[i].tolist() for i, n in enumerate(STATE_NAMES)},
            "commands": {n: A[i, 1:].tolist() for i, n in enumerate(names)},
            "actuators": {n: A[i].tolist() for i, n in enumerate(names)},
            "tf": float(tf),
            "solver": {
                "name": o.solver,
                "iterations": iters,
                "solve_time": solve_time,
                "max_violation": max(max_violation, 0.0),
                "init": init,
            },
            "checks": _jsonable(checks.to_dict()),
            "problem": problem,
        }


def _jsonable(d):
    if isinstance(d, dict):
        return {k: _jsonable(v) for k, v in d.items()}
    if isinstance(d, float) and not math.isfinite(d):
        return None
    return d
