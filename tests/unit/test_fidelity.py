"""The fidelity report (docs/fidelity.md): the published piecewise model reproduces the
sanity table on its own, and the smoothed model stays within the target outside the bands
around the switches, for both ships."""

from __future__ import annotations

import json
import math

import pytest

from berth_planner_py.cli import main
from berth_planner_py.fidelity import reference
from berth_planner_py.fidelity.report import TARGET, component_table, sanity_rows
from berth_planner_py.ships import build_model

DEG = math.pi / 180


def published(model, u=0.0, v=0.0, r=0.0, wind=(0.0, 0.0), **act):
    a = [act.get(n, 0.0) for n in model.actuator_names]
    return reference.forces(model, [0.0, u, 0.0, v, 0.0, r], a, wind)[0]


def test_reference_model_reproduces_the_sanity_table():
    """Rows 5, 7, 9, 10, 11, 13, 14 of docs/ship_model.md's table, without any smoothing."""
    A, B = build_model("A"), build_model("B")
    f = published(B, u=0.3, delta=10 * DEG, n_prop=10.0)
    assert f["Y_R"] == pytest.approx(-0.266, rel=0.01)
    assert f["N_R"] == pytest.approx(0.387, rel=0.01)
    f = published(A, n_prop=10.0)
    assert f["X_P"] == pytest.approx(2.800, rel=2e-3)
    assert f["N_R"] == pytest.approx(0.247, rel=0.01)
    f = published(A, u=0.3, n_prop=10.0, delta_port=20 * DEG, delta_stbd=20 * DEG)
    assert (f["X_R"], f["Y_R"], f["N_R"]) == pytest.approx((-0.61, -2.29, 3.28), rel=0.01)
    f = published(A, u=0.3, n_bt=20.0)
    assert (f["Y_BT"], f["N_BT"]) == pytest.approx((0.114, 0.231), abs=2e-3)
    assert published(A, u=0.7, n_bt=20.0)["Y_BT"] == 0.0  # above the cut-off
    f = published(B, wind=(2.0, 45 * DEG))
    assert (f["X_A"], f["Y_A"], f["N_A"]) == pytest.approx((-0.220, -0.966, -0.312), abs=2e-3)
    assert published(A, v=0.1)["Y_H"] == pytest.approx(-2.121, rel=2e-3)
    assert published(B, r=0.05)["N_H"] == pytest.approx(-0.402, rel=3e-3)


def test_reference_marks_points_near_a_switch():
    B = build_model("B")
    near = reference.forces(B, [0.0, 0.01, 0.0, 0.0, 0.0, 0.0], [0.0, 10.0], (0.0, 0.0))[1]
    assert near["propeller"] and near["rudder"]  # u = 0.01 m/s: inside the u band
    near = reference.forces(B, [0.0, 0.4, 0.0, 0.05, 0.0, 0.0], [0.1, 10.0], (0.0, 0.0))[1]
    assert not near["propeller"] and not near["hull"]


@pytest.mark.parametrize("ship", ["A", "B"])
def test_smoothed_model_within_target_outside_the_bands(ship):
    """Fails when a smoothing width grows past what the target allows (docs/fidelity.md)."""
    rows = component_table(build_model(ship), n=2048, seed=1)
    assert {r["component"] for r in rows} >= {"X_H", "X_P", "X_R", "Y_R", "N_R", "X_A"}
    worst = {r["component"]: r["max_error_outside"] for r in rows}
    assert max(worst.values()) <= TARGET, worst


def test_ship_B_astern_and_low_ahead_rows_follow_the_published_branches():
    """Hachii's side force astern and Kitagawa's rudder inflow ahead with K_T <= 0, within
    2 % or 0.5 mN (the floor of the rudder's squared inflow, (0.01 m/s)^2, shows where the
    inflow is 0.04 m/s). The rows at u = 0 sit on the published model's jump in u and are
    not compared."""
    rows = [r for r in sanity_rows(build_model("B")) if "u 0 " not in r["row"] + " "]
    assert len(rows) >= 20
    for r in rows:
        assert r["smoothed"] == pytest.approx(r["reference"], rel=0.02, abs=5e-4), r


def test_fidelity_command_writes_the_report(tmp_path, capsys):
    assert (
        main(["fidelity", "--ship", "B", "--points", "256", "--no-runs", "--out", str(tmp_path)])
        == 0
    )
    rep = json.loads((tmp_path / "fidelity_shipB.json").read_text())
    assert rep["ship"] == "B" and rep["points"] == 256 and rep["meets_target"]
    assert "| N_P |" in (tmp_path / "fidelity_shipB.md").read_text()


def test_a_wider_smoothing_shows_as_a_missed_target(tmp_path, capsys):
    """The report (and so the test above) sees a width grown past the target's bound."""
    argv = ["fidelity", "--ship", "B", "--points", "1024", "--no-runs", "--out", str(tmp_path)]
    assert main([*argv, "--width", "W_JS=0.1"]) == 1
    rep = json.loads((tmp_path / "fidelity_shipB_W_JS0.1.json").read_text())
    assert rep["widths"] == {"W_JS": 0.1} and not rep["meets_target"]
    worst = {r["component"]: r["max_error_outside"] for r in rep["components"]}
    assert worst["N_P"] > TARGET
    from berth_planner_py.ships import propeller

    assert propeller.W_JS == 0.01  # restored after the report


@pytest.mark.parametrize(
    ("argv", "field"),
    [
        (["--points", "1000"], "points"),
        (["--ship", "B_full"], "ship"),
        (["--width", "W_FOO=1"], "width"),
        (["--width", "W_JS=abc"], "width"),
        (["--width", "W_JS=-1"], "width.W_JS"),
    ],
)
def test_fidelity_command_refuses_bad_input(tmp_path, capsys, argv, field):
    assert main(["fidelity", *argv, "--out", str(tmp_path)]) == 2
    assert f"error: {field}:" in capsys.readouterr().err
