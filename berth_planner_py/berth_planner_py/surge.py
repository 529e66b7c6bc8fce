"""Actuator settings that give a wanted surge force: the linear guess's actuators and the
safe state of a ship without a plan (``following.safe_command``)."""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from .ships.model import environment

#: Candidate settings searched per state (ship A: symmetric outboard blade openings; ship
#: B: propeller rates), evenly spread over the planner's range.
N_CANDIDATES = {"vectwin": 48, "propeller": 41}


def surge_actuators(model, limits, X: np.ndarray, need: np.ndarray, wind) -> np.ndarray:
    """Actuators (n_act, k) whose total surge force (hull, propeller, rudder, wind) at
    the states ``X`` (6, k; lab order) is closest to ``need`` (k,) [N]: ship A opens both
    VecTwin blades symmetrically outboard (braking, hover), ship B sets its propeller.
    Other actuators neutral. ``limits``: ActuatorLimits; ``wind``: (speed m/s, rad), or
    a whole environment with the current (``ships.model.environment``)."""
    X = np.atleast_2d(np.asarray(X, float))
    k = X.shape[1]
    names = limits.names
    neutral = limits.neutral()
    if "delta_stbd" in names:
        i_s, i_p = names.index("delta_stbd"), names.index("delta_port")
        hi = min(limits.hi[i_s], -limits.lo[i_p])
        lo = max(limits.lo[i_s], -limits.hi[i_p])
        cand = np.linspace(lo, hi, N_CANDIDATES["vectwin"])

        def acts(c):
            a = np.tile(neutral[:, None], (1, c.size))
            a[i_s], a[i_p] = c, -c
            return a
    else:
        i_n = names.index("n_prop")
        cand = np.linspace(limits.lo[i_n], limits.hi[i_n], N_CANDIDATES["propeller"])

        def acts(c):
            a = np.tile(neutral[:, None], (1, c.size))
            a[i_n] = c
            return a

    K = cand.size
    Xr = np.repeat(X, K, axis=1)
    Ar = np.tile(acts(cand), (1, k))
    out = _mapped_forces(model, Xr.shape[1])(x=Xr, a=Ar, w=ca.DM(environment(wind)))
    total = sum(np.asarray(out[f]).ravel() for f in ("X_H", "X_P", "X_R", "X_A"))
    err = np.abs(total.reshape(k, K) - np.asarray(need, float)[:, None])
    return acts(cand[np.argmin(err, axis=1)])


@lru_cache(maxsize=16)
def _mapped_forces(model, n: int) -> ca.Function:
    """The model's force function mapped over ``n`` states, built once per (model, n):
    the safe state asks for it at every step of a follower."""
    return model.forces.map(n)
