"""`berth-planner simulate`: end states of the issue's examples, JSON layout, clear errors."""

from __future__ import annotations

import json

import pytest

from berth_planner_py.cli import main


def run(tmp_path, *args):
    out = tmp_path / "s.json"
    code = main(["simulate", *args, "--out", str(out)])
    return code, (json.loads(out.read_text()) if out.exists() else None)


def test_ship_B_straight_run_ends_at_published_speed(tmp_path):
    code, doc = run(
        tmp_path,
        "--ship",
        "B",
        "--start",
        "0,0,0,0,0,0",
        "--hold",
        "n_prop=10,delta=0",
        "--duration",
        "400",
    )
    assert code == 0
    assert doc["states"]["u"][-1] == pytest.approx(0.398, rel=0.02)
    assert abs(doc["states"]["v"][-1]) < 1e-3 and abs(doc["states"]["r"][-1]) < 1e-4
    assert set(doc["actuators"]) == {"delta", "n_prop"}
    n = len(doc["t"])
    assert all(len(v) == n for v in doc["states"].values())
    assert doc["t"][-1] == pytest.approx(400.0)


def test_ship_A_straight_run(tmp_path):
    code, doc = run(
        tmp_path,
        "--ship",
        "A",
        "--start",
        "0,0,0,0,0,0",
        "--hold",
        "n_prop=10,delta_port=0,delta_stbd=0",
        "--duration",
        "400",
    )
    assert code == 0
    assert doc["states"]["u"][-1] == pytest.approx(0.49, rel=0.02)


def test_piecewise_commands_file_and_wind(tmp_path):
    cmd = tmp_path / "cmd.json"
    cmd.write_text(
        json.dumps({"t": [0, 50], "commands": {"delta": [0.0, 0.2], "n_prop": [10, 10]}})
    )
    code, doc = run(
        tmp_path,
        "--ship",
        "B",
        "--start",
        "0,0.3,0,0,0,0",
        "--commands",
        str(cmd),
        "--duration",
        "100",
        "--dt",
        "0.1",
        "--wind-speed",
        "1",
        "--wind-dir-deg",
        "90",
    )
    assert code == 0
    d = doc["actuators"]["delta"]
    assert d[0] == pytest.approx(0.0) and d[-1] == pytest.approx(0.2, abs=1e-3)
    assert doc["states"]["r"][-1] > 0  # rudder to starboard turns to starboard


@pytest.mark.parametrize(
    "args, field",
    [
        (["--hold", "n_foo=1"], "hold.n_foo"),
        (["--hold", "delta=5"], "hold.delta"),  # outside the physical range
        (["--hold", "delta=nan"], "hold.delta"),
        (["--hold", "n_prop=10", "--start", "0,nan,0,0,0,0"], "start.u"),
        (["--hold", "n_prop=10", "--start", "0,0,0"], "start"),
        (["--hold", "n_prop=10", "--duration", "-4"], "duration"),
        (["--hold", "n_prop=10", "--wind-speed", "-1"], "wind_speed"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, args, field):
    base = {"--start": "0,0,0,0,0,0", "--duration": "10"}
    merged = dict(base)
    i = 0
    extra = []
    while i < len(args):
        if args[i] in base:
            merged[args[i]] = args[i + 1]
        else:
            extra += args[i : i + 2]
        i += 2
    flat = [x for kv in merged.items() for x in kv]
    code, _ = run(tmp_path, "--ship", "B", *flat, *extra)
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"error: {field}" in err[0]
