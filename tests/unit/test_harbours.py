"""The built-in harbours (docs/harbours.md): loadable by name, each berth fits the ship
domain, and each harbour's scenario gives a verified plan without a loop."""

from __future__ import annotations

import pytest

from berth_planner_py.planner import domain_params
from berth_planner_py.port_geojson import builtin_ports, load_port
from berth_planner_py.problem import check_goal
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
