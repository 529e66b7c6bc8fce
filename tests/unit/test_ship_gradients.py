"""The CasADi Jacobian of f matches central finite differences over random states,
including u near 0, large drift angles and reversing flow."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from berth_planner_py.ships import build_model


def jac_function(model):
    x = ca.SX.sym("x", 6)
    a = ca.SX.sym("a", model.n_act)
    w = ca.SX.sym("w", 4)
    z = ca.vertcat(x, a, w)
    f = model.f(x, a, w)
    return ca.Function("J", [z], [f, ca.jacobian(f, z)])


def random_points(model, rng, n):
    lim = [(s.lo, s.hi) for s in model.params.actuators]
    for i in range(n):
        kind = i % 4
        u = {
            0: rng.uniform(-0.02, 0.02),
            1: rng.uniform(0.05, 0.8),
            2: rng.uniform(-0.3, -0.02),
            3: rng.uniform(-0.1, 0.4),
        }[kind]
        v = rng.uniform(-0.3, 0.3) if kind == 3 else rng.uniform(-0.1, 0.1)  # large drift
        x = [
            rng.uniform(-10, 10),
            u,
            rng.uniform(-10, 10),
            v,
            rng.uniform(-4, 4),
            rng.uniform(-0.05, 0.05),
        ]
        a = [rng.uniform(lo, hi) for lo, hi in lim]
        w = [rng.uniform(0, 2.0), rng.uniform(0, 2 * np.pi), *rng.uniform(-0.1, 0.1, 2)]
        yield np.array(x + a + w)


@pytest.mark.parametrize("ship", ["A", "B"])
def test_jacobian_matches_central_differences(ship):
    model = build_model(ship)
    J = jac_function(model)
    rng = np.random.default_rng(7)
    worst = 0.0
    for z in random_points(model, rng, 60):
        f0, jac = (np.asarray(o) for o in J(z))
        assert np.all(np.isfinite(f0)) and np.all(np.isfinite(jac))
        h = 1e-6 * np.maximum(1.0, np.abs(z))
        fd = np.empty_like(jac)
        for k in range(z.size):
            e = np.zeros_like(z)
            e[k] = h[k]
            fp = np.asarray(J(z + e)[0]).ravel()
            fm = np.asarray(J(z - e)[0]).ravel()
            fd[:, k] = (fp - fm) / (2 * h[k])
        scale = np.abs(jac) + np.abs(fd) + 1e-6
        err = np.max(np.abs(jac - fd) / scale)
        worst = max(worst, err)
    assert worst < 1e-3


def test_model_is_finite_at_rest_and_zero_wind():
    for ship in ("A", "B"):
        model = build_model(ship)
        J = jac_function(model)
        f0, jac = (np.asarray(o) for o in J(np.zeros(6 + model.n_act + 4)))
        assert np.all(np.isfinite(f0)) and np.all(np.isfinite(jac))
