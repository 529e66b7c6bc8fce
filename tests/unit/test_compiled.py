"""Compiled NLP oracles: same solution as the virtual machine, disk cache, safe fallbacks."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from berth_planner_py import compiled

OPTS = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"}


def _nlp():
    x = ca.MX.sym("x", 2)
    p = ca.MX.sym("p")
    return {
        "x": x,
        "p": p,
        "f": (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2,
        "g": x[0] ** 2 + x[1] ** 2 - p,
    }


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("BERTH_PLANNER_CACHE", str(tmp_path))
    return tmp_path


@pytest.mark.skipif(compiled.find_compiler() is None, reason="no C compiler")
def test_compiled_solver_matches_vm_and_is_cached(cache):
    args = {"x0": [0.5, 0.5], "p": 1.0, "lbg": -np.inf, "ubg": 0.0}
    ref = ca.nlpsol("s", "ipopt", _nlp(), OPTS)(**args)
    fast = compiled.compiled_nlpsol("s", "ipopt", _nlp(), OPTS)
    assert fast is not None
    out = fast(**args)
    np.testing.assert_allclose(np.asarray(out["x"]), np.asarray(ref["x"]), atol=1e-8)
    libs = list(cache.glob("nlp_*.so"))
    assert len(libs) == 1
    mtime = libs[0].stat().st_mtime_ns
    # a second build of the same NLP (fresh graph) reuses the library
    compiled.compiled_nlpsol("s", "ipopt", _nlp(), OPTS)
    assert [p.stat().st_mtime_ns for p in cache.glob("nlp_*.so")] == [mtime]


def test_no_compiler_means_vm_fallback(cache, monkeypatch):
    monkeypatch.setattr(compiled, "find_compiler", lambda: None)
    assert compiled.compiled_nlpsol("s", "ipopt", _nlp(), OPTS) is None


def test_failing_compiler_means_vm_fallback(cache, monkeypatch):
    monkeypatch.setattr(compiled, "find_compiler", lambda: "/bin/false")
    assert compiled.compiled_nlpsol("s", "ipopt", _nlp(), OPTS) is None
    assert not list(cache.glob("nlp_*.so"))


def test_unwritable_cache_means_vm_fallback(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("BERTH_PLANNER_CACHE", str(blocker / "cache"))
    if compiled.find_compiler() is None:
        pytest.skip("no C compiler")
    assert compiled.compiled_nlpsol("s", "ipopt", _nlp(), OPTS) is None
