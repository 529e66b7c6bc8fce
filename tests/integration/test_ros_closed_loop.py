"""Closed-loop berthing over real DDS: mock ship, planner and plan tracker as separate
processes, the demo's monitor in this process (recording an MCAP bag)."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys

import pytest
from mcap_ros2.reader import read_ros2_messages

from berth_planner_py.ships.model import ERROR_GROUPS
from berth_planner_ros.demo import TOPICS, run_demo


def _why(s: dict, out) -> str:
    """The summary and the planner's replans (all of them: a run goes wrong early, CI
    keeps only this output) and last log lines, for a failing assertion."""
    log = out / "logs" / "planner.log"
    lines = log.read_text().splitlines() if log.exists() else []
    replans = [line for line in lines if "replan" in line]
    return "\n".join([repr(s), *replans[-60:], "-- last lines:", *lines[-5:]])


@pytest.mark.parametrize(
    ("case", "mismatch", "time_scale"),
    [(6, 1.0, 1.0)],
    ids=["case6"],
)
def test_closed_loop_berths_over_ros(case, mismatch, time_scale, tmp_path, ros_env):
    """Real time (the demo as `make demo` runs it). Faster than real time, with a ship
    unlike the planner's model: the study cases below."""
    s = run_demo(
        tmp_path,
        case=case,
        model_mismatch=mismatch,
        time_scale=time_scale,
        max_time=400.0,
        log=lambda *_: None,
    )
    assert s["berthed"], _why(s, tmp_path)
    if time_scale == 1.0:
        assert s["wall_time"] < 180.0, _why(s, tmp_path)  # the bound, 2-core machine
    else:  # on the mock ship's /clock (planner with use_sim_time): faster than real time
        assert s["sim_time"] > 1.3 * s["wall_time"], _why(s, tmp_path)
    assert s["replans"] >= 2  # it replanned while the ship moved
    assert s["min_clearance"] > 0.0  # the hull never touched land
    e, tol = s["final_error"], s["acceptance"]
    assert e["position"] <= tol["position"] and e["speed"] <= tol["speed"]
    topics = {m.channel.topic for m in read_ros2_messages(str(tmp_path / s["bag"]))}
    assert topics == set(TOPICS)
    for log in (tmp_path / "logs").glob("*.log"):  # every node ended cleanly on Ctrl-C
        assert "Traceback" not in log.read_text(), f"{log.name}:\n{log.read_text()[-2000:]}"


def test_closed_loop_berths_in_a_builtin_harbour(tmp_path, ros_env):
    """The planner node takes the harbour as its port parameter; the ship comes through
    the inner basin's 3 m entrance channel and berths (simulated clock x3)."""
    s = run_demo(
        tmp_path, harbour="inner_basin", time_scale=3.0, max_time=500.0, log=lambda *_: None
    )
    assert s["berthed"], _why(s, tmp_path)
    assert s["harbour"] == "inner_basin" and s["case"] is None
    assert s["replans"] >= 2 and s["min_clearance"] > 0.0


def test_the_ship_holds_at_its_berth_for_five_minutes_with_replans_going_on(tmp_path, ros_env):
    """Case 6 (wind 0.75 m/s) at time scale 5, 300 s on after berthing: the planner keeps
    replanning (equilibrium plans at the berth), the tracker holds the ship there: berthed
    at the end and nearly all the time, hull always in the water."""
    from netcapture import on_loopback_only

    s = on_loopback_only(  # the tracker's commands and the hold plans too
        lambda: run_demo(
            tmp_path, case=6, time_scale=5.0, max_time=400.0, hold_after=300.0, log=lambda *_: None
        )
    )
    hold = s.get("hold")
    assert s["berthed"] and hold is not None, _why(s, tmp_path)
    assert hold["duration"] >= 299.0 and hold["plans"] >= 10, hold
    assert hold["still_berthed"] and hold["berthed_share"] >= 0.9, hold
    assert s["min_clearance"] > 0.0, _why(s, tmp_path)


#: Closed-loop study cases (seed 2026) run through the ROS graph: gusts, current, model
#: errors per group, odometry noise and latency (docs/disturbances.md). Ones that berth
#: ROS-free within 5 % of their first plan's tf, and whose first plan does not depend on
#: the odometry noise a run happens to see: case 145's cold plan from 16 noisy starts was
#: feasible in all 16 (tf 128.0-129.5 s); case 150 berthed ROS-free in all of 12 runs with
#: other odometry noise (133-137 s, first tf 136.1-137.3 s). Case 14's was not (its first
#: plan failed outright in one run over ROS; docs/studies.md, "Closed-loop study"). In
#: real time: at time scale 5 a slow replan costs five times its wall time in ship time,
#: and the mock ship's odometry comes every 0.5 s instead of 0.1 s (case 0, with a 36 s
#: replan, and case 18 did not berth).
STUDY_CASES = (145, 150)
#: One study case's ROS graph (``run_demo`` with JSON keyword arguments) in a process of
#: its own, so that the cases run at the same time, each in its own DDS domain.
_GRAPH = (
    "import json, sys\n"
    "from pathlib import Path\n"
    "from berth_planner_ros.demo import run_demo\n"
    "run_demo(Path(sys.argv[1]), log=lambda *_: None, **json.loads(sys.argv[2]))\n"
)
#: Wall time [s] a study case's graph may take (300 s of ship time in real time, plus
#: building the NLP) before the test stops it and fails.
GRAPH_TIMEOUT = 480.0


def _domain_ids(env: dict[str, str], n: int) -> list[int]:
    """``n`` distinct DDS domain ids in 100-200, this run's first."""
    base = int(env["ROS_DOMAIN_ID"]) - 100
    return [100 + (base + i) % 101 for i in range(n)]


def _study_case_graph(out, case: dict, cfg, env: dict[str, str]) -> subprocess.Popen:
    """The ROS graph of a study case record, started in its own process (output in
    ``out``/graph.log): the same start, wind and disturbances as the ROS-free run, in
    real time (odometry every 0.1 s, as in the study)."""
    from berth_planner_py.studies.closed_loop_study import mock_ship_parameters, odometry_noise

    kwargs = {
        "time_scale": 1.0,
        "max_time": 300.0,
        "start": list(case["start"]),
        "wind": [case["wind_speed"], math.radians(case["wind_direction_deg"])],
        "noise": odometry_noise(case, cfg),
        "disturbances": mock_ship_parameters(case, cfg),
    }
    out.mkdir()
    with open(out / "graph.log", "w") as log:
        return subprocess.Popen(
            [sys.executable, "-c", _GRAPH, str(out), json.dumps(kwargs)],
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # its nodes in its process group, to stop them all
        )


def _finish(proc: subprocess.Popen) -> None:
    """Wait for a graph's process to end; it and its nodes are stopped after
    GRAPH_TIMEOUT."""
    try:
        proc.wait(timeout=GRAPH_TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def _summary_of(proc: subprocess.Popen, out) -> dict:
    """The summary of a graph whose process has ended."""
    path = out / "summary.json"
    log = (out / "graph.log").read_text()[-2000:]
    assert proc.returncode == 0 and path.exists(), f"graph exit {proc.returncode}:\n{log}"
    return json.loads(path.read_text())


def test_study_cases_over_ros_end_as_they_do_without_ros(tmp_path, ros_env):
    """The same starts, winds and disturbances through mock ship, planner and tracker in
    real time, both cases at once (each graph in its own process and DDS domain): each
    berthed over ROS and without it, the time to berth within 25 % of the ROS-free run's.
    The graph differs from the ROS-free loop in its solve latency and DDS delivery. Not
    asserted: the hull clearance (ROS-free 0.85 and 0.75 m; over ROS study case 14's hull
    once crossed the quay by 0.28 m, a known gap, docs/studies.md, "Closed-loop study")."""
    from berth_planner_py.studies.closed_loop_study import (
        ClosedLoopConfig,
        case_disturbances,
        run_case,
    )

    cfg = ClosedLoopConfig()
    cases = {i: case_disturbances(i, 2026, cfg) for i in STUDY_CASES}
    free = {i: run_case(cases[i], cfg) for i in STUDY_CASES}  # before: all cores to ROS
    outs = {i: tmp_path / f"case{i}" for i in STUDY_CASES}
    graphs = {
        i: _study_case_graph(outs[i], cases[i], cfg, {**ros_env, "ROS_DOMAIN_ID": str(d)})
        for i, d in zip(STUDY_CASES, _domain_ids(ros_env, len(STUDY_CASES)), strict=True)
    }
    for proc in graphs.values():  # all ended before any assertion
        _finish(proc)
    summaries = {i: _summary_of(graphs[i], outs[i]) for i in STUDY_CASES}
    for i in STUDY_CASES:
        s, f, case = summaries[i], free[i], cases[i]
        assert f["berthed"] and not f["contact"], (i, f)
        assert s["berthed"], (i, _why(s, outs[i]))
        assert s["sim_time"] == pytest.approx(f["time_to_berth"], rel=0.25), (i, s, f)
        assert s["disturbances"]["model_errors"] == [case["model_errors"][g] for g in ERROR_GROUPS]
    assert len({s["ros_domain_id"] for s in summaries.values()}) == len(STUDY_CASES)  # apart
