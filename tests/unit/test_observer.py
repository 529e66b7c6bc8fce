"""The odometry observer (berth_planner_py/observer.py): what the tracker relies on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from berth_planner_py.observer import MAX_REJECTED, StateObserver
from berth_planner_py.ships.model import IPSI, IR, IU, IX, IY, build_model, environment
from berth_planner_py.simulate import simulate

NOISE = np.array([0.02, 0.01, 0.02, 0.01, 0.005, 0.002])  # the closed-loop study's
DT = 0.1


def _run(truth, seconds: float = 60.0):
    """A turning ship A at 0.3 m/s (true model ``truth``): states every DT, actuators."""
    model = build_model("A")
    x0 = np.array([0.0, 0.3, 0.0, 0.0, 0.0, 0.0])
    a = np.array([-0.2, 0.4, 10.0, 8.0])  # blades ahead, bow thruster to starboard
    n = round(seconds / DT)
    sim = simulate(truth, x0, a, np.tile(a, (n, 1)), DT, (0.0, 0.0))
    return model, sim


def _filter(model, sim, noise_seed: int = 1, skip=()):
    """Estimates and raw measurements at each sample but those in ``skip``."""
    rng = np.random.default_rng(noise_seed)
    obs = StateObserver(model, NOISE)
    env = environment((0.0, 0.0))
    est, raw, truth = [], [], []
    for k, t in enumerate(sim.t):
        obs.actuators(float(t), sim.actuators[k])
        if k in skip:
            continue
        z = sim.states[k] + NOISE * rng.standard_normal(6)
        est.append(obs.update(float(t), z, env))
        raw.append(z)
        truth.append(sim.states[k])
    return obs, np.array(est), np.array(raw), np.array(truth)


def _rms(E: np.ndarray) -> np.ndarray:
    E = E.copy()
    E[:, IPSI] = (E[:, IPSI] + math.pi) % (2 * math.pi) - math.pi
    return np.sqrt(np.mean(E**2, axis=0))


def test_estimate_is_well_below_the_odometry_noise():
    model, sim = _run(build_model("A"))
    _, est, raw, truth = _filter(model, sim)
    settled = slice(100, None)  # after 10 s
    rms_est, rms_raw = _rms(est[settled] - truth[settled]), _rms(raw[settled] - truth[settled])
    assert np.all(rms_raw > 0.8 * NOISE)  # the measurements are as noisy as stated
    assert np.all(rms_est < 0.5 * NOISE), (rms_est, NOISE)


def test_estimate_is_unbiased_for_a_ship_unlike_its_model():
    """The bias accelerations take up a 10 % stronger hull and a 10 % weaker rudder."""
    truth = build_model("A", mismatch={"hull": 1.1, "rudder": 0.9})
    model, sim = _run(truth)
    _, est, _, states = _filter(model, sim)
    err = est[200:] - states[200:]
    assert abs(err[:, IU].mean()) < 0.2 * NOISE[IU]
    assert abs(err[:, IR].mean()) < 0.2 * NOISE[IR]
    assert np.all(_rms(err) < 0.6 * NOISE)


def test_a_dropout_is_bridged_by_the_model():
    model, sim = _run(build_model("A"))
    gap = set(range(300, 330))  # 3 s without odometry
    obs, est, _, truth = _filter(model, sim, skip=gap)
    first_after = 300  # the estimate at the first sample after the gap
    e = est[first_after] - truth[first_after]
    assert abs(e[IX]) < 2 * NOISE[IX] and abs(e[IY]) < 2 * NOISE[IY]
    assert abs(e[IU]) < 2 * NOISE[IU]
    assert obs.restarts == 0


def test_an_outlier_is_not_used_but_a_lasting_jump_restarts_the_filter():
    model, sim = _run(build_model("A"), seconds=20.0)
    obs = StateObserver(model, NOISE)
    env = environment((0.0, 0.0))
    for k in range(100):
        obs.actuators(float(sim.t[k]), sim.actuators[k])
        obs.update(float(sim.t[k]), sim.states[k], env)
    k = 100
    jump = sim.states[k].copy()
    jump[IX] += 5.0  # a bad fix
    obs.actuators(float(sim.t[k]), sim.actuators[k])
    est = obs.update(float(sim.t[k]), jump, env)
    assert abs(est[IX] - sim.states[k][IX]) < 0.05
    assert obs.rejected == 1
    for j in range(k + 1, k + MAX_REJECTED):  # the ship really is somewhere else
        jump = sim.states[j].copy()
        jump[IX] += 5.0
        obs.actuators(float(sim.t[j]), sim.actuators[j])
        est = obs.update(float(sim.t[j]), jump, env)
    assert obs.restarts == 1
    assert est[IX] == pytest.approx(jump[IX])


def test_clock_and_input_rules():
    model, sim = _run(build_model("A"), seconds=2.0)
    obs = StateObserver(model, NOISE)
    env = environment((0.0, 0.0))
    obs.actuators(0.0, sim.actuators[0])
    first = obs.update(0.0, sim.states[0], env)
    again = obs.update(0.0, sim.states[0] + 1.0, env)  # the same sample once more
    assert np.array_equal(first, again)
    obs.update(1.0, sim.states[10], env)
    back = obs.update(0.5, sim.states[5], env)  # a ship's clock that went back
    assert obs.restarts == 1 and np.array_equal(back, sim.states[5])
    with pytest.raises(ValueError, match="z"):
        obs.update(2.0, [np.nan] * 6, env)
    with pytest.raises(ValueError, match="noise"):
        obs.set_noise([0.1] * 5)
    fresh = StateObserver(model, NOISE)
    fresh.update(0.0, sim.states[0], env)  # the first sample needs no actuators
    with pytest.raises(ValueError, match="actuators"):
        fresh.update(0.1, sim.states[1], env)  # a prediction does
