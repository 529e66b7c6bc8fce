"""The layouts of the NLP's vectors: one place for every offset, and they agree with the
NLP the transcription builds."""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
import pytest

from berth_planner_py.actuators import ActuatorLimits
from berth_planner_py.planner import domain_params
from berth_planner_py.problem import (
    BAND_MARGIN,
    BAND_RECOVERY_TIME,
    PlannerOptions,
    SpeedBand,
    constraint_upper_bounds,
)
from berth_planner_py.problem.layout import BAND_SCALE, ParameterLayout, VariableLayout
from berth_planner_py.ships.model import build_model
from berth_planner_py.transcription import Transcription


def test_variables_round_trip():
    rng = np.random.default_rng(0)
    lay = VariableLayout(N=5, na=3, a_scale=np.array([0.6, 0.6, 20.0]))
    X, A, tf = rng.normal(size=(6, 6)), rng.normal(size=(3, 6)), 123.4
    V = lay.pack(X, A, tf)
    assert V.shape == (lay.nv,)
    X2, A2, tf2 = lay.unpack(V)
    np.testing.assert_allclose(X2, X, rtol=1e-15)
    np.testing.assert_allclose(A2, A, rtol=1e-15)
    assert tf2 == pytest.approx(tf) and lay.tf(V) == pytest.approx(tf)
    Xs, _As, _tfs = lay.symbolic(ca.DM(V))
    np.testing.assert_allclose(np.asarray(ca.evalf(Xs)), X, rtol=1e-12)


def test_parameters_numeric_and_symbolic_views_agree():
    S, m = 4, 3
    lay = ParameterLayout(S, m)
    rng = np.random.default_rng(1)
    normals, offsets = rng.normal(size=(S, m, 2)), rng.normal(size=(S, m))
    P = lay.pack((1.0, 2.0, 3.0), (0.5, 0.1, 0.02, -0.03), normals, offsets)
    assert P.shape == (lay.size,)
    Amat, b = lay.halfplanes(P)
    for s in range(S):  # sample s: columns 2s, 2s+1 of the normals, column s of the offsets
        np.testing.assert_array_equal(Amat[:, 2 * s : 2 * s + 2], normals[s])
        np.testing.assert_array_equal(b[:, s], offsets[s])
    goal, env, An, bn = (np.asarray(ca.evalf(e)) for e in lay.symbolic(ca.DM(P)))
    np.testing.assert_array_equal(goal.ravel(), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(env.ravel(), [0.5, 0.1, 0.02, -0.03])
    np.testing.assert_array_equal(An, Amat)
    np.testing.assert_array_equal(bn, b)


@pytest.mark.parametrize(
    "ship, kw",
    [
        ("A", {}),
        ("A", {"speed_band": SpeedBand(enabled=False)}),
        ("B", {"collision_formulation": "winding"}),
        ("A", {"collision_avoidance": False}),
    ],
)
def test_constraint_blocks_tile_the_nlp(ship, kw):
    model = build_model(ship)
    lim = ActuatorLimits.from_specs(model.params.actuators)
    opts = PlannerOptions(n_segments=4, codegen="off", **kw).validated()
    rings = [np.array([[-50.0, -50], [50, -50], [50, 50], [-50, 50]])]
    tr = Transcription(model, lim, domain_params(model), opts, rings)
    blocks = list(tr.constraints.blocks.values())
    assert blocks[0].start == 0 and blocks[-1].stop == tr.g.numel() == tr.lbg.size
    assert all(a.stop == b.start for a, b in itertools.pairwise(blocks))
    assert ("speed_band" in tr.constraints) == opts.speed_band.enabled
    assert ("collision" in tr.constraints) == opts.collision_avoidance
    assert ("terminal_hold" in tr.constraints) == ("n_bt" in lim.names)
    assert tr.nlp["p"].numel() == tr.params.size and tr.nlp["x"].numel() == tr.variables.nv


def test_request_bounds_change_only_the_band_and_collision_rows():
    from berth_planner_py.port import default_goal
    from berth_planner_py.problem import PlanRequest

    model = build_model("A")
    lim = ActuatorLimits.from_specs(model.params.actuators)
    opts = PlannerOptions(n_segments=4, codegen="off").validated()
    rings = [np.array([[-50.0, -50], [50, -50], [50, 50], [-50, 50]])]
    tr = Transcription(model, lim, domain_params(model), opts, rings)
    req = PlanRequest((10.0, 0.2, 0.0, 0.0, np.pi, 0.0), default_goal())
    X = np.tile(np.array(req.start)[:, None], (1, 5))
    ubg = constraint_upper_bounds(tr.constraints, tr.S, tr.m, req, opts.speed_band, 3.0, 40, X, 0.2)
    changed = np.flatnonzero(ubg != tr.ubg)
    band, coll = tr.constraints["speed_band"], tr.constraints["collision"]
    assert np.all(
        ((changed >= band.start) & (changed < band.stop))
        | ((changed >= coll.start) & (changed < coll.stop))
    )
    # band rows are scaled: after the recovery time the upper-limit rows carry -BAND_SCALE x
    # the planning margin, BAND_MARGIN of the limit along X (here the start, held)
    t = 40 * np.arange(1, tr.S) / (tr.S - 1)
    D = np.hypot(req.start[0] - req.goal.x, req.start[2] - req.goal.y)
    hi = opts.speed_band.limits(D, 3.0)[1]
    late = t >= BAND_RECOVERY_TIME
    np.testing.assert_allclose(
        ubg[band.start : band.stop : 2][late], -BAND_SCALE * BAND_MARGIN * hi
    )
    assert np.all(ubg[coll.rows][: tr.m] > 0.2)  # the start's excess allowed near the start
    assert np.all(np.isfinite(ubg[band.start + 1 : band.stop : 2]))  # lower-limit rows on
    # a start whose bow points away from the berth turns round first: no lower limit
    away = PlanRequest((10.0, 0.0, 0.0, 0.0, 0.0, 0.0), default_goal())
    ubg = constraint_upper_bounds(tr.constraints, tr.S, tr.m, away, opts.speed_band, 3.0, 40, X)
    assert np.all(np.isinf(ubg[band.start + 1 : band.stop : 2]))
    assert np.all(np.isfinite(ubg[band.start : band.stop : 2]))  # the upper limit holds
