"""Ship description files: built-ins load, bad files give one clear error naming the key."""

from __future__ import annotations

import copy
import math

import pytest
import yaml

from berth_planner_py.errors import InputError
from berth_planner_py.ships import build_model, load_ship, parse_ship
from berth_planner_py.ships.params import DATA_DIR


def raw(name="A"):
    return yaml.safe_load((DATA_DIR / f"{name}.yaml").read_text())


def test_builtins_load_with_paper_saturation():
    a = {s.name: s for s in load_ship("A").actuators}
    assert math.degrees(a["delta_stbd"].lo) == pytest.approx(-15.05)
    assert math.degrees(a["delta_stbd"].hi) == pytest.approx(89.25)
    assert math.degrees(a["delta_port"].lo) == pytest.approx(-89.25)
    assert a["n_prop"].fixed == 10.0 and a["n_bt"].hi == pytest.approx(20.25)
    b = {s.name: s for s in load_ship("B").actuators}
    assert math.degrees(b["delta"].hi) == pytest.approx(15.05)
    assert b["n_prop"].lo == -10.0 and b["n_prop"].hi == 10.0


def test_literal_profile_caps_vectwin_at_45_deg():
    a = {s.name: s for s in load_ship("A", saturation_profile="literal").actuators}
    assert math.degrees(a["delta_stbd"].hi) == pytest.approx(45.15)
    assert math.degrees(a["delta_port"].lo) == pytest.approx(-45.15)


@pytest.mark.parametrize("ship", ["A", "B", "A_full", "B_full"])
def test_paper_and_full_profiles(ship):
    """'paper' is the default envelope; 'full' the hardware ranges (docs/ship_model.md,
    "Actuators")."""
    paper = load_ship(ship, "paper").actuators
    assert [(s.lo, s.hi) for s in paper] == [(s.lo, s.hi) for s in load_ship(ship).actuators]
    for s in load_ship(ship, "full").actuators:
        assert (s.lo, s.hi) == (s.phys_lo, s.phys_hi), s.name
    b = {s.name: s for s in load_ship("B", "full").actuators}
    assert math.degrees(b["delta"].hi) == pytest.approx(35.0) and b["n_prop"].lo == -20.0


def test_an_unknown_profile_names_the_profiles_there_are():
    with pytest.raises(InputError) as exc:
        load_ship("B", "fast")
    assert exc.value.field == "saturation_profile" and "paper, full" in exc.value.reason


def test_user_file_path(tmp_path):
    p = tmp_path / "myship.yaml"
    d = raw("B")
    d["name"] = "mine"
    p.write_text(yaml.safe_dump(d))
    assert build_model(str(p)).name == "mine"


@pytest.mark.parametrize(
    "mutate, field",
    [
        (lambda d: d["hull"].pop("Yv"), "hull.Yv"),
        (lambda d: d["hull"].__setitem__("Yvv", 0.1), "hull.Yvv"),
        (lambda d: d["principal"].__setitem__("L", 3000.0), "principal.L"),
        (lambda d: d["principal"].__setitem__("B", float("nan")), "principal.B"),
        (lambda d: d["principal"].__setitem__("d", True), "principal.d"),
        (lambda d: d["rudder"]["R_S"].pop(), "rudder.R_S"),
        (
            lambda d: d["actuators"]["n_bt"].__setitem__("range", [5.0, -5.0]),
            "actuators.n_bt.range",
        ),
        (lambda d: d["actuators"].__setitem__("n_stern", {}), "actuators.n_stern"),
        (lambda d: d["saturation"].__setitem__("default", "nope"), "saturation.default"),
        (
            lambda d: d["saturation"]["profiles"]["braking"].__setitem__("n_bt", [0.0, 1.0]),
            "saturation.profiles.braking.n_bt[0]",
        ),
        (lambda d: d["propeller"].__setitem__("model", "kort"), "propeller.model"),
        (
            lambda d: d["saturation"]["profiles"].__setitem__("braking", "nope"),
            "saturation.profiles.braking",
        ),
    ],
)
def test_bad_ship_files_name_the_field(mutate, field):
    d = copy.deepcopy(raw("A"))
    mutate(d)
    with pytest.raises(InputError) as exc:
        parse_ship(d)
    assert exc.value.field == field


def test_unknown_ship_name():
    with pytest.raises(InputError, match="neither a built-in ship"):
        load_ship("C")


def test_mismatch_scales_coefficients():
    base = build_model("A")
    m = build_model("A", mismatch={"hull": 1.1})
    assert m.params["hull"]["Yv"] == pytest.approx(1.1 * base.params["hull"]["Yv"])
    assert m.params["rudder"]["A_R"] == base.params["rudder"]["A_R"]
    with pytest.raises(InputError):
        build_model("A", mismatch={"hulls": 1.1})
