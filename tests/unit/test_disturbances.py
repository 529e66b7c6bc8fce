"""Disturbances of the simulated ship (disturbances.py, plant.py): gusts of the stated
intensity, a current the hull drifts with, model errors by group, sensing with latency
and dropouts, actuator faults, and the planner's wind estimate."""

from __future__ import annotations

import math

import numpy as np
import pytest

from berth_planner_py.actuators import ActuatorWatch
from berth_planner_py.disturbances import (
    LATERAL_RATIO,
    MAX_READINGS,
    ActuatorFault,
    Current,
    CurrentEstimator,
    Disturbances,
    Gusts,
    Sensing,
    WindEstimator,
    sample_errors,
)
from berth_planner_py.errors import InputError
from berth_planner_py.plant import Plant
from berth_planner_py.ships.model import ERROR_GROUPS, IPSI, IU, IV, IX, IY, build_model
from berth_planner_py.simulate import limits

T_LONG = np.arange(0.0, 40000.0, 0.5)


def test_gusts_have_the_stated_turbulence_intensity_and_turn_the_wind():
    g = Gusts(0.8, 1.0, intensity=0.2, seed=4)
    du, dv = g.fluctuation(T_LONG)
    assert np.std(du) == pytest.approx(0.2 * 0.8, rel=0.15)
    assert np.std(dv) == pytest.approx(LATERAL_RATIO * 0.2 * 0.8, rel=0.15)
    w = g.at(T_LONG)
    assert np.mean(w[:, 0]) == pytest.approx(0.8, rel=0.05)
    turn = np.angle(np.exp(1j * (w[:, 1] - 1.0)))
    assert 0.05 < np.std(turn) < 0.3  # about atan(0.8 * 0.2)


def test_gusts_are_reproducible_by_seed_and_steady_without_turbulence():
    t = np.linspace(0.0, 100.0, 11)
    assert np.array_equal(Gusts(0.5, 0.0, 0.2, seed=1).at(t), Gusts(0.5, 0.0, 0.2, seed=1).at(t))
    assert not np.allclose(Gusts(0.5, 0.0, 0.2, seed=1).at(t), Gusts(0.5, 0.0, 0.2, seed=2).at(t))
    assert np.allclose(Gusts(0.5, 2.0, 0.0).at(t), [[0.5, 2.0]] * 11)


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: Gusts(-1.0, 0.0), "gusts.mean_speed"),
        (lambda: Gusts(1.0, 0.0, intensity=math.nan), "gusts.intensity"),
        (lambda: Current(0.05, 0.0, period=0.0), "current.period"),
        (lambda: Sensing(latency=-0.1), "sensing.latency"),
        (lambda: Sensing(dropouts=((5.0, -1.0),)), "sensing.dropouts"),
        (lambda: ActuatorFault("rudder_falls_off", 10.0), "fault.kind"),
        (lambda: Disturbances(errors={"keel": 1.1}), "errors"),
        (lambda: WindEstimator(-1.0), "wind_window"),
        (lambda: CurrentEstimator(math.nan), "current_window"),
        (lambda: Sensing(current=-0.1), "sensing.current"),
    ],
)
def test_bad_disturbance_settings_name_the_field(make, field):
    with pytest.raises(InputError) as e:
        make()
    assert e.value.field == field


def test_a_ship_at_rest_in_the_water_drifts_with_the_current():
    """Ship B, propeller stopped, moving with the water (velocity over ground = the
    current): it keeps drifting with it, 0.04 m/s for 60 s, within 1 cm."""
    m = build_model("B")
    lim = limits(m)
    c = np.array([0.03, -0.0265])  # |c| = 0.04 m/s
    psi = 0.6
    u = c[0] * math.cos(psi) + c[1] * math.sin(psi)
    v = -c[0] * math.sin(psi) + c[1] * math.cos(psi)
    current = Current(0.04, math.atan2(c[1], c[0]), variation=0.0, swing=0.0)
    plant = Plant(m, lim, [0.0, u, 0.0, v, psi, 0.0], lim.neutral(), Disturbances(current=current))
    plant.advance(np.tile(lim.neutral(), (1200, 1)))
    assert plant.x[IX] == pytest.approx(60.0 * c[0], abs=0.01)
    assert plant.x[IY] == pytest.approx(60.0 * c[1], abs=0.01)
    # the smoothed model's residual moment at zero speed through the water (EPS_SPEED)
    assert plant.x[IPSI] == pytest.approx(psi, abs=0.01)


def test_a_ship_held_still_in_a_current_meets_the_water_as_a_speed():
    """Same ship at rest over ground in a current on the beam: the hull feels the water
    going past and the ship is set down-current (the sway rate over ground is toward it)."""
    m = build_model("B")
    lim = limits(m)
    psi = 0.0
    beam = Current(0.05, psi + math.pi / 2, variation=0.0, swing=0.0)  # setting to starboard
    plant = Plant(m, lim, [0.0, 0.0, 0.0, 0.0, psi, 0.0], lim.neutral(), Disturbances(current=beam))
    plant.advance(np.tile(lim.neutral(), (200, 1)))
    assert plant.x[IV] > 0.005 and plant.x[IY] > 0.0


def test_model_errors_multiply_their_group_only():
    m = build_model("A")
    x = np.array([0.0, 0.0, 0.0, 0.0, 0.4, 0.0])  # at rest: no apparent wind of its own
    a = np.array([0.2, -0.1, 10.0, 3.0])
    d0 = np.array([0.6, 1.0, 0.03, -0.02, *[1.0] * len(ERROR_GROUPS)])
    assert np.allclose(m.f_disturbed(x, a, d0), m.f(x, a, d0[:4]))
    wind2 = d0.copy()
    wind2[4 + ERROR_GROUPS.index("wind")] = 2.0
    calm = np.array([0.0, 0.0, *d0[2:]])
    # doubling the wind forces adds the wind's acceleration once more
    extra = np.asarray(m.f_disturbed(x, a, wind2)) - np.asarray(m.f_disturbed(x, a, d0))
    wind_part = np.asarray(m.f_disturbed(x, a, d0)) - np.asarray(m.f_disturbed(x, a, calm))
    assert np.allclose(extra, wind_part, atol=1e-12)
    rng = np.random.default_rng(0)
    errors = sample_errors(rng, 0.1)
    assert set(errors) == set(ERROR_GROUPS)
    assert all(0.9 <= f <= 1.1 for f in errors.values())


def _cruising_plant(sensing: Sensing) -> Plant:
    m = build_model("A")
    lim = limits(m)
    a = np.array([0.0, 0.0, 10.0, 0.0])
    plant = Plant(m, lim, [0.0, 0.3, 0.0, 0.0, 0.0, 0.0], a, Disturbances(sensing=sensing))
    plant.advance(np.tile(a, (400, 1)))  # 20 s
    return plant


def test_a_thrust_error_reaches_the_vectwin_blades_through_the_slipstream():
    """Ship A brakes with its blades in the slipstream of a 10 rps propeller: a thrust
    error of +-10 % scales the blades' force with it, so braking stays braking (had it
    scaled the propeller's own force only, +10 % would have cancelled it)."""
    m = build_model("A")
    x = np.array([0.0, 0.02, 0.0, 0.0, 0.0, 0.0])
    a = np.array([-1.55, 1.55, 10.0, 0.0])  # both blades at their braking peak

    def surge_rate(thrust: float) -> float:
        d = np.array([0.0, 0.0, 0.0, 0.0, *[1.0] * len(ERROR_GROUPS)])
        d[4 + ERROR_GROUPS.index("propeller")] = thrust
        return float(np.asarray(m.f_disturbed(x, a, d))[IU, 0])

    nominal = surge_rate(1.0)
    assert nominal < 0.0
    for thrust in (0.9, 1.1):
        assert surge_rate(thrust) == pytest.approx(thrust * nominal, rel=0.2)


def test_odometry_arrives_late_at_its_rate_and_not_at_all_during_a_dropout():
    plant = _cruising_plant(Sensing(latency=0.2, period=0.1, dropouts=((12.0, 3.0),)))
    stamp, x = plant.odometry(10.05)
    assert stamp == pytest.approx(9.8)
    assert np.allclose(x, plant.state_at(9.8))
    stamp, _ = plant.odometry(14.0)
    assert stamp == pytest.approx(11.9)  # the last sample taken before the dropout
    stamp, _ = plant.odometry(15.25)
    assert stamp == pytest.approx(15.0)
    assert plant.odometry(0.1) is None  # the first sample is not delivered yet


def test_odometry_noise_is_seeded_and_of_the_stated_size():
    s = Sensing(position=0.02, heading=0.005, speed=0.01, yaw_rate=0.002, seed=3)
    a, b = _cruising_plant(s), _cruising_plant(s)
    assert np.array_equal(a.odometry(10.0)[1], b.odometry(10.0)[1])
    err = np.array([a.odometry(t)[1] - a.state_at(a.odometry(t)[0]) for t in np.arange(1, 20, 0.1)])
    assert np.std(err[:, IX]) == pytest.approx(0.02, rel=0.3)
    assert np.std(err[:, IU]) == pytest.approx(0.01, rel=0.3)


@pytest.mark.parametrize(
    "kind, name, check",
    [
        ("thruster_stops", "n_bt", lambda a: abs(a) < 0.1),
        ("propeller_reduced", "n_prop", lambda a: a == pytest.approx(5.0, abs=0.05)),
        ("rudder_sticks", "delta_port", lambda a: a == pytest.approx(-0.3, abs=1e-6)),
    ],
)
def test_a_faulty_actuator_stops_obeying_its_commands(kind, name, check):
    """Commands before the fault (5 s): thruster 15 rps, port blade -0.3 rad, propeller
    10 rps, obeyed; after it: the blade is commanded to +0.3 rad."""
    m = build_model("A")
    lim = limits(m)
    j = lim.names.index(name)
    plant = Plant(
        m,
        lim,
        [0.0] * 6,
        [0.0, 0.0, 10.0, 0.0],
        Disturbances(faults=(ActuatorFault(kind, at=5.0),)),
    )
    before = np.array([-0.3, 0.0, 10.0, 15.0])
    plant.advance(np.tile(before, (100, 1)))
    assert plant.a == pytest.approx(before, abs=0.05)
    after = np.array([0.3, 0.0, 10.0, 15.0])
    plant.advance(np.tile(after, (400, 1)))
    assert check(plant.a[j])
    others = [i for i in range(4) if i != j]
    assert plant.a[others] == pytest.approx(after[others], abs=0.05)


def test_a_fault_on_an_actuator_the_ship_lacks_is_refused():
    m = build_model("B")
    with pytest.raises(InputError) as e:
        Plant(
            m,
            limits(m),
            [0.0] * 6,
            limits(m).neutral(),
            Disturbances(faults=(ActuatorFault("thruster_stops", 1.0),)),
        )
    assert e.value.field == "fault.actuator"


def test_the_wind_estimate_is_the_mean_over_its_window():
    est = WindEstimator(10.0)
    assert est.estimate() is None
    for t in range(0, 30):
        est.add(float(t), 5.0 if t < 15 else 1.0, 0.0 if t % 2 else 0.2)
    speed, direction = est.estimate()
    assert speed == pytest.approx(1.0, rel=0.01)  # only the last 10 s count
    assert 0.05 < direction < 0.15
    est.add(3.0, 2.0, 1.0)  # a clock that went back starts again
    assert est.estimate() == pytest.approx((2.0, 1.0))


def test_the_current_estimate_is_the_mean_of_the_meters_readings():
    """The current meter reads the plant's current plus its noise (seeded); the planner's
    estimate, the mean over 30 s, is within a few mm/s of the current."""
    m = build_model("A")
    flow = Current(0.04, 1.0, variation=0.0, swing=0.0)
    dist = Disturbances(current=flow, sensing=Sensing(current=0.01, seed=3))
    plant = Plant(m, limits(m), [0.0] * 6, limits(m).neutral(), dist)
    est = CurrentEstimator(30.0)
    assert est.estimate() is None
    readings = np.array([plant.current_reading(0.1 * k) for k in range(300)])
    for k, (cx, cy) in enumerate(readings):
        est.add(0.1 * k, cx, cy)
    assert np.std(readings[:, 0] - flow.at(0.0)[0, 0]) == pytest.approx(0.01, rel=0.15)
    assert plant.current_reading(5.0) == tuple(readings[50])  # the same sample, the same noise
    assert est.estimate() == pytest.approx(tuple(flow.at(0.0)[0]), abs=0.003)


def test_the_wind_estimate_keeps_a_bounded_number_of_readings():
    """A sensor whose stamps do not move fills no memory: the oldest readings go."""
    est = WindEstimator(30.0)
    for _ in range(MAX_READINGS + 500):
        est.add(0.0, 1.0, 0.0)
    est.add(0.0, 3.0, 0.0)
    assert len(est._readings) == MAX_READINGS
    assert est.estimate()[0] == pytest.approx(1.0 + 2.0 / MAX_READINGS)


def _watched(fault: ActuatorFault | None, late: int = 0, delay: int = 0) -> dict:
    """Ship A's actuators under varying commands for 20 s, watched (``delay``): commands
    every 0.1 s, or with ``late`` every 0.5 s, jumping as feedback commands do, each
    applied by the ship ``late`` commands after it was sent."""
    m = build_model("A")
    lim = limits(m)
    faults = (fault,) if fault is not None else ()
    plant = Plant(m, lim, [0.0] * 6, lim.neutral(), Disturbances(faults=faults))
    watch = ActuatorWatch(lim, delay=delay)
    hold = 10 if late else 2  # steps of 0.05 s
    sent = [lim.neutral()] * late
    for k in range(400 // hold):
        s = math.sin(0.4 * k) if late else math.sin(0.3 * k)
        c = np.array(
            [0.8 * s, -0.8 * s, 10.0, 20.0 * s] if late else [0.5 * s, -0.5 * s, 10.0, 15.0 * s]
        )
        sent.append(c)
        plant.advance(np.tile(sent[-1 - late], (hold, 1)))
        watch.update(plant.t, plant.a, c[None, :], 0.05 * hold)  # one command per report
    return watch.flagged


def test_healthy_actuators_are_never_flagged_and_faulty_ones_within_seconds():
    assert _watched(None) == {}
    stopped = _watched(ActuatorFault("thruster_stops", at=5.0))
    assert list(stopped) == ["n_bt"] and 5.0 < stopped["n_bt"] <= 9.0
    stuck = _watched(ActuatorFault("rudder_sticks", at=5.0))
    assert list(stuck) == ["delta_port"] and stuck["delta_port"] <= 9.0


def test_commands_that_arrive_late_are_allowed_for_and_faults_are_still_found():
    """Each command applied two commands late (over DDS a command can reach the ship
    after its next step): a watch that allows no delay flags healthy actuators, one that
    allows two does not, and still finds a stopped thruster and a stuck rudder."""
    assert _watched(None, late=2)  # judged against the commands as sent
    assert _watched(None, late=2, delay=2) == {}
    assert _watched(None, late=1, delay=2) == {}
    stopped = _watched(ActuatorFault("thruster_stops", at=5.0), late=2, delay=2)
    assert list(stopped) == ["n_bt"] and 5.0 < stopped["n_bt"] <= 9.0
    stuck = _watched(ActuatorFault("rudder_sticks", at=5.0), late=2, delay=2)
    assert list(stuck) == ["delta_port"] and stuck["delta_port"] <= 9.0
