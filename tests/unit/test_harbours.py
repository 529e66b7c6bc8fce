"""The built-in harbours (docs/harbours.md): loadable by name, each berth fits the ship
domain, each harbour's scenario gives a verified plan without a loop, and a route longer
than the default horizon is planned."""

from __future__ import annotations

import math

import numpy as np
import pytest

from berth_planner_py.errors import InputError
from berth_planner_py.planner import Planner, domain_params
from berth_planner_py.port_geojson import builtin_ports, load_port
from berth_planner_py.problem import PlannerOptions, check_goal
from berth_planner_py.ships.model import build_model
from berth_planner_py.studies.harbour_cases import HARBOUR_STARTS, run_harbour_cases


@pytest.mark.parametrize("name", builtin_ports())
def test_each_builtin_port_has_a_berth_the_ship_domain_fits(name):
    port = load_port(name)
    for ship in ("A", "B"):
        check_goal(port.berth().pose, port, domain_params(build_model(ship)))


def test_every_harbour_scenario_gives_a_verified_plan_without_a_loop():
    rows = run_harbour_cases(None, log=lambda *_: None)
    assert [r["harbour"] for r in rows] == list(HARBOUR_STARTS)
    for r in rows:
        assert r["status"] in ("optimal", "feasible"), r
        assert r["loop"] is False and r["path_ratio"] < 1.5, r


def test_a_route_longer_than_the_default_horizon_gets_a_longer_one():
    """From the far end of the inner basin's outer basin the plan takes longer than
    max_rk4_step x N x M: the horizon grows with the guess (docs/nlp.md, "Variables and
    scaling")."""
    pl = Planner("A", port=load_port("inner_basin"))
    o = pl.options
    default = o.max_rk4_step * o.n_segments * o.rk4_substeps
    res = pl.plan(pl.request((75.0, 0.3, 10.0, 0.0, math.pi, 0.0), 0.5, math.radians(45.0)))
    assert res.ok, res.reason
    assert res.tf > default and not res.trajectory.checks["loop"]
    assert "in a horizon of" in res.reason  # and the plan says why it is longer
    # a replan 10 s later continues it: the rest of a long plan fits its horizon too
    tr = res.trajectory
    at = [float(np.interp(10.0, tr.t, row)) for row in tr.X]
    acts = [float(np.interp(10.0, tr.t, row)) for row in tr.A]
    later = pl.request(at, 0.5, math.radians(45.0), stamp=10.0, start_actuators=acts)
    again = pl.plan(later, warm_start=res.warm_start)
    assert again.ok, again.reason
    assert again.tf == pytest.approx(res.tf - 10.0, rel=0.05)
    assert pl.horizon(0.25 * default, 2.0) == (o.tf_min, default)  # short: the default
    assert pl.horizon(1e4, 2.0) == (o.tf_min, 2.0 * default)  # steps at most doubled


def test_a_horizon_set_directly_bounds_every_solve():
    pl = Planner("B", options=PlannerOptions(n_segments=40, horizon=600.0))
    assert pl.horizon(50.0, 2.0) == pl.horizon(1e4, 2.0) == (pl.options.tf_min, 600.0)
    with pytest.raises(InputError, match=r"options\.horizon"):
        PlannerOptions(horizon=5.0).validated()
