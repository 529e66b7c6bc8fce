"""The benchmark's report: per set of solver settings, cold and warm plans per case, their
statistics and tf against the first settings', and how the time grows with N (timings are
reported, never asserted)."""

from __future__ import annotations

import pytest

from berth_planner_py.errors import InputError
from berth_planner_py.problem import settings_options
from berth_planner_py.studies.bench import run_bench


def test_bench_reports_cold_and_warm_solves_per_case_and_settings():
    doc = run_bench(
        cases=(6,),
        scaling=(),
        settings=("baseline", "default"),
        warm_draws=2,
        baseline_cases=(),
        exact_reference=False,
        log=lambda *_: None,
    )
    assert set(doc["per_settings"]) == {"baseline", "default"}
    assert doc["settings"]["baseline"]["early_stop_dual"] == 0.0
    for name, per in doc["per_settings"].items():
        (row,) = per["cases"]
        assert row["case"] == 6 and row["cold"]["status"] in ("optimal", "feasible"), name
        assert [w["status"] in ("optimal", "feasible") for w in row["warm"]] == [True, True]
        s = per["summary"]
        assert s["cold"]["n"] == 1 and s["cold"]["success"] == 1.0
        assert s["warm"]["n"] == 2 and s["cold"]["median"] == row["cold"]["time"] > 0.0
        assert s["cold"]["verification_time"]["n"] == 1 and s["warm"]["iterations"]["n"] == 2
    # tf of the second settings against the first's, per case
    diff = doc["per_settings"]["default"]["summary"]["cold_tf_vs_first_percent"]
    assert set(diff) == {6} and abs(diff[6]) < 5.0
    assert doc["baselines"] == {} and doc["scaling"] == [] and doc["cases"][0]["case"] == 6


def test_unknown_solver_settings_are_refused_by_name():
    with pytest.raises(InputError, match="settings"):
        settings_options("fastest")
