"""The SLSQP baseline solves the planner's own NLP: same bounds, verification and statuses."""

from __future__ import annotations

import numpy as np

from berth_planner_py.problem import PlannerOptions
from berth_planner_py.studies.cases import case_request
from berth_planner_py.studies.slsqp_baseline import SlsqpPlanner


def test_slsqp_baseline_respects_its_time_cap_and_bounds():
    pl = SlsqpPlanner("A", options=PlannerOptions(n_segments=20), time_cap=5.0)
    req = case_request(pl, 6)
    res = pl.plan(req, warm=False)
    # capped: two attempts (the planner's one re-assignment retry) of at most ~5 s each
    assert res.solve_time < 60.0
    assert res.status in ("optimal", "feasible", "infeasible", "failed")
    assert res.plan is not None and res.plan["solver"]["iterations"] >= 1
    if res.stats["return_status"] == "Maximum_WallTime_Exceeded":
        assert res.status != "optimal"
    # the iterate stays inside the variable bounds SLSQP was given (start state fixed)
    x = np.array([res.plan["states"][n][0] for n in ("x", "u", "y", "v", "psi", "r")])
    np.testing.assert_allclose(x, req.start, atol=1e-9)
