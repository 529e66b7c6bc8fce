"""The CMA-ES validation: same case, same score for both; the speed-up is measured against
a verified plan of ours (a failed run gives none)."""

from __future__ import annotations

import json

import numpy as np

from berth_planner_py.studies.validate import Scored, _berthing, run_validation


def test_planner_beats_a_time_capped_cmaes_and_reports_a_speedup(tmp_path):
    rep = run_validation("A", tmp_path, time_cap=3.0, seed=1, log=lambda *_: None)
    assert rep["planner_linear"]["status"] in ("optimal", "feasible"), rep["planner_linear"]
    assert rep["planner_linear"]["cost"] <= rep["cmaes"]["cost"]
    assert rep["planner_cost_not_above_cmaes"] is True
    assert rep["speedup"] is not None and rep["speedup"] > 0
    assert rep["wind"] == {"speed": 0.0, "direction": 0.0}  # calm, as the paper's validation
    # scored by re-simulation of its actuator knots, our verified plan is a berthing
    assert rep["planner_linear"]["berthed"] is True
    assert rep["planner_berthed_where_cmaes_did_not"] is (not rep["cmaes"]["berthed"])
    assert json.loads((tmp_path / "report.json").read_text())["case"] == rep["case"]
    assert (tmp_path / "validation.png").stat().st_size > 0


def test_a_diverged_resimulation_is_no_berthing():
    sc = Scored(1e6, 100.0, 1e6, np.zeros(1), np.full((1, 6), np.nan))
    assert sc.berthed is False
    assert _berthing(sc) == "not berthed (the re-simulation diverged)"
