"""The simulator's fixed-step integrators: compiled = virtual machine, results independent of
how a run is cut into calls, knot-aligned replays with restarts."""

from __future__ import annotations

import numpy as np
import pytest

from berth_planner_py import compiled, simulate
from berth_planner_py.ships.model import IX, IY, build_model
from berth_planner_py.simulate import knot_steps, replay

WIND = (0.6, 2.0)


@pytest.fixture(scope="module")
def model():
    return build_model("A")


def _commands(model, n: int, seed: int = 3) -> np.ndarray:
    lim = simulate.limits(model)
    rng = np.random.default_rng(seed)
    return lim.lo + (lim.hi - lim.lo) * rng.uniform(size=(n, model.n_act))


@pytest.mark.skipif(compiled.find_compiler() is None, reason="no C compiler")
def test_compiled_integrators_match_the_virtual_machine(model):
    fast = simulate._integrators(model)
    assert fast["sim_8"].class_name() == "External"  # loaded from the compiled library
    rng = np.random.default_rng(0)
    z = np.concatenate([[2.0, 0.3, -1.0, 0.05, 0.7, 0.01], _commands(model, 1)[0]])
    C = _commands(model, 8).T
    w = np.tile(np.array([*WIND, 0.03, -0.02])[:, None], (1, 8))
    d = simulate.disturbance_columns(8, WIND, (0.03, -0.02), {"hull": 1.1, "rudder": 0.9})
    dt = np.full((1, 8), 0.05)
    for f in simulate.accumulated(model):
        if f.name() == "sim_8":
            np.testing.assert_allclose(
                np.asarray(fast["sim_8"](z, C, d, dt)),
                np.asarray(f(z, C, d, dt)),
                rtol=1e-12,
                atol=1e-12,
            )
        if f.name() == "ramp_8":
            args = (
                z[:6],
                C,
                C[:, ::-1],
                w,
                dt,
                (rng.uniform(size=(1, 8)) > 0.5) * 1.0,
                rng.normal(size=(6, 8)),
            )
            np.testing.assert_allclose(
                np.asarray(fast["ramp_8"](*args)), np.asarray(f(*args)), rtol=1e-12, atol=1e-12
            )


def test_a_run_does_not_depend_on_how_it_is_cut_into_calls(model):
    # 700 steps = one 512-step call + a padded 64-step call + ...; the same run split in
    # two calls (at an arbitrary step) must end at the same state
    x0 = [0.0, 0.4, 0.0, 0.0, 0.3, 0.0]
    a0 = simulate.limits(model).neutral()
    C = _commands(model, 700)
    whole = simulate.simulate(model, x0, a0, C, 0.05, WIND)
    first = simulate.simulate(model, x0, a0, C[:333], 0.05, WIND)
    rest = simulate.simulate(model, first.states[-1], first.actuators[-1], C[333:], 0.05, WIND)
    np.testing.assert_allclose(whole.states[333], first.states[-1], atol=1e-12)
    np.testing.assert_allclose(whole.states[-1], rest.states[-1], atol=1e-10)
    assert whole.states.shape == (701, 6) and np.all(np.isfinite(whole.states))
    # every call size is used: 513 = 512 + 1, and single steps
    run = simulate.simulate(model, x0, a0, C[:513], 0.05, WIND)
    np.testing.assert_allclose(run.states[-1], whole.states[513], atol=1e-12)
    x, a = np.asarray(x0, float), a0
    for k in range(9):
        one = simulate.simulate(model, x, a, C[k : k + 1], 0.05, WIND)
        x, a = one.states[-1], one.actuators[-1]
    np.testing.assert_allclose(x, whole.states[9], atol=1e-12)


def test_replay_steps_end_on_the_knots_and_restarts_start_each_interval(model):
    t = np.array([0.0, 4.0, 9.5, 12.0])
    lim = simulate.limits(model)
    A = np.stack([lim.neutral(), lim.hi * 0.5, lim.lo * 0.5, lim.neutral()])
    x0 = np.array([0.0, 0.4, 0.0, 0.0, 0.3, 0.0])
    n_k = knot_steps(t, 0.1)
    assert list(n_k) == [40, 55, 25]
    tt, X = replay(model, x0, t, A, 0.1, WIND)
    ends = np.concatenate([[0], np.cumsum(n_k)])
    np.testing.assert_allclose(tt[ends], t, atol=1e-12)
    # an 8x finer step gives the same knot states to 0.2 mm (exact ramps, no kink inside a
    # step), far below the 1 cm defect tolerance of verification, even for these fast swings
    _, Xf = replay(model, x0, t, A, 0.0125, WIND)
    np.testing.assert_allclose(
        Xf[np.concatenate([[0], np.cumsum(knot_steps(t, 0.0125))])], X[ends], atol=2e-4
    )
    # restarts: interval k starts at restarts[:, k]; the same as a replay of that interval
    R = np.column_stack([x0, X[ends[1]] + 0.1, X[ends[2]] - 0.1, X[ends[3]]])
    _, Xr = replay(model, x0, t, A, 0.1, WIND, restarts=R)
    _, X2 = replay(model, R[:, 1], t[1:3], A[1:3], 0.1, WIND)
    np.testing.assert_allclose(Xr[ends[2]], X2[-1], atol=1e-12)
    assert abs(Xr[ends[1], IX] - X[ends[1], IX]) < 1e-12  # the first interval is unchanged
    assert np.hypot(*(Xr[ends[2], [IX, IY]] - X[ends[2], [IX, IY]])) > 0.05
