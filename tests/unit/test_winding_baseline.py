"""The literal winding-number collision test (the benchmark's baseline): right values, and
the property that makes it useless to a gradient-based solver (docs/nlp.md,
"Ship domain and collision avoidance")."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from berth_planner_py.constraints import winding_function
from berth_planner_py.planner import Planner
from berth_planner_py.problem import PlannerOptions


@pytest.fixture(scope="module")
def setup():
    pl = Planner("A")
    w = pl.port.water
    rings = [np.asarray(w.exterior.coords)] + [np.asarray(h.coords) for h in w.interiors]
    return pl, winding_function(pl.dom, rings)


def test_two_pi_inside_zero_outside(setup):
    pl, f = setup
    g = pl.goal
    inside = np.asarray(f([g.x, 0.0, g.y, 0.0, g.psi, 0.0])).ravel()
    np.testing.assert_allclose(inside, 2 * math.pi, atol=1e-9)
    *_, x_max, y_max = pl.port.water.bounds
    outside = np.asarray(f([x_max + 50.0, 0.0, y_max + 50.0, 0.0, 0.0, 0.0])).ravel()
    np.testing.assert_allclose(outside, 0.0, atol=1e-9)


def test_its_gradient_is_zero(setup):
    pl, f = setup
    x = ca.SX.sym("x", 6)
    J = ca.Function("J", [x], [ca.jacobian(f(x), x)])
    g = pl.goal
    for dx in (0.0, 1.5, 4.0):  # the docking pose and two poses further out in the water
        Jv = np.asarray(J([g.x + dx, 0.1, g.y, 0.0, g.psi, 0.0]))
        assert np.max(np.abs(Jv)) < 1e-9


def test_unknown_formulation_names_the_field():
    from berth_planner_py.errors import InputError

    with pytest.raises(InputError, match=r"options\.collision_formulation"):
        PlannerOptions(collision_formulation="sdf").validated()
