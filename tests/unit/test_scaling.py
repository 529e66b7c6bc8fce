"""Ships at any scale (docs/scaling.md): a froude_scale ship file scales every dimension by
Froude similarity, its dynamics are its model's in similar variables, and its plan in the
scaled port is the model's plan scaled up.

The scaling laws are written out here once more, independently of ``ships.scaling``:
lengths x lam, speeds and times x sqrt(lam), yaw rate and revolutions / sqrt(lam).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely.affinity

from berth_planner_py.errors import InputError
from berth_planner_py.plan_message import to_message
from berth_planner_py.planner import Planner
from berth_planner_py.port import Berth, Port, default_goal, default_port
from berth_planner_py.ships import build_model, load_ship
from berth_planner_py.ships.model import FORCE_NAMES, _forces, mass_properties
from berth_planner_py.ships.wind import fujiwara_coefficients
from berth_planner_py.studies.cases import PAPER_CASES

# state (x0, u, y0, v, psi, r) of the full-scale ship per unit of the model's
STATE_LAW = (1.0, 0.5, 1.0, 0.5, 0.0, -0.5)


def state_up(x, lam):
    k = np.array([lam**p for p in STATE_LAW])
    x = np.asarray(x, float)
    return x * (k if x.ndim == 1 else k[:, None])


def revs_up(ship, a, lam):
    """Actuators of the full-scale ship: angles as they are, revolutions / sqrt(lam)."""
    k = np.array([lam**-0.5 if s.unit == "rps" else 1.0 for s in ship.actuators])
    a = np.asarray(a, float)
    return a * (k if a.ndim == 1 else k[:, None])


@pytest.mark.parametrize("name", ["A", "B"])
def test_full_scale_file_scales_every_dimension(name):
    model, full = load_ship(name), load_ship(f"{name}_full")
    lam = full.froude_ratio
    pm, pf = model["principal"], full["principal"]
    assert pf["L"] == pytest.approx(lam * pm["L"]) and pf["d"] == pytest.approx(lam * pm["d"])
    assert full["rudder"]["A_R"] == pytest.approx(lam**2 * model["rudder"]["A_R"])
    assert full["wind"]["A_L"] == pytest.approx(lam**2 * model["wind"]["A_L"])
    assert full["propeller"]["D"] == pytest.approx(lam * model["propeller"]["D"])
    assert full["hull"] == model["hull"]  # dimensionless coefficients do not change
    mm, mf = mass_properties(model), mass_properties(full)
    assert mf["m"] == pytest.approx(lam**3 * mm["m"]) and mf["IJ"] == pytest.approx(
        lam**5 * mm["IJ"]
    )
    for a, b in zip(model.actuators, full.actuators, strict=True):
        k = lam**-0.5 if a.unit == "rps" else 1.0
        assert (b.lo, b.hi) == pytest.approx((a.lo * k, a.hi * k))
        assert b.rate == pytest.approx(a.rate * k / math.sqrt(lam))  # per second: once more
        assert b.lag == pytest.approx(a.lag * math.sqrt(lam))


@pytest.mark.parametrize("name", ["A", "B"])
def test_full_scale_dynamics_are_froude_similar(name):
    model, full = build_model(name), build_model(f"{name}_full")
    lam = full.params.froude_ratio
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = np.array([0.0, 0.4, 0.0, 0.0, 0.3, 0.0]) + rng.normal(0.0, [1, 0.1, 1, 0.03, 1, 0.01])
        a = np.array([s.lo + (s.hi - s.lo) * rng.uniform() for s in model.params.actuators])
        w = (rng.uniform(0.0, 1.0), rng.uniform(-math.pi, math.pi), *rng.uniform(-0.05, 0.05, 2))
        xd_model = np.array(model.f(x, a, w)).ravel()
        k = math.sqrt(lam)  # speeds, the wind's and the current's too
        w_full = (w[0] * k, w[1], w[2] * k, w[3] * k)
        xd_full = np.array(full.f(state_up(x, lam), revs_up(full.params, a, lam), w_full)).ravel()
        # d(state)/dt at full scale: state's power less a half (time x sqrt(lam))
        expected = xd_model * np.array([lam ** (p - 0.5) for p in STATE_LAW])
        np.testing.assert_allclose(xd_full, expected, rtol=1e-9, atol=1e-14)


@pytest.mark.parametrize("name", ["A", "B"])
def test_scaled_coefficients_give_the_similar_forces(name):
    """The full-scale file's coefficients, evaluated as they are, give the forces of the
    similarity (away from the smoothing widths, which the file cannot scale): a wrongly
    scaled dimension would be off by orders of magnitude."""
    full = build_model(f"{name}_full")
    p, lam = full.params, full.params.froude_ratio
    x = state_up([0.0, 0.35, 0.0, 0.03, 0.2, 0.02], lam)
    a = revs_up(p, [0.25, -0.3, 10.0, 8.0] if name == "A" else [0.2, 8.0], lam)
    w = (0.6 * math.sqrt(lam), 1.0)
    direct = _forces(p, fujiwara_coefficients(p["principal"]["L"], p["wind"]), x, a, w)
    similar = full.forces(x, a, (*w, 0.0, 0.0))
    pr = p["principal"]
    force = 0.5 * pr["rho"] * pr["L"] * pr["d"] * x[1] ** 2  # hydrodynamic force scale [N]
    for i, k in enumerate(FORCE_NAMES):
        floor = 1e-3 * force * (pr["L"] if k.startswith("N") else 1.0)
        tol = max(0.02 * abs(float(direct[k])), floor)
        assert float(similar[i]) == pytest.approx(float(direct[k]), abs=tol), k


def _pond_scaled(lam: float) -> Port:
    pond = default_port()
    g = default_goal()
    water = shapely.affinity.scale(pond.water, lam, lam, origin=(0.0, 0.0))
    goal = type(g)(g.x * lam, g.y * lam, g.psi)
    return Port("inukai_full", pond.source, water, (), (Berth("berth", goal),))


def test_scaled_plan_is_the_model_plan_scaled_up():
    start, wind_deg, wind_speed = PAPER_CASES[1]
    model = Planner("A")
    res_m = model.plan(model.request(start, wind_speed, math.radians(wind_deg)))
    full = Planner("A_full", port=_pond_scaled(load_ship("A_full").froude_ratio))
    lam = full.model.params.froude_ratio
    res_f = full.plan(
        full.request(state_up(start, lam), wind_speed * math.sqrt(lam), math.radians(wind_deg))
    )
    assert res_m.ok and res_f.ok, (res_m.reason, res_f.reason)
    tm, tf = res_m.trajectory, res_f.trajectory
    assert tf.ship == "A_full" and tf.tf == pytest.approx(tm.tf * math.sqrt(lam), rel=1e-3)
    np.testing.assert_allclose(tf.t, tm.t * math.sqrt(lam), rtol=1e-3)
    back = state_up(tf.X, 1.0 / lam)
    np.testing.assert_allclose(back[[0, 2]], tm.X[[0, 2]], atol=0.05)  # m, model scale
    np.testing.assert_allclose(back[[1, 3]], tm.X[[1, 3]], atol=0.005)  # m/s
    np.testing.assert_allclose(back[4], tm.X[4], atol=0.01)  # rad
    np.testing.assert_allclose(revs_up(full.model.params, tf.A, 1.0 / lam), tm.A, atol=0.02)
    assert tf.checks["min_clearance"] == pytest.approx(lam * tm.checks["min_clearance"], rel=0.02)
    assert res_f.checks.passed and res_f.warm_start is not None
    # the full-scale plan verified again through the planner: at its reference scale
    req_f = full.request(state_up(start, lam), wind_speed * math.sqrt(lam), math.radians(wind_deg))
    again_checked = full.verify(req_f, tf)
    assert again_checked.passed and again_checked.length_unit == pytest.approx(lam)
    assert again_checked.min_clearance == pytest.approx(tf.checks["min_clearance"], rel=0.02)
    problem = to_message(tf).problem  # the message validates
    assert problem["froude_scale"]["ratio"] == pytest.approx(lam)
    assert problem["ship"]["name"] == "A_full" and problem["ship"]["L"] == pytest.approx(
        141.1, 1e-3
    )
    assert problem["wind"]["speed"] == pytest.approx(wind_speed * math.sqrt(lam))
    # the warm start goes back in at full scale: a replan 10 s later is warm
    later = full.request(state_up(tm.X[:, 1], lam), wind_speed * math.sqrt(lam), 0.0, stamp=10.0)
    again = full.plan(later, warm_start=res_f.warm_start)
    assert again.trajectory is not None and again.trajectory.solver.init.startswith("previous")


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("name: x\ndescription: y\nfroude_scale: {model: A}\n", "froude_scale"),
        ("name: x\ndescription: y\nfroude_scale: {model: A, ratio: -2}\n", "froude_scale.ratio"),
        (
            "name: x\ndescription: y\nfroude_scale: {model: nope.yaml, ratio: 2}\n",
            "froude_scale.model",
        ),
        ("name: x\ndescription: y\nfroude_scale: {model: A, ratio: 2}\nhull: {}\n", "hull"),
        ("description: y\nfroude_scale: {model: A, ratio: 2}\n", "name"),
    ],
)
def test_bad_froude_scale_files_name_the_field(tmp_path, text, field):
    path = tmp_path / "ship.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        load_ship(str(path))
    assert err.value.field == field


def test_froude_scale_model_path_is_relative_to_the_file(tmp_path):
    (tmp_path / "ships").mkdir()
    (tmp_path / "ships" / "half.yaml").write_text(
        "name: half\ndescription: A at 1:2\nfroude_scale: {model: A, ratio: 2.0}\n"
    )
    (tmp_path / "ships" / "big.yaml").write_text(
        "name: big\ndescription: half at 10:1\nfroude_scale: {model: half.yaml, ratio: 10.0}\n"
    )
    big = load_ship(str(tmp_path / "ships" / "big.yaml"))
    assert big["principal"]["L"] == pytest.approx(60.0) and big.froude_ratio == pytest.approx(20.0)
    assert big.reference.data == load_ship("A").data


def test_the_berthed_rule_scales_with_the_ship():
    from berth_planner_py.acceptance import DOCKING_ACCEPTANCE, docking_acceptance

    assert docking_acceptance(1.0) is DOCKING_ACCEPTANCE
    tol = docking_acceptance(4.0)
    assert tol.position == pytest.approx(4.0 * DOCKING_ACCEPTANCE.position)
    assert tol.speed == pytest.approx(2.0 * DOCKING_ACCEPTANCE.speed)
    assert tol.yaw_rate == pytest.approx(DOCKING_ACCEPTANCE.yaw_rate / 2.0)
    assert tol.heading == DOCKING_ACCEPTANCE.heading


def test_a_cycle_of_froude_scale_files_is_an_error(tmp_path):
    (tmp_path / "a.yaml").write_text(
        "name: a\ndescription: x\nfroude_scale: {model: b.yaml, ratio: 2}\n"
    )
    (tmp_path / "b.yaml").write_text(
        "name: b\ndescription: x\nfroude_scale: {model: a.yaml, ratio: 2}\n"
    )
    with pytest.raises(InputError) as err:
        load_ship(str(tmp_path / "a.yaml"))
    assert err.value.field == "froude_scale.model" and "cycle" in str(err.value)
