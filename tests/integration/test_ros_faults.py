"""Faults injected into the closed loop over real DDS (docs/ros_interface.md, "Faults"):
the expected safe behaviour of each, asserted. Loopback only; where raw capture is
possible here, no RTPS packet leaves the machine during the fault either."""

from __future__ import annotations

import pytest
from netcapture import on_loopback_only

from berth_planner_ros.demo import run_demo


def _why(s: dict, out) -> str:
    logs = out / "logs"
    tails = []
    for name in (
        "planner.log",
        "planner_restarted.log",
        "mock_ship.log",
        "mock_ship_restarted.log",
        "tracker.log",
    ):
        if (logs / name).exists():
            tails += [f"--- {name}", *(logs / name).read_text().splitlines()[-12:]]
    return "\n".join([repr(s), *tails])


def _case6_x5(tmp_path, **fault) -> dict:
    """Paper case 6 over DDS, mock ship at time scale 5, with ``fault`` (run_demo's fault
    arguments); no RTPS datagram may leave loopback meanwhile, and no node may end with a
    traceback (a fault is survived; the demo's Ctrl-C at the end is a clean stop)."""
    s = on_loopback_only(
        lambda: run_demo(
            tmp_path, case=6, time_scale=5.0, max_time=400.0, log=lambda *_: None, **fault
        )
    )
    for log in (tmp_path / "logs").glob("*.log"):
        assert "Traceback" not in log.read_text(), f"{log.name}:\n{log.read_text()[-2000:]}"
    return s


def test_a_planner_killed_mid_approach_is_restarted_and_the_ship_berths(tmp_path, ros_env):
    """SIGKILL of the planner after 3 plans, 8 s (wall) dead, started again, ship at time
    scale 5: the ship follows its last plan meanwhile; the new planner takes the plan the
    ship follows and its actuators, plans on at once, and the ship berths without its
    hull leaving the water."""
    s = _case6_x5(tmp_path, kill_planner_after=3, planner_down=8.0)
    outage = s["planner_outage"]
    assert outage["plans_before_restart"] == 3 and "restarted_at_sim" in outage, _why(s, tmp_path)
    assert s["berthed"] and outage["plans_after_restart"] >= 1, _why(s, tmp_path)
    assert s["min_clearance"] > 0.0, _why(s, tmp_path)  # the hull never touched land
    restarted = (tmp_path / "logs" / "planner_restarted.log").read_text()
    assert "planning on from it" in restarted  # it took the ship's plan, not a cold guess


def test_with_the_planner_down_the_tracker_berths_the_ship_and_holds_it(tmp_path, ros_env):
    """SIGKILL of the planner after 3 plans and 25 s (wall) dead at time scale 5: 125 s of
    the ship's time without a planner, longer than the rest of its plan. The tracker
    keeps the ship on that plan and holds it at the berth: it berths, hull in the water
    (open loop the ship drifted 4.9 m off its plan and onto the pier in such an outage)."""
    s = _case6_x5(tmp_path, kill_planner_after=3, planner_down=25.0)
    outage = s["planner_outage"]
    assert s["tracking"] and "killed_at_sim" in outage, _why(s, tmp_path)
    assert s["berthed"] and s["min_clearance"] > 0.0, _why(s, tmp_path)
    assert outage["plans_after_restart"] == 0  # berthed on the last plan, no planner


@pytest.mark.parametrize("duration", [5.0, 30.0])
def test_an_odometry_dropout_is_survived_and_the_ship_berths(duration, tmp_path, ros_env):
    """No odometry, wind or actuator reports for 5 s or 30 s (the ship's time, time scale
    5) from 20 s after the first plan: the planner refuses to plan from stale odometry,
    the tracker, without measurements, falls silent and the ship follows its plan open
    loop; when odometry returns, tracking and replanning resume and the ship berths."""
    s = _case6_x5(tmp_path, odom_gap=(20.0, duration))
    assert s["odom_gap"]["duration"] == duration
    assert s["berthed"] and s["min_clearance"] > 0.0, _why(s, tmp_path)
    if duration > 10.0:  # a periodic replan (every 10 s) fell into the gap
        assert "odometry is stale" in (tmp_path / "logs" / "planner.log").read_text()


def test_a_mock_ship_killed_and_restarted_gets_planned_for_on_its_new_clock(tmp_path, ros_env):
    """SIGKILL of the mock ship after 3 plans, started again 3 s (wall) later as a new
    simulation (at the start, waiting for a plan, on a new clock; time scale 5): the
    planner takes the new clock after 2 s, drops the plans of the old one, plans at once
    from the ship's new state, and the ship berths, hull in the water."""
    s = _case6_x5(tmp_path, kill_ship_after=3, ship_down=3.0)
    outage = s["ship_outage"]
    assert "restarted_at_sim" in outage and outage["plans_before_restart"] >= 3
    assert s["berthed"] and s["min_clearance"] > 0.0, _why(s, tmp_path)
    assert outage["plans_after_restart"] >= 1, _why(s, tmp_path)
    planner = (tmp_path / "logs" / "planner.log").read_text()
    assert "the ship's clock restarted" in planner


def test_a_start_no_plan_can_leave_ends_the_demo_with_no_valid_plan(tmp_path, ros_env):
    """A start outside the water: the planner refuses every request, the mock ship holds
    its clock waiting for a first plan; the demo ends after ``first_plan_wait`` (wall)
    saying why, instead of waiting for ever."""
    s = run_demo(
        tmp_path,
        start=[60.0, 0.0, 60.0, 0.0, 0.0, 0.0],
        max_time=50.0,
        first_plan_wait=15.0,
        log=lambda *_: None,
    )
    assert s["stop_reason"] == "no valid plan" and not s["berthed"], _why(s, tmp_path)
    assert s["replans"] == 0 and s["wall_time"] < 60.0, _why(s, tmp_path)
    assert "not inside the port's water" in (tmp_path / "logs" / "planner.log").read_text()
