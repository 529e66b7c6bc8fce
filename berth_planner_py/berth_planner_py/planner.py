"""The planner: one call from a request to a verified trajectory (docs/architecture.md).

``Planner`` builds the NLP once per (ship, port, options) and orchestrates each
:meth:`Planner.plan`: check the request, route, guess (linear, or a warm start shifted to
the request time), corridor, parameters and bounds (``problem``), solve (a backend of
``solvers``), verify (``verify``), and return a typed :class:`PlanResult`. Bad requests
never raise: they come back with status ``rejected`` and the reason.
"""

from __future__ import annotations

import math
import time
import uuid
from collections import deque
from dataclasses import dataclass, replace
from functools import partial

import numpy as np

from .acceptance import at_berth, in_berth_zone
from .actuators import ActuatorLimits
from .corridor import plan_corridor, sample_assignment, sample_domains, sample_halfplanes
from .domain import DomainParams
from .errors import InputError
from .following import on_plan
from .guess import (
    Guess,
    astern_guess,
    hold_guess,
    linear_guess,
    shifted_guess,
    surge_balanced_actuators,
)
from .port import DockingPose, Port, default_port
from .problem import (
    PlannerOptions,
    PlanRequest,
    check_goal,
    check_in_port,
    check_lost_actuators,
    check_port_scale,
    check_request,
    constraint_upper_bounds,
    default_actuators,
    start_actuators,
    start_domain_excess,
    uses_terminal_hold,
    variable_bounds,
)
from .problem.describe import describe_problem
from .route import ROUTE_MARGIN, guide_route, shortest_route
from .ships.model import IPSI, IX, IY, build_model
from .similarity import Similarity
from .simulate import knot_steps, replay
from .solvers import (
    NlpInstance,
    SolveKind,
    SolveOutcome,
    early_stop_rule,
    first_verified_rule,
    make_backend,
)
from .surge import surge_actuators
from .tracking import equilibrium
from .trajectory import PlanResult, SolverReport, Trajectory, WarmStart
from .transcription import Transcription
from .verify import Checks, open_loop_drifts, verify


def domain_params(model) -> DomainParams:
    """The ship domain of a model's ship; its smoothing speeds [m/s] scale with the square
    root of the ship's Froude ratio (docs/scaling.md)."""
    p = model.params
    k = math.sqrt(p.froude_ratio)
    base = DomainParams(
        L=p["principal"]["L"], B=p["principal"]["B"], lam=p["domain"]["lambda"], W=p["domain"]["W"]
    )
    if k == 1.0:
        return base
    return replace(base, smooth_width=base.smooth_width * k, speed_eps=base.speed_eps * k)


class Planner:
    """Online berthing planner for one ship in one port with fixed options. Its only state
    is the NLP (built once) and the goal (:meth:`set_goal`); warm starts are passed in."""

    def __init__(
        self,
        ship: str = "A",
        port: Port | None = None,
        options: PlannerOptions | None = None,
        goal: DockingPose | None = None,
        mismatch: dict | None = None,
    ) -> None:
        """``goal``: the default docking pose (None: the port's only berth); ``mismatch``:
        factors on the model's coefficients. InputError for a port at another scale than
        the ship, or without a single berth and no goal."""
        self.options = (options or PlannerOptions()).validated()
        self._ship, self._mismatch = ship, mismatch
        self._variants: dict[tuple, Planner] = {}
        self.model = build_model(ship, self.options.saturation_profile, mismatch)
        self.limits = ActuatorLimits.from_specs(self.model.params.actuators)
        self.port = port or default_port()
        self.dom = domain_params(self.model)
        self.L = self.model.params["principal"]["L"]
        self.B = self.model.params["principal"]["B"]
        check_port_scale(self.port, self.L)
        self._goal = goal or self.port.berth().pose  # InputError unless the port has one
        self._tr: Transcription | None = None
        self._backend = None
        self.build_time = 0.0
        #: Wall time [s] of the last few verifications and result assembly after a solve;
        #: a solve stops their maximum before the call's deadline (docs/nlp.md, "Solve-time
        #: bound"), so that the call as a whole keeps its bound.
        self._finish_costs: deque[float] = deque(maxlen=FINISH_COSTS_KEPT)
        #: A ship of another length than the reference is planned as its reference copy
        #: (docs/scaling.md): ``_similar`` converts, ``_reference`` plans.
        self._similar: Similarity | None = None
        self._reference: Planner | None = None
        if self.model.params.froude_ratio != 1.0:
            sim = self._similar = Similarity.of(self.model.params)
            self._reference = Planner(
                self.model.params.reference,
                port=sim.port(self.port, up=False),
                options=self.options,
                goal=sim.pose(self._goal, up=False),
            )

    def variant(self, **changes) -> Planner:
        """This planner with ``changes`` to its options (``PlannerOptions`` fields, e.g.
        ``n_segments=20``): same ship, port and goal; built at the first call, then kept
        (a recomputation's planner, ``recovery.recompute``)."""
        key = tuple(sorted(changes.items(), key=lambda i: i[0]))
        if key not in self._variants:
            opts = replace(self.options, **changes).validated()
            self._variants[key] = Planner(
                self._ship, self.port, opts, goal=self._goal, mismatch=self._mismatch
            )
        return self._variants[key]

    @property
    def ship(self) -> str:
        """The ship this planner plans for: a built-in name or a ship file's path."""
        return self._ship

    @property
    def goal(self) -> DockingPose:
        """The docking pose requests go to unless they name their own."""
        return self._goal

    def set_goal(self, goal: DockingPose) -> None:
        """A new default docking pose (InputError when its ship domain is not in the water)."""
        check_goal(goal, self.port, self.dom)
        self._goal = goal
        self._variants.clear()  # built for the old goal
        if self._reference is not None:
            self._reference.set_goal(self._similar.pose(goal, up=False))

    @property
    def transcription(self) -> Transcription:
        """The NLP, built (with the cold solver) at first use; a scaled ship's is its
        reference copy's."""
        if self._reference is not None:
            return self._reference.transcription
        if self._tr is None:
            t0 = time.perf_counter()
            w = self.port.water
            rings = [np.asarray(w.exterior.coords)] + [np.asarray(h.coords) for h in w.interiors]
            self._tr = Transcription(self.model, self.limits, self.dom, self.options, rings)
            self._backend = make_backend(self.options.solver, self._tr)
            self._backend.prepare(warm=False)
            self.build_time = time.perf_counter() - t0
        return self._tr

    def prepare(self) -> float:
        """Build the NLP and both solvers now (the slow part); returns seconds taken."""
        if self._reference is not None:
            return self._reference.prepare()
        t0 = time.perf_counter()
        _ = self.transcription
        self._backend.prepare(warm=True)
        return time.perf_counter() - t0

    def request(
        self,
        start,
        wind_speed=0.0,
        wind_direction=0.0,
        stamp=0.0,
        goal=None,
        start_actuators=None,
        current=(0.0, 0.0),
        lost_actuators=(),
    ) -> PlanRequest:
        """A request to this planner's goal (or ``goal``); wind speed m/s, direction rad;
        ``current`` (c_x, c_y) m/s over ground, MMG earth frame; ``lost_actuators``: names
        of actuators that no longer work."""
        actuators = None if start_actuators is None else tuple(start_actuators)
        start = tuple(float(s) for s in start)
        current = tuple(float(c) for c in current)
        goal = goal or self._goal
        lost = tuple(lost_actuators)
        return PlanRequest(start, goal, wind_speed, wind_direction, stamp, actuators, current, lost)

    def default_actuators(self) -> np.ndarray:
        """``problem.default_actuators`` of this ship."""
        return default_actuators(self.limits)

    def start_actuators(self, req: PlanRequest) -> np.ndarray:
        """``problem.start_actuators`` of this request and ship."""
        return start_actuators(req, self.limits)

    def plan(
        self,
        req: PlanRequest,
        warm_start: WarmStart | None = None,
        time_budget: float | None = None,
        tracked: bool = False,
        iteration_budget: int | None = None,
        cold_guess: str = "route",
    ) -> PlanResult:
        """Plan from ``req``, from ``warm_start`` (e.g. the previous result's) when given;
        ``time_budget`` [s]: a tighter wall-time bound than ``max_solve_time`` for this
        call (e.g. an online replan while the ship follows its current plan);
        ``iteration_budget``: a bound on the iterations of each solve of a plan from a
        warm start or for station keeping, which unlike a wall-time bound gives the same
        plan on any machine and under any load (the studies' replans). ``cold_guess``:
        the guess of a plan without a warm start, one of COLD_GUESSES: "route" (the linear
        guess along the guide route) or "astern" (stern first out of a confined start,
        ``guess.astern_guess``; docs/nlp.md, "Initial guess and route"); a start in its
        berth zone gets the station-keeping guess either way. ``tracked``:
        the ship tracks its plans with feedback (docs/tracking.md), so that at rest at its
        berth (``acceptance.at_berth``) the plan is the equilibrium there
        (:meth:`equilibrium_plan`) rather than a station-keeping solve."""
        if self._reference is not None:  # checked, planned and verified at reference scale
            sim = self._similar
            res = self._reference.plan(
                sim.request(req, up=False),
                sim.warm_start(warm_start, up=False),
                time_budget,
                tracked,
                iteration_budget,
                cold_guess,
            )
            return sim.result(res, self.model.name, req.stamp)
        if cold_guess not in COLD_GUESSES:
            return PlanResult("rejected", f"cold_guess: expected one of {', '.join(COLD_GUESSES)}")
        if warm_start is not None and warm_start.X.shape[1] != self.options.n_segments + 1:
            warm_start = None  # another N: of no use as a start
        try:
            check_request(req, self.model.n_act)
            check_lost_actuators(req, self.limits)
            check_in_port(req, self.port, self.dom, self.L, self.B)
            route = GuideRoute(self.port, req.start, (req.goal.x, req.goal.y), self.B)
            if warm_start is None or in_berth_zone(req.start, req.goal, self.L):
                route()  # a replan's corridor follows its own plan: its route when needed
        except InputError as exc:
            return PlanResult("rejected", str(exc))
        except ValueError as exc:  # no water route from the start to the goal
            return PlanResult("rejected", f"goal: {exc}")
        tr, o = self.transcription, self.options  # built once, not part of the time bound
        t_start = time.perf_counter()
        a0 = self.start_actuators(req)
        hold = in_berth_zone(req.start, req.goal, self.L)
        # a tracked ship at rest at its berth keeps the plan it is on while that runs, and
        # is then held at the equilibrium; one still under way in its berth zone gets a
        # station-keeping plan that brakes it first
        resting = hold and tracked and at_berth(req.start, req.goal, self.L)
        if resting and (kept := self.kept_plan(req, warm_start, t_start)) is not None:
            return kept
        if resting and (held := self.equilibrium_plan(req, t_start)) is not None:
            return held
        if hold:  # station keeping: tf fixed, no speed band (docs/nlp.md, "At the berth")
            tf_bounds = self.hold_horizon()
            guess = self._hold_guess(req, a0, tf_bounds)
        else:
            guess = self._guess(req, route, a0, (o.tf_min, o.tf_max), warm_start, cold_guess)
            # a warm start's or an astern-first guess's duration is a measure of its plan's
            long_guess = warm_start is not None or guess.init == "astern"
            tf_bounds = self.horizon(guess.tf, HORIZON_WARM if long_guess else 0.0)
        regions = assignment = None
        if "collision" in tr.constraints and o.collision_formulation == "support":
            # a previous plan and an astern-first guess leave the route: a corridor along them
            own_path = guess.init in ("previous", "astern")
            previous = warm_start.regions if warm_start is not None else None
            try:
                regions, assignment = plan_corridor(
                    self.port, route, guess.X, guess.tf, tr.S, self.dom, o, own_path, previous
                )
            except NoWaterRouteError as exc:  # a replan's plan left the water, no route leads on
                return PlanResult("rejected", f"goal: {exc}")
        # one bound for the whole call, the corridor re-assignment included
        budget = o.max_solve_time
        if time_budget is not None:
            budget = min(o.max_solve_time, max(time_budget, 0.0))
        deadline = t_start + budget
        span = (t_start, deadline)
        if hold:
            stage = Stage(band=False, hold=True, max_iter=iteration_budget)
            result = self._solve_in_corridor(
                req, guess, regions, assignment, a0, tf_bounds, span, stage
            )
            result.reason += f"; holding at the berth (tf fixed at {tf_bounds[0]:.0f} s, no band)"
            return result
        staged = (
            warm_start is None
            and 0 < o.cold_stage_iter < o.max_iter
            and "speed_band" in tr.constraints
        )
        if staged:
            stage = Stage(max_iter=o.cold_stage_iter)
        else:
            stage = Stage(max_iter=iteration_budget if warm_start is not None else None)
        result = self._solve_in_corridor(
            req, guess, regions, assignment, a0, tf_bounds, span, stage
        )
        longer = self.horizon(guess.tf, HORIZON_LONGER)
        if warm_start is None and _pressed(result, tf_bounds, longer, deadline):
            tf_bounds = longer
            result = self._solve_in_corridor(req, guess, regions, None, a0, longer, span, stage)
            result.reason += (
                f"; in a horizon of {longer[1]:.0f} s (the first solve ended at its bound)"
            )
        if staged and not result.ok and time.perf_counter() < deadline:
            result = self._through_band_free(req, result, guess, regions, a0, tf_bounds, span)
        if result.ok and result.checks.quality.get("loop"):
            try:
                cold = self._guess(req, route, a0, tf_bounds, None)
            except NoWaterRouteError as exc:  # a replan's start with no water route to the goal
                result.reason += f"; the plan loops (no route for a loop-free one: {exc})"
                return result
            result = self._without_loop(req, result, cold, regions, a0, tf_bounds, span)
        return result

    def _solve_in_corridor(
        self, req, guess, regions, assignment, a0, tf_bounds, span, stage: Stage
    ) -> PlanResult:
        """Solve from ``guess`` within ``span`` (start of the plan call, deadline) [s], as
        ``stage`` says. When that fails in a corridor, re-assign its regions along the
        failed iterate and solve once more, time permitting."""
        tr = self.transcription
        t_start, deadline = span
        for attempt in range(2):
            if regions is not None and assignment is None:
                assignment = sample_assignment(regions, guess.X, guess.tf, tr.S, self.dom)[0]
            # a sample keeps the tr.m faces of its region nearest its guess's domain
            shapes = partial(sample_domains, guess.X, guess.tf, tr.S, self.dom)
            normals, offsets = sample_halfplanes(regions, assignment, tr.S, tr.m, shapes)
            psi_goal = _goal_branch(req.goal.psi, guess.X[IPSI, -1])
            goal = (req.goal.x, req.goal.y, psi_goal)
            P = tr.params.pack(goal, req.environment, normals, offsets)
            assignment = None  # a retry re-assigns along the failed iterate
            tf0 = float(np.clip(guess.tf, *tf_bounds))
            excess = start_domain_excess(tr.domain_f, tr.params, req.start, P, tf0)
            outcome = self._solve(req, guess, P, a0, tf_bounds, deadline, excess, stage)
            t_finish = time.perf_counter()
            result = self._finish(req, outcome, P, guess, t_start, excess, regions, stage)
            self._finish_costs.append(time.perf_counter() - t_finish)
            out_of_time = time.perf_counter() > deadline - 0.1 * (deadline - t_start)
            if result.ok or regions is None or attempt == 1 or out_of_time:
                break
            X, A, tf = tr.variables.unpack(outcome.x)
            guess = Guess(X, A, tf, guess.init + "+reassign", warm=True)
        return result

    def _through_band_free(self, req, first: PlanResult, guess, regions, a0, tf_bounds, span):
        """A cold solve that is not ok after ``cold_stage_iter`` iterations goes on through
        the band-free problem: solve without the speed band from the same guess, then the
        full problem from that solution (a homotopy on the band, docs/nlp.md, "Staged
        cold solve"). ``first``: the capped solve's result, returned when this fails too."""
        relaxed = self._solve_in_corridor(
            req, guess, regions, None, a0, tf_bounds, span, Stage(band=False)
        )
        traj = relaxed.trajectory
        if traj is None or time.perf_counter() >= span[1]:
            return first
        start = Guess(traj.X, traj.A, traj.tf, guess.init + "+band_free", warm=False)
        full = self._solve_in_corridor(req, start, regions, None, a0, tf_bounds, span, Stage())
        if full.ok:
            full.reason += (
                f"; from the band-free solution (the first solve was not ok after "
                f"{first.iterations} iterations)"
            )
            return full
        first.reason += f"; through the band-free problem: {full.status}"
        first.solve_time = time.perf_counter() - span[0]
        return first

    def _without_loop(self, req, looped: PlanResult, cold, regions, a0, tf_bounds, span):
        """A plan that loops (``acceptance.path_quality``) is replaced by one whose heading
        stays within ``LOOP_FREE_MARGIN`` of the heading range of the cold guess (which
        follows the water route), if one is found in the time left; otherwise the looping
        plan is returned saying so (checks ``loop_unavoidable``, docs/nlp.md, "Loops")."""
        why = "no time left to look for one"
        if time.perf_counter() < span[1]:
            psi = cold.X[IPSI]
            heading = (float(psi.min()) - LOOP_FREE_MARGIN, float(psi.max()) + LOOP_FREE_MARGIN)
            stage = Stage(heading=heading)
            res = self._solve_in_corridor(req, cold, regions, None, a0, tf_bounds, span, stage)
            if res.ok and not res.checks.quality.get("loop"):
                res.reason += "; a first plan looped, this one does not"
                res.trajectory.checks["loop_free_replan"] = True
                return res
            why = f"the heading-bounded re-plan was {res.status}: {res.reason}"
        looped.checks.quality["loop_unavoidable"] = True
        looped.trajectory.checks["loop_unavoidable"] = True
        looped.reason += f"; the plan loops and no loop-free plan was found ({why})"
        looped.solve_time = time.perf_counter() - span[0]
        return looped

    def kept_plan(
        self, req: PlanRequest, warm_start: WarmStart | None, t_start: float
    ) -> PlanResult | None:
        """The rest of the plan a tracked ship at rest in its berth zone is on, as a plan
        from the request: kept rather than replaced by the equilibrium at the berth, which
        a ship still off its berth heading may not reach against a current (docs/
        decisions.md, "Kept at the berth"). The plan's actuator ramps from the request time to
        its end, re-sampled on a uniform grid from the request's start actuators, and the
        states re-simulated from the request's start, verified like a station-keeping
        plan: its end must still be the berth at rest. None unless the request starts on
        that plan (``following.on_plan``) while it runs, no actuator is lost, and the
        verification passes."""
        w = warm_start
        if w is None or not w.own or w.equilibrium or req.lost_actuators:
            return None
        remaining = float(w.t[-1]) - (req.stamp - w.stamp)
        if remaining <= 0.0:
            return None
        ref = np.array([np.interp(req.stamp - w.stamp, w.t, w.X[i]) for i in range(6)])
        if not on_plan(ref, req.start, self.model.params.froude_ratio):
            return None
        o = self.options
        a0 = self.start_actuators(req)
        rest = shifted_guess(w.t, w.X, w.A, req.stamp - w.stamp, req, a0, (remaining,) * 2)
        t, A = np.linspace(0.0, rest.tf, o.n_segments + 1), rest.A
        dt = o.verify_step
        _, states = replay(self.model, req.start, t, A.T, dt, req.environment)
        knots = np.concatenate([[0], np.cumsum(knot_steps(t, dt))])
        X = states[knots].T
        checks = self._verify(req, t, X, A, drifts=o.drifts != "never", hold=True)
        if not checks.passed:
            return None
        reason = (
            f"keeping the plan it is on: its last {remaining:.0f} s to the berth "
            "(tracked ship at rest in its berth zone)"
        )
        return self._unsolved_plan(req, t, X, A, checks, "kept", reason, self.limits, t_start)

    def equilibrium_plan(self, req: PlanRequest, t_start: float) -> PlanResult | None:
        """A station-keeping plan for a ship that tracks its plans: at rest at the goal
        for ``hold_horizon``, with the actuators that balance the request's wind and
        current there
        (``tracking.equilibrium`` from the hover of ``surge.surge_actuators``, within the
        planner's limits), verified like any plan. Its start is the berth, not the ship's
        state: the tracker brings the ship to it (docs/tracking.md). None when no
        equilibrium exists (e.g. ship B at rest in a cross wind): the caller solves for
        station keeping instead."""
        lim, o = self.limits.pinned(req.lost_actuators), self.options
        env = req.environment
        g = req.goal
        at_rest = np.array([[g.x, 0.0, g.y, 0.0, g.psi, 0.0]]).T
        hover = surge_actuators(self.model, lim, at_rest, np.zeros(1), env)[:, 0]
        a = equilibrium(self.model, lim, g, env, hover, bounds=(lim.lo, lim.hi))
        if a is None:
            return None
        tf = self.hold_horizon()[0]
        t = np.linspace(0.0, tf, o.n_segments + 1)
        X = np.tile(at_rest, (1, t.size))
        A = np.tile(a[:, None], (1, t.size))
        checks = self._verify(req, t, X, A, drifts=o.drifts != "never", hold=True)
        reason = f"holding at the berth: the equilibrium there for {tf:.0f} s (tracked ship)"
        if not checks.passed:
            reason += "; verification failed: " + "; ".join(checks.failures())
        return self._unsolved_plan(req, t, X, A, checks, "equilibrium", reason, lim, t_start)

    def _unsolved_plan(
        self, req, t, X, A, checks: Checks, kind: str, reason: str, lim, t_start: float
    ) -> PlanResult:
        """The result of a plan made without a solve (``kind``: "equilibrium" or "kept"):
        knots ``t`` [s], ``X``, ``A`` for ``req`` with their verification ``checks``,
        feasible when they passed; the warm start it offers knows an equilibrium."""
        status = "feasible" if checks.passed else "infeasible"
        solve_time = time.perf_counter() - t_start
        problem = describe_problem(
            self.model, self.port, self.dom, lim, self.options, self.holds_still(req),
            req, 0.0,
        )  # fmt: skip
        solver = SolverReport(kind, 0, solve_time, 0.0, kind)
        traj = Trajectory(
            uuid.uuid4().hex[:12], float(req.stamp), self.model.name, status, reason,
            (req.wind_speed, req.wind_direction), t, X, A, tuple(lim.names), solver,
            checks.to_dict(), problem, req.current,
        )  # fmt: skip
        tf = float(t[-1])
        res = PlanResult(status, reason, traj, checks, solve_time, 0, tf, {"init": kind})
        if res.ok:
            held = kind == "equilibrium"
            res.warm_start = WarmStart(t, X, A, req.stamp, None, equilibrium=held)
        return res

    def hold_horizon(self) -> tuple[float, float]:
        """The fixed duration [s] of a station-keeping plan: HOLD_TIME, within the default
        horizon and at least ``tf_min``."""
        o = self.options
        tf = float(np.clip(HOLD_TIME, o.tf_min, o.default_horizon))
        return tf, tf

    def horizon(self, guess_tf: float, factor: float) -> tuple[float, float]:
        """Bounds [s] on tf for a plan whose initial guess lasts ``guess_tf`` [s]: the
        options' ``horizon`` when set; else up to ``max_rk4_step`` N M, or ``factor`` times
        the guess where that is longer, but at most HORIZON_STRETCH times that default; never
        beyond ``tf_max`` (docs/nlp.md, "Variables and scaling")."""
        o = self.options
        default = o.default_horizon
        if o.horizon is not None:
            return o.tf_min, min(o.tf_max, default)
        hi = min(max(default, factor * guess_tf), HORIZON_STRETCH * default)
        return o.tf_min, min(o.tf_max, hi)

    def _guess(
        self,
        req,
        route: GuideRoute,
        a0,
        tf_bounds,
        warm_start: WarmStart | None,
        cold: str = "route",
    ) -> Guess:
        o = self.options
        if warm_start is not None:
            w = warm_start
            guess = shifted_guess(w.t, w.X, w.A, req.stamp - w.stamp, req, a0, tf_bounds)
            guess.warm = w.own  # a plan handed in may be far from this problem's solution
            return guess
        tol = 0.5 * o.goal_tolerance.position
        args = (o.n_segments, self.default_actuators(), o.speed_band, self.L, tf_bounds, tol)
        if cold == "astern":
            goal_xy = (req.goal.x, req.goal.y)

            def route_from(x):
                return guide_route(self.port, x, goal_xy, self.B)

            water_route = shortest_route(
                self.port, np.array([req.start[IX], req.start[IY]]), goal_xy, ROUTE_MARGIN
            )
            guess = astern_guess(req, self.port.water, water_route, *args, route_from)
        else:
            guess = linear_guess(req, route(), *args)
        env = req.environment
        guess.A = surge_balanced_actuators(self.model, self.limits, guess.X, guess.tf, env)
        guess.A[:, 0] = a0
        return guess

    def _hold_guess(self, req, a0, tf_bounds) -> Guess:
        """A station-keeping plan's guess: the smoothstep to the docking pose
        (``guess.hold_guess``), actuators balancing the guessed surge (hover at rest). A
        previous plan shifted to now was measured worse as a start here (more solves that
        ran out of iterations or ended infeasible)."""
        guess = hold_guess(req, self.options.n_segments, tf_bounds[0], self.limits.neutral())
        env = req.environment
        guess.A = surge_balanced_actuators(self.model, self.limits, guess.X, guess.tf, env)
        guess.A[:, 0] = a0
        return guess

    def _constraint_bounds(
        self, req, tf: float, X: np.ndarray, excess: float, stage: Stage
    ) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg) of the constraint rows for ``req``: the band's rows unbounded in a
        ``stage`` without the speed band, the terminal hold's when the request's lost
        actuators leave the ship nothing to hold still with (:meth:`holds_still`)."""
        tr = self.transcription
        band = self.options.speed_band
        lbg = tr.lbg.copy()
        ubg = constraint_upper_bounds(tr.constraints, tr.S, tr.m, req, band, self.L, tf, X, excess)
        if not stage.band and "speed_band" in tr.constraints:
            ubg[tr.constraints["speed_band"].rows] = np.inf
        if "terminal_hold" in tr.constraints and not self.holds_still(req):
            rows = tr.constraints["terminal_hold"].rows
            lbg[rows], ubg[rows] = -np.inf, np.inf
        return lbg, ubg

    def holds_still(self, req: PlanRequest) -> bool:
        """Whether plans for ``req`` end holding still (the terminal hold,
        ``problem.uses_terminal_hold``) with the actuators the request has not lost: a
        ship A whose bow thruster is lost plans to arrive at rest, like ship B (unless
        ``PlannerOptions.terminal_hold`` asks for the hold)."""
        names = [n for n in self.limits.names if n not in req.lost_actuators]
        return uses_terminal_hold(self.options, names)

    def _solve(self, req, guess: Guess, P, a0, tf_bounds, deadline, excess, stage: Stage):
        tr, o = self.transcription, self.options
        lbx, ubx = variable_bounds(
            tr.variables, req, self.port.water.bounds, self.limits, a0, tf_bounds, o, stage.heading
        )
        tf0 = float(np.clip(guess.tf, *tf_bounds))
        x0 = np.clip(tr.variables.pack(guess.X, guess.A, tf0), lbx, ubx)
        lbg, ubg = self._constraint_bounds(req, tf0, guess.X, excess, stage)
        replan = guess.warm and guess.init == "previous"  # the planner's own plan, shifted
        instance = NlpInstance(x0, P, lbx, ubx, lbg, ubg, guess.warm, stage.max_iter, replan)

        def accept(x: np.ndarray) -> Checks:
            X, A, tf = tr.variables.unpack(x)
            t = np.linspace(0.0, tf, o.n_segments + 1)
            return self._verify(req, t, X, A, excess, drifts=False, hold=stage.hold)

        rule = None
        # a band-free iterate does not pass verification (a station-keeping one needs none)
        if o.early_stop and stage.hold:  # tf fixed, the objective only a regulariser
            rule = first_verified_rule(accept, tr.variables.tf)
        elif o.early_stop and stage.band:
            tf_ref = guess.tf if guess.init.startswith("previous") else math.inf
            rule = early_stop_rule(
                accept, tr.variables.tf, guess.warm, tf_bounds[1], tf_ref,
                first_verified=o.warm_stop == "verified", dual_tol=o.early_stop_dual,
            )  # fmt: skip
        # leave the time the verification after it takes (measured on earlier calls)
        reserve = max(self._finish_costs, default=0.0)
        return self._backend.solve(instance, deadline - reserve, rule)

    def verify(self, req: PlanRequest, trajectory: Trajectory) -> Checks:
        """The verification of a plan of this ship for ``req`` as this planner runs it
        (without the reported-only drifts and recovery allowances); a scaled ship's plan
        is verified as its reference copy (docs/scaling.md)."""
        if self._reference is not None:
            sim = self._similar
            t = sim.time(trajectory.t, up=False)
            X, A = sim.states(trajectory.X, up=False), sim.actuators(trajectory.A, up=False)
            checks = self._reference._verify(sim.request(req, up=False), t, X, A, drifts=False)
            return sim.checks(checks, up=True)
        return self._verify(req, trajectory.t, trajectory.X, trajectory.A, drifts=False)

    def _verify(
        self, req, t, X, A, excess: float = 0.0, drifts: bool = True, hold: bool = False
    ) -> Checks:
        """``verify.verify`` of a plan; ``hold``: a station-keeping plan at the berth,
        verified without the speed band."""
        o = self.options
        speed_band = replace(o.speed_band, enabled=False) if hold else o.speed_band
        return verify(
            self.model, self.limits, self.port, self.dom, speed_band, o.goal_tolerance,
            req, t, X, A, o.collision_avoidance, excess, drifts, o.verify_step,
        )  # fmt: skip

    def _finish(
        self, req, outcome: SolveOutcome, P, guess, t_start, excess, regions, stage: Stage
    ) -> PlanResult:
        tr, o = self.transcription, self.options
        X, A, tf = tr.variables.unpack(outcome.x)
        t = np.linspace(0.0, tf, o.n_segments + 1)
        checks = outcome.verified
        drifts = o.drifts == "always" or (o.drifts == "cold" and not guess.warm)
        if checks is None:
            checks = self._verify(req, t, X, A, excess, drifts, hold=stage.hold)
        elif drifts:  # verified during the solve, without the (reported-only) drifts
            checks.open_loop_drift, checks.open_loop_drift_lagged = open_loop_drifts(
                self.model, self.limits, req, t, X, A, o.verify_step
            )
        g = self._backend.constraint_values(outcome.x, P)
        viol = tr.constraints.violations(g, *self._constraint_bounds(req, tf, X, excess, stage))
        worst = max(viol, key=viol.get)
        status, reason = plan_status(outcome, checks, f"{worst} ({viol[worst]:.3g})")
        solve_time = time.perf_counter() - t_start
        lim = self.limits.pinned(req.lost_actuators)
        problem = describe_problem(
            self.model, self.port, self.dom, lim, o, self.holds_still(req), req, excess
        )
        init = guess.init
        solver = SolverReport(o.solver, outcome.iterations, solve_time, max(viol[worst], 0.0), init)
        traj = Trajectory(
            uuid.uuid4().hex[:12], float(req.stamp), self.model.name, status, reason,
            (req.wind_speed, req.wind_direction), t, X, A, tuple(self.limits.names), solver,
            checks.to_dict(), problem, req.current,
        )  # fmt: skip
        stats = {
            "return_status": outcome.status,
            "violations": viol,
            "init": init,
            "nlp_time": outcome.wall,
            "warm": guess.warm,
        }
        res = PlanResult(status, reason, traj, checks, solve_time, outcome.iterations, tf, stats)
        if res.ok:
            res.warm_start = WarmStart(t, X, A, req.stamp, regions)
        return res


class NoWaterRouteError(ValueError):
    """No water route leads from a request's start to its goal (``route.shortest_route``)."""


class GuideRoute:
    """The guide route of a request (``route.guide_route``, (k, 2) [m]), computed at the
    first call and kept: a replan's corridor follows its own plan and needs the route only
    where that plan leaves the water, or when the plan loops. A call raises NoWaterRouteError
    when no water route leads from the start to the goal."""

    def __init__(self, port: Port, start, goal_xy, beam: float) -> None:
        self._args = (port, start, goal_xy, beam)
        self._route: np.ndarray | None = None

    def __call__(self) -> np.ndarray:
        if self._route is None:
            try:
                self._route = guide_route(*self._args)
            except ValueError as exc:
                raise NoWaterRouteError(str(exc)) from exc
        return self._route


@dataclass(frozen=True)
class Stage:
    """How one solve of a plan call differs from the plain problem: bounds [rad] of every
    heading after the start (None: the default box), an iteration limit (None: the
    backend's), whether the speed band holds (False: its rows unbounded), and whether it
    is a station-keeping plan at the berth (``in_berth_zone``)."""

    heading: tuple[float, float] | None = None
    max_iter: int | None = None
    band: bool = True
    hold: bool = False  # station keeping at the berth: verified without the band too


#: Horizons beyond the default max_rk4_step N M (docs/nlp.md, "Variables and scaling"):
#: The cold guesses of ``Planner.plan`` (its ``cold_guess``).
COLD_GUESSES = ("route", "astern")
#: a replan may last this many times the rest of the plan it continues ...
HORIZON_WARM = 1.2
#: ... and a cold solve that ended with tf at its bound (HORIZON_PRESSED of it) is solved
#: once more with tf up to this many times its linear guess's duration (harbour plans
#: took up to 1.5 times theirs).
HORIZON_LONGER = 2.0
HORIZON_PRESSED = 0.97
#: No horizon is longer than this many times the default (RK4 steps up to 5 s by
#: default): a linear guess near the berth lasts far longer than its plan (the band's
#: speeds there are slow), and steps of 18 s made the NLP's dynamics overflow.
HORIZON_STRETCH = 2.0
#: Duration [s] of a station-keeping plan at the berth (``acceptance.in_berth_zone``): long
#: enough to come back 0.5 ship lengths at a walking pace of the model, short enough that
#: the replans (every 10 s) follow the wind.
HOLD_TIME = 30.0
#: How many recent finishing costs set the reserve before a deadline.
FINISH_COSTS_KEPT = 5


def _pressed(result: PlanResult, bounds, longer, deadline: float) -> bool:
    """A failed solve whose tf ended at its upper bound, when a ``longer`` horizon than
    ``bounds`` exists and time is left before ``deadline``."""
    return (
        not result.ok
        and result.tf is not None
        and result.tf >= HORIZON_PRESSED * bounds[1]
        and longer[1] > bounds[1]
        and time.perf_counter() < deadline
    )


#: How far [rad] the heading of a loop-free re-plan may leave the heading range of the
#: route-following cold guess.
LOOP_FREE_MARGIN = 0.5 * math.pi


def _goal_branch(psi_goal: float, psi_end: float) -> float:
    """The goal heading on the branch of ``psi_end`` [rad] (the terminal heading
    constraint is linear)."""
    return psi_goal + 2 * np.pi * np.round((psi_end - psi_goal) / (2 * np.pi))


def plan_status(outcome: SolveOutcome, checks: Checks, worst: str) -> tuple[str, str]:
    """(status, reason) of a plan from how the solve ended and its verification
    (docs/nlp.md, "Statuses"); ``worst``: the most violated constraint and its value."""
    kind, ret = outcome.kind, outcome.status
    if checks.passed and kind is SolveKind.CONVERGED:
        return "optimal", "converged; verification passed"
    if checks.passed and ret == "Stopped_Early_First_Verified":
        return "feasible", "stopped early: the replan's first verified iterate; verification passed"
    if checks.passed and ret == "Stopped_Early_Stationary":
        return "feasible", "stopped early: verified iterate, nearly stationary; verification passed"
    if checks.passed and kind is SolveKind.SETTLED:
        return "feasible", (
            "stopped early: verified iterate, objective settled; verification passed"
        )
    if checks.passed and kind in (SolveKind.ACCEPTABLE, SolveKind.LIMIT):
        return "feasible", f"{ret}; the iterate passed verification"
    if kind is SolveKind.INFEASIBLE:
        return "infeasible", f"{ret}; most violated constraint: {worst}"
    status = "infeasible" if kind in (SolveKind.CONVERGED, SolveKind.ACCEPTABLE) else "failed"
    why = "; ".join(checks.failures()) or ret
    return status, f"{ret}; {why}; most violated constraint: {worst}"
