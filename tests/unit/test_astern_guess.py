"""The astern-first cold guess (docs/nlp.md, "Initial guess"): a ship in a slip with its bow
in backs out to where it has room to turn, then follows the route to its berth."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from berth_planner_py.errors import InputError
from berth_planner_py.guess import TURN_ROOM_L, astern_guess, room_to_turn
from berth_planner_py.port import DockingPose, Port
from berth_planner_py.problem import PlanRequest, SpeedBand
from berth_planner_py.ships.model import IPSI, IU, IX, IY

L = 3.0
#: a 40 m x 40 m basin (x0 0..40, y0 0..40) with a slip 7 m wide and 16 m deep to its north
#: (x0 -16..0, y0 10..17)
WATER = shapely.union(shapely.box(0.0, 0.0, 40.0, 40.0), shapely.box(-16.0, 10.0, 0.5, 17.0))
PORT = Port("basin with a slip", "test", WATER)
#: down the slip's axis and out into the basin
ROUTE = np.array([[-8.0, 13.5], [0.0, 13.5], [12.0, 13.5]])


def test_room_to_turn_is_past_the_slip_mouth_and_at_once_in_open_water():
    radius = TURN_ROOM_L * L
    turn = room_to_turn(WATER, ROUTE, radius, 0.1 * L)
    # the slip is 7 m wide: a 4.5 m circle tangent to its axis fits only beyond its mouth
    assert 8.0 + radius - 0.5 <= turn <= 8.0 + radius + 0.5
    inside = np.array([[20.0, 20.0], [30.0, 20.0]])
    assert room_to_turn(WATER, inside, radius, 0.1 * L) == 0.0


def test_the_astern_guess_backs_out_of_the_slip_then_heads_for_the_berth():
    goal = DockingPose(20.0, 30.0, np.pi / 2)
    start = (-8.0, 0.0, 13.5, 0.0, np.pi, 0.0)  # bow in: pointing at the slip's head
    req = PlanRequest(start=start, goal=goal)
    N = 40
    band = SpeedBand()

    def route_from(x):
        return np.array([[x[IX], x[IY]], [goal.x, goal.y]])

    g = astern_guess(req, WATER, ROUTE, N, np.zeros(2), band, L, (10.0, 2000.0), 0.1, route_from)
    assert g.init == "astern" and g.X.shape == (6, N + 1) and g.tf > 0
    np.testing.assert_allclose(g.X[:, 0], start)
    # stern first out of the slip with the bow still in: astern, heading kept
    leaving = g.X[IX] < 0.5
    assert leaving[:3].all() and np.all(g.X[IU, 1:][leaving[1:]] < 0.0)
    assert np.all(np.abs(np.cos(g.X[IPSI][leaving]) + 1.0) < 0.1)
    # then ahead toward the berth, ending there
    assert g.X[IU].max() > 0.0
    assert np.hypot(g.X[IX, -1] - goal.x, g.X[IY, -1] - goal.y) < 0.5
    # every knot in the water
    assert shapely.contains_xy(WATER, g.X[IX], g.X[IY]).all()


def test_an_unknown_cold_guess_is_rejected_naming_it():
    from berth_planner_py.planner import Planner

    pl = Planner("A")
    res = pl.plan(pl.request((10.0, 0.2, -5.0, 0.0, np.pi, 0.0)), cold_guess="spiral")
    assert res.status == "rejected" and res.reason.startswith("cold_guess:")


def test_hard_start_studies_recompute_by_backing_out():
    from berth_planner_py.studies.feasibility import (
        DEFAULT_STRATEGIES,
        HARD_STRATEGIES,
        StudyConfig,
    )

    assert StudyConfig().strategies == DEFAULT_STRATEGIES
    assert StudyConfig(ship="B", starts="hard").strategies == HARD_STRATEGIES
    assert "astern_first" in HARD_STRATEGIES
    assert StudyConfig(starts="hard", strategies=["other_n"]).strategies == ("other_n",)
    # approach studies recompute three times, as the paper's; hard ones with every strategy
    assert StudyConfig().retries == 3
    assert StudyConfig(ship="B", starts="hard_fixed").retries == len(HARD_STRATEGIES)
    assert StudyConfig(starts="hard", strategies=["other_n"]).retries == 1
    with pytest.raises(InputError, match=r"^retries: "):
        StudyConfig(retries=-1)
    with pytest.raises(InputError, match=r"^strategies: 4 recomputations need"):
        StudyConfig(retries=4)


def test_ship_b_bow_in_a_slip_backs_out_and_berths():
    """Hard start 7 of seed 2026 (docs/studies.md, "Hard starts"): ship B at rest in the
    pond's east slip, bow toward its head; planned from the astern-first guess the plan
    backs out of the slip first and is verified."""
    from berth_planner_py.studies import feasibility

    # bounded by iterations, not by the study's 60 s of wall time: the same plan on a
    # loaded machine (one make test run failed with 60 s, the test passing alone)
    cfg = feasibility.StudyConfig(
        ship="B", n_segments=40, starts="hard", saturation_profile="full", max_solve_time=600.0
    )
    case = feasibility.random_case(7, 2026, cfg)
    res = feasibility._attempt(cfg, "astern_first", case)
    assert res.ok, res.reason
    traj = res.trajectory
    assert traj.checks["passed"]
    early = traj.t <= 0.25 * traj.tf
    assert traj.X[IU][early].min() < -0.02  # under way astern
    goal = feasibility.default_goal()
    assert np.hypot(traj.X[IX, -1] - goal.x, traj.X[IY, -1] - goal.y) < 0.3
