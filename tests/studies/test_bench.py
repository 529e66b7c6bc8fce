"""The benchmark's report: cold and warm plans per case, their statistics, and how the
time grows with N (timings are reported, never asserted)."""

from __future__ import annotations

from berth_planner_py.studies.bench import run_bench


def test_bench_reports_cold_and_warm_solves_per_case():
    doc = run_bench(
        cases=(6,), scaling=(), baseline_cases=(), exact_reference=False, log=lambda *_: None
    )
    (row,) = doc["cases"]
    assert row["case"] == 6 and row["cold"]["status"] in ("optimal", "feasible")
    assert row["warm"]["status"] in ("optimal", "feasible")  # the replan 1 s later
    assert doc["planner"]["cold"]["n"] == 1 and doc["planner"]["cold"]["success"] == 1.0
    assert doc["planner"]["warm"]["n"] == 1 and doc["baselines"] == {} and doc["scaling"] == []
    assert doc["planner"]["cold"]["median"] == row["cold"]["time"] > 0.0
