"""Feasibility study: reproducible random starts (paper Alg. 1-3) and the same report from a
local process pool and from a Dask cluster on loopback."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely

from berth_planner_py.domain import domain_vertices
from berth_planner_py.planner import domain_params
from berth_planner_py.port import default_goal, default_port
from berth_planner_py.problem import SpeedBand
from berth_planner_py.ships.model import build_model
from berth_planner_py.studies.feasibility import (
    BASE_STATE,
    StudyConfig,
    multiplier,
    random_case,
)
from berth_planner_py.studies.study_runner import comparable, run_study
from berth_planner_py.trajectory import PlanResult


def test_multiplier_follows_algorithm_1():
    rng = np.random.default_rng(3)
    for _ in range(2000):
        v = multiplier(rng)
        assert 0.2 <= v[0] <= 3.0 and 0.2 <= v[1] <= 2.54 and -6.0 <= v[2] <= 4.0
        if v[0] <= 1.0 and v[2] >= 0.0:
            assert 0.5 <= v[4] <= 0.85
        elif v[0] < 1.0 and v[2] < 0.0:
            assert 1.35 <= v[4] <= 1.5
        elif v[0] > 1.0 and v[2] < 0.0:
            assert 1.0 <= v[4] <= 1.5
        else:
            assert 0.5 <= v[4] <= 1.0


def test_random_cases_are_admissible_and_reproducible():
    model = build_model("A")
    dom = domain_params(model)
    water = default_port().water
    g = default_goal()
    L = model.params["principal"]["L"]
    cases = [random_case(i, seed=11) for i in range(40)]
    assert [random_case(i, seed=11) for i in (5, 0)] == [cases[5], cases[0]]
    assert random_case(0, seed=12) != cases[0]
    for c in cases:
        x = np.array(c["start"])
        assert x[3] == 0.0 and x[5] == 0.0  # v and r multiply zeros of the base state
        ratio = x / np.where(BASE_STATE == 0, 1, BASE_STATE)
        assert 0.2 <= ratio[0] <= 3.0 and -6.0 <= ratio[2] <= 4.0
        shape = shapely.Polygon(domain_vertices(dom, x[0], x[2], x[4], x[1], x[3]))
        assert water.contains(shape)
        lo, hi = SpeedBand().limits(np.hypot(x[0] - g.x, x[2] - g.y), L)
        assert lo <= x[1] <= hi
        assert 0.0 <= c["wind_speed"] <= 1.0 and 0.0 <= c["wind_direction_deg"] < 360.0


def test_local_and_dask_reports_match(tmp_path):
    distributed = pytest.importorskip("distributed")
    # deterministic outcomes: an iteration bound instead of a wall-time bound
    cfg = StudyConfig(n_segments=20, max_solve_time=900.0, max_iter=250)
    local = run_study(
        2, retries=0, seed=5, workers=2, cfg=cfg, out=tmp_path / "local", progress=False
    )
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = run_study(
            2, retries=0, seed=5, scheduler=client, cfg=cfg, out=tmp_path / "dask", progress=False
        )
    assert comparable(local) == comparable(remote)
    assert remote["timing"]["executor"] == "dask"
    saved = json.loads((tmp_path / "dask" / "report.json").read_text())
    assert comparable(saved) == comparable(remote)
    for name in ("report.md", "starts.png", "times.png", "port.geojson"):
        assert (tmp_path / "local" / name).stat().st_size > 0
    assert [a["attempt"] for a in local["attempts"]] == [0]
    for c in local["cases"]:
        if c["outcome"] == "feasible":  # each feasible case's plan is kept for replay
            plan = json.loads((tmp_path / "local" / c["plan"]).read_text())
            assert plan["checks"]["passed"] is True


def test_an_error_in_one_attempt_is_recorded_not_raised(monkeypatch):
    """A bug hit by one case ends that attempt (recorded with the exception), not the
    study; the next strategy still runs."""
    from berth_planner_py.studies import feasibility

    calls = []

    def attempt(cfg, strategy, case):
        calls.append(strategy)
        raise KeyError("sim_1")

    monkeypatch.setattr(feasibility, "_attempt", attempt)
    monkeypatch.setattr(feasibility, "braking_check", lambda cfg, case: {"stops_in_water": True})
    case = random_case(0, seed=5)
    rec = feasibility.solve_case(case, StudyConfig(retries=1))
    assert calls == [None, "relaxed_then_full"]
    assert not rec["feasible"] and rec["attempt"] is None
    assert [a["status"] for a in rec["attempts"]] == ["error", "error"]
    assert "KeyError" in rec["explanation"]["binding"]


def test_recomputations_follow_the_configured_strategies(monkeypatch):
    """Strategies run in the configured order, at most ``retries`` of them, and stop at
    the first feasible one, which the record names."""
    from berth_planner_py.studies import feasibility

    calls = []

    def attempt(cfg, strategy, case):
        calls.append(strategy)
        status = "feasible" if strategy == "stretched_corridor" else "failed"
        return PlanResult(status, status, iterations=1, tf=1.0)

    monkeypatch.setattr(feasibility, "_attempt", attempt)
    case = random_case(0, seed=5)
    order = ("other_n", "stretched_corridor", "relaxed_then_full")
    rec = feasibility.solve_case(case, StudyConfig(retries=3, strategies=order))
    assert calls == [None, "other_n", "stretched_corridor"]
    assert rec["feasible"] and rec["attempt"] == 2 and rec["strategy"] == "stretched_corridor"
    calls.clear()
    monkeypatch.setattr(feasibility, "braking_check", lambda cfg, case: {"stops_in_water": True})
    rec = feasibility.solve_case(case, StudyConfig(retries=1, strategies=order))
    assert calls == [None, "other_n"] and not rec["feasible"]


@pytest.mark.parametrize(("args", "message"), [
    (["--strategies", "relaxed_then_full,guess_harder"], "unknown: guess_harder"),
    (["--strategies", "other_n,other_n"], "distinct"),
    (["--strategies", "other_n", "--retries", "2"], "2 recomputations need"),
])  # fmt: skip
def test_feasibility_cli_rejects_bad_strategies(tmp_path, capsys, args, message):
    from berth_planner_py.cli import main

    code = main(["feasibility", "--n", "1", *args, "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err
    assert "strategies" in err and message in err
    assert not (tmp_path / "report.json").exists()


@pytest.mark.parametrize("harbour", ["slip", "inner_basin"])
def test_route_starts_in_a_harbour_are_admissible_and_reproducible(harbour):
    """Starts in any port (docs/studies.md): in the water with the ship domain inside it,
    3-20 ship lengths from the berth along the water, heading within 45 degrees of the
    route-conditioned nominal heading, speed inside the band, and a braking stop in the
    water; the same case for the same seed whatever else is drawn."""
    from berth_planner_py.frames import wrap_angle
    from berth_planner_py.route import shortest_route
    from berth_planner_py.studies.feasibility import hard_braking, study_port
    from berth_planner_py.studies.starts import HEADING_BLEND

    cfg = StudyConfig(port=harbour)
    port, goal = study_port(cfg)
    model = build_model("A")
    dom = domain_params(model)
    L = model.params["principal"]["L"]
    from berth_planner_py.actuators import ActuatorLimits

    limits = ActuatorLimits.from_specs(model.params.actuators)
    cases = [random_case(i, seed=11, cfg=cfg) for i in range(12)]
    assert [random_case(i, seed=11, cfg=cfg) for i in (7, 2)] == [cases[7], cases[2]]
    for c in cases:
        x = np.array(c["start"])
        assert x[3] == 0.0 and x[5] == 0.0
        route = shortest_route(port, (x[0], x[2]), (goal.x, goal.y), margin=0.0)
        length = float(np.sum(np.hypot(*np.diff(route, axis=0).T)))
        assert 3 * L <= length <= 20 * L and length == pytest.approx(c["distance"])
        tangent = np.arctan2(*(route[1] - route[0])[::-1])
        nominal = tangent + np.exp(-length / (HEADING_BLEND * L)) * wrap_angle(goal.psi - tangent)
        assert abs(wrap_angle(x[4] - nominal)) <= np.radians(45.0) + 1e-9
        assert port.water.contains(
            shapely.Polygon(domain_vertices(dom, x[0], x[2], x[4], x[1], x[3]))
        )
        lo, hi = SpeedBand().limits(np.hypot(x[0] - goal.x, x[2] - goal.y), L)
        assert lo <= x[1] <= hi
        wind = (c["wind_speed"], np.radians(c["wind_direction_deg"]))
        assert hard_braking(model, limits, port, x, wind)["stops_in_water"]


@pytest.mark.parametrize(("args", "field"), [
    (["--port", "atlantis"], "port"),
    (["--port", "slip", "--berth", "nope"], "berth"),
    (["--berth", "west"], "berth"),
])  # fmt: skip
def test_feasibility_cli_checks_the_port_and_berth_first(tmp_path, capsys, args, field):
    from berth_planner_py.cli import main

    code = main(["feasibility", "--n", "1", *args, "--out", str(tmp_path)])
    assert code == 2
    assert f"error: {field}:" in capsys.readouterr().err
    assert not (tmp_path / "report.json").exists()


@pytest.mark.parametrize("port", [None, "slip"])
def test_hard_starts_are_next_to_the_water_edge_bow_away_and_reproducible(port):
    """Hard starts (docs/studies.md): the hull in the water within 0.1-1 beam of its edge
    with a ship length of water ahead, at rest or slow, the bow within 60 degrees of
    straight away from the berth along the route, 2-10 ship lengths along the water, wind
    up to 1.5 m/s."""
    from berth_planner_py.frames import wrap_angle
    from berth_planner_py.port import ship_outline
    from berth_planner_py.route import shortest_route
    from berth_planner_py.studies.feasibility import study_port

    cfg = StudyConfig(ship="B", port=port, starts="hard")
    water, goal = study_port(cfg)
    p = build_model("B").params["principal"]
    L, B = p["L"], p["B"]
    cases = [random_case(i, seed=5, cfg=cfg) for i in range(8)]
    assert random_case(3, seed=5, cfg=cfg) == cases[3]
    for c in cases:
        x = np.array(c["start"])
        hull = shapely.Polygon(ship_outline(x[0], x[2], x[4], L, B))
        assert water.water.contains(hull)
        assert 0.1 * B <= hull.distance(water.water.boundary) <= 1.0 * B
        ahead = (x[0] + L * np.cos(x[4]), x[2] + L * np.sin(x[4]))
        assert water.water.contains(shapely.Polygon(ship_outline(*ahead, x[4], L, B)))
        assert 0.0 <= x[1] <= 0.1 and x[3] == 0.0 and x[5] == 0.0
        route = shortest_route(water, (x[0], x[2]), (goal.x, goal.y), margin=0.0)
        length = float(np.sum(np.hypot(*np.diff(route, axis=0).T)))
        assert 2 * L <= length <= 10 * L
        toward = np.arctan2(*(route[1] - route[0])[::-1])
        assert abs(wrap_angle(x[4] - toward - np.pi)) <= np.radians(60.0) + 1e-9
        assert 0.0 <= c["wind_speed"] <= 1.5


def test_the_fixed_hard_starts_are_the_ponds_eight():
    from berth_planner_py.studies.starts import POND_HARD_STARTS

    cfg = StudyConfig(ship="B", starts="hard_fixed")
    c = random_case(5, seed=0, cfg=cfg)
    x0, y0, psi, ws, wd = POND_HARD_STARTS[5]
    assert c["start"] == [x0, 0.0, y0, 0.0, pytest.approx(np.radians(psi)), 0.0]
    assert (c["wind_speed"], c["wind_direction_deg"]) == (ws, wd)
    assert random_case(5, seed=99, cfg=cfg) == c


@pytest.mark.parametrize(("args", "field"), [
    (["--starts", "hard_fixed", "--n", "9"], "n"),
    (["--starts", "hard_fixed", "--port", "slip"], "starts"),
    (["--saturation-profile", "fast"], "saturation_profile"),
    (["--horizon", "1"], "options.horizon"),
])  # fmt: skip
def test_feasibility_cli_checks_starts_profile_and_horizon_first(tmp_path, capsys, args, field):
    from berth_planner_py.cli import main

    code = main(["feasibility", "--ship", "B", *args, "--out", str(tmp_path)])
    assert code == 2
    assert f"error: {field}:" in capsys.readouterr().err
    assert not (tmp_path / "report.json").exists()
