"""The closed-loop study (studies/closed_loop_study.py): cases drawn from the seed alone,
the same report locally and on Dask, the fields a user reads, bad options refused."""

from __future__ import annotations

import json
import math

import pytest

from berth_planner_py.cli import main
from berth_planner_py.ships.model import ERROR_GROUPS
from berth_planner_py.studies.closed_loop_study import (
    ClosedLoopConfig,
    case_disturbances,
    comparable,
    disturbances_of,
    run_closed_loop_study,
)

#: Short runs (the loop stops at max_time): what is compared is the executor, not berthing.
SHORT = ClosedLoopConfig(max_time=25.0, replan_solve_time=60.0)


def test_a_case_is_drawn_from_its_seed_and_index_within_the_configured_ranges():
    cfg = ClosedLoopConfig()
    a, b = case_disturbances(3, 2026, cfg), case_disturbances(3, 2026, cfg)
    assert a == b
    assert case_disturbances(4, 2026, cfg) != a
    assert 0.0 <= a["current_speed"] <= cfg.max_current
    assert 0.0 <= a["wind_speed"] <= cfg.max_wind
    assert set(a["model_errors"]) == set(ERROR_GROUPS)
    assert all(abs(f - 1.0) <= cfg.model_error for f in a["model_errors"].values())
    d = disturbances_of(a, cfg)
    assert d.gusts.intensity == cfg.gust_intensity
    assert d.gusts.mean_direction == pytest.approx(math.radians(a["wind_direction_deg"]))
    assert d.sensing.latency == cfg.latency


def _same(a, b) -> bool:
    """Equal reports: the same keys, outcomes and counts; numbers within 1e-3 (relative
    or absolute), since a closed loop carries the last bits of two processes' arithmetic
    (BLAS threads, compiled or interpreted CasADi) into its continuous results."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == pytest.approx(b, rel=1e-3, abs=1e-3)
    return a == b


def test_local_and_dask_reports_match(tmp_path):
    distributed = pytest.importorskip("distributed")
    local = run_closed_loop_study(
        2,
        seed=7,
        feedback=("tracked", "replan"),
        cfg=SHORT,
        out=tmp_path / "local",
        progress=False,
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
        remote = run_closed_loop_study(
            2,
            seed=7,
            feedback=("tracked", "replan"),
            scheduler=client,
            cfg=SHORT,
            progress=False,
        )
    assert _same(comparable(local), comparable(remote))
    assert remote["timing"]["executor"] == "dask"
    saved = json.loads((tmp_path / "local" / "report.json").read_text())
    assert saved["n"] == 2 and saved["seed"] == 7 and 0.0 <= saved["berthed_share"] <= 1.0
    assert isinstance(saved["hull_contacts"], int)
    for c in saved["cases"]:
        for key in ("berthed", "contact", "min_clearance", "time_to_berth", "first_plan_tf"):
            assert key in c
        assert set(c["disturbances"]["model_errors"]) == set(ERROR_GROUPS)
        assert c["outcome"] in ("berthed", "under way at max_time", "stopped before the berth")
    modes = [row["feedback"] for row in saved["feedback_comparison"]]
    assert modes == ["tracked", "replan"]
    for name in ("report.md", "closed_loop.png"):
        assert (tmp_path / "local" / name).stat().st_size > 0


@pytest.mark.parametrize(("args", "field"), [
    (["--feedback", "tracked,psychic"], "feedback"),
    (["--feedback", "tracked,tracked"], "feedback"),
    (["--max-current", "-0.1"], "max_current"),
    (["--n", "0"], "n"),
    (["--scheduler", "localhost:8786"], "scheduler"),
    (["--replan-iterations", "0"], "replan_iterations"),
])  # fmt: skip
def test_bad_study_options_exit_2_naming_the_field(tmp_path, capsys, args, field):
    code = main(["closed-loop-study", *args, "--out", str(tmp_path / "out")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0], err
    assert not (tmp_path / "out").exists()


def test_a_thruster_found_stopped_is_planned_without_from_then_on():
    """Paper case 4 with the bow thruster stopped from 20 s on: the loop finds it once the
    tracker asks it for thrust (case 4's plans use it from the start, so within a second),
    says so, and every plan it makes afterwards keeps the thruster at 0."""
    from berth_planner_py.closed_loop import run_closed_loop
    from berth_planner_py.disturbances import ActuatorFault, Disturbances

    logs: list[str] = []
    stopped = Disturbances(faults=(ActuatorFault("thruster_stops", at=20.0),))
    res = run_closed_loop("A", case=4, max_time=60.0, disturbances=stopped, log=logs.append)
    s = res.summary
    assert s["lost_actuators"] == ["n_bt"] and "n_bt" in s["actuator_faults"]
    found = s["actuator_faults"]["n_bt"]
    assert any("n_bt does not follow its commands" in line for line in logs)
    after = [p for p in res.plans if p.stamp >= found]
    assert after, "no plan after the detection"
    for plan in after:
        assert plan.problem["lost_actuators"] == ["n_bt"]
        assert abs(plan.actuator("n_bt")).max() == 0.0


def test_the_loop_takes_a_planner_built_before_only_for_its_ship_and_without_options():
    """A study worker hands its planner to each case; one for another ship, or a planner
    and options at once (which would be ignored), is refused naming the field."""
    from berth_planner_py.closed_loop import run_closed_loop
    from berth_planner_py.errors import InputError
    from berth_planner_py.planner import Planner
    from berth_planner_py.problem import PlannerOptions

    planner = Planner("A")
    with pytest.raises(InputError) as e:
        run_closed_loop("A", planner=planner, options=PlannerOptions(n_segments=20))
    assert e.value.field == "options"
    with pytest.raises(InputError) as e:
        run_closed_loop("B", planner=planner)
    assert e.value.field == "planner" and "'A'" in str(e.value)
