"""Recomputations of a plan that failed (docs/nlp.md, "Recomputations"): the same request
solved again from another guess, in another corridor or discretisation, with the exact
Hessian, or through a relaxed problem first. The feasibility studies try them after a
failed first attempt (the paper's "recomputation"); the closed loop tries them when its
first plan fails. Each is a pure function of (planner, request)."""

from __future__ import annotations

from .errors import InputError
from .planner import Planner
from .problem import PlanRequest, SpeedBand
from .trajectory import PlanResult, WarmStart

#: Every recomputation, by name:
#: ``relaxed_then_full``: solve without the speed band, warm-start the full problem from it;
#: ``stretched_corridor``: free regions grown in the metric of an ellipse STRETCHED_ASPECT
#: times longer along the route (they reach past shoreline corners a circle stops at);
#: ``other_n``: the coarser discretisation OTHER_N; ``margin_homotopy``: solve with the ship
#: domain allowed RELAXED_MARGIN outside the water, warm-start the full problem from it;
#: ``finer_n``: FINER_N segments, for long harbour routes; ``astern_first``: the cold plan
#: from ``guess.astern_guess`` (stern first out of a slip); ``exact_hessian``: the cold plan
#: with IPOPT's exact Hessian, bounded at EXACT_HESSIAN_TIME times ``max_solve_time``.
RECOMPUTATIONS = (
    "relaxed_then_full",
    "stretched_corridor",
    "other_n",
    "margin_homotopy",
    "finer_n",
    "astern_first",
    "exact_hessian",
)
#: The approach starts' recomputations, in order (the paper allowed three).
APPROACH_RECOMPUTATIONS = RECOMPUTATIONS[:3]
#: The hard starts' (a ship that must turn round): the coarser N saved none of them;
#: backing out first and the exact Hessian do (docs/studies.md, "Hard starts").
HARD_RECOMPUTATIONS = ("relaxed_then_full", "stretched_corridor", "astern_first", "exact_hessian")
STRETCHED_ASPECT = 3.0  # about the ship domain's length/width (docs/decisions.md, "Studies")
OTHER_N = 20
#: Twice the default's segments, for long harbour routes whose 10-15 s segments are too
#: coarse to turn through a channel (docs/decisions.md).
FINER_N = 60
RELAXED_MARGIN = -0.3  # m: the domain may reach this far over the shore in the first solve
#: Wall-time bound of ``exact_hessian``, as a multiple of the planner's ``max_solve_time``:
#: an iteration with IPOPT's exact Hessian costs ~20 times one with L-BFGS for ship B (0.3
#: against 0.015 s at N = 40), and the starts it is for take 300 iterations
#: (docs/decisions.md, "Hard starts").
EXACT_HESSIAN_TIME = 3.0


def recompute(
    planner: Planner, req: PlanRequest, name: str, time_budget: float | None = None
) -> PlanResult:
    """``req`` planned again with the recomputation ``name`` (one of RECOMPUTATIONS);
    InputError naming ``recomputation`` for another name. ``time_budget`` [s]: the
    wall-time bound of each of its plan calls (``Planner.plan``; None: the planners'
    own ``max_solve_time``, EXACT_HESSIAN_TIME times it for ``exact_hessian``)."""
    b = time_budget
    if name == "relaxed_then_full":
        return _homotopy(planner, req, b, speed_band=SpeedBand(enabled=False))
    if name == "margin_homotopy":
        return _homotopy(planner, req, b, collision_margin=RELAXED_MARGIN)
    if name == "stretched_corridor":
        return planner.variant(corridor_aspect=STRETCHED_ASPECT).plan(req, time_budget=b)
    if name == "other_n":
        return planner.variant(n_segments=OTHER_N).plan(req, time_budget=b)
    if name == "finer_n":
        return planner.variant(n_segments=FINER_N).plan(req, time_budget=b)
    if name == "astern_first":
        return planner.plan(req, time_budget=b, cold_guess="astern")
    if name == "exact_hessian":
        bound = EXACT_HESSIAN_TIME * planner.options.max_solve_time
        return planner.variant(hessian="exact", max_solve_time=bound).plan(req, time_budget=b)
    raise InputError("recomputation", f"{name!r}: expected one of {', '.join(RECOMPUTATIONS)}")


def check_recomputations(names, field: str = "recomputations") -> tuple[str, ...]:
    """``names`` (any iterable, or comma-separated text as the CLI and node parameters
    give it) as a tuple; InputError naming ``field`` for an unknown or repeated name."""
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    names = tuple(names)
    unknown = [n for n in names if n not in RECOMPUTATIONS]
    if unknown or len(set(names)) < len(names):
        raise InputError(
            field,
            f"expected distinct names from {', '.join(RECOMPUTATIONS)}"
            + (f"; unknown: {', '.join(map(str, unknown))}" if unknown else ""),
        )
    return names


def _homotopy(
    planner: Planner, req: PlanRequest, time_budget: float | None, **relaxed
) -> PlanResult:
    """The relaxed problem (options ``relaxed``) first, then the full one warm-started from
    its plan (another problem's solution: handed in, it starts the cold solver); each
    solve bounded by ``time_budget`` [s] (None: ``max_solve_time``)."""
    first = planner.variant(**relaxed).plan(req, time_budget=time_budget)
    if first.trajectory is None or first.status in ("failed", "rejected"):
        return first
    warm = WarmStart.from_trajectory(first.trajectory, planner.limits.names)
    return planner.plan(req, warm, time_budget=time_budget)
