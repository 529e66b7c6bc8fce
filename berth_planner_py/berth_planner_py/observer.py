"""State observer: the odometry filtered on the ship model for the plan tracker
(docs/tracking.md, "Observer").

An extended Kalman filter on the state x (lab order [x0, u, y0, v, psi, r]: earth-frame
position [m], body-frame velocity over ground [m/s], heading [rad] clockwise from x0,
yaw rate [rad/s]) and three bias accelerations b (body frame: surge [m/s^2], sway
[m/s^2], yaw [rad/s^2]) standing for what the planner's model does not know (coefficient
errors, the errors of the wind and current estimates). Between odometry samples it
integrates the planner's model (``ShipModel.f``) plus b, RK4 in steps of at most
MAX_STEP, with the actuator positions the ship reported over that interval
(:meth:`StateObserver.actuators`); at each sample it corrects with the measured state
(every component measured, the odometry's noise as its covariance). A measurement far
outside the filter's prediction (innovation beyond GATE in the Mahalanobis metric) is
not used; after MAX_REJECTED of them in a row, or after an odometry gap longer than
MAX_GAP, the filter starts again from the measurement. The estimate is at the
measurement's own stamp: the tracker's law is evaluated there, as with raw odometry.

Why: the tracking law's gains are high at the berth (a state error of the docking
acceptance costs as much as a quarter of an actuator's range), and raw odometry noise
(0.01 m/s in speed against a 0.025 m/s acceptance in the closed-loop study) went
straight into the commands: ship A's bow thruster was commanded between -27 and +27 rps
from one 0.1 s sample to the next while the ship overran its berth (docs/studies.md).
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

from .compiled import compiled_functions
from .frames import wrap_angle
from .ships.model import IPSI, IR, IU, IV, N_ENVIRONMENT, ShipModel
from .simulate import rk4_step

#: Longest RK4 step [s, 3 m model scale] of the prediction (the odometry's 0.1 s period).
MAX_STEP = 0.1
#: White-noise accelerations of the model's error [3 m scale]: surge and sway [m/s^2],
#: yaw [rad/s^2], per sqrt(s) (the velocities' random walk between samples).
ACCELERATION_NOISE = (2e-3, 2e-3, 2e-3)
#: Rate of change of the bias accelerations [3 m scale, per sqrt(s)].
BIAS_NOISE = (2e-4, 2e-4, 2e-4)
#: Standard deviation of the bias accelerations at a (re)start [3 m scale].
BIAS_START = (2e-3, 2e-3, 2e-3)
#: Smallest measurement standard deviations used (a noise-free sensor still gets a
#: well-conditioned update) [3 m scale: m, m/s, m, m/s, rad, rad/s].
MIN_NOISE = (1e-4, 1e-5, 1e-4, 1e-5, 1e-5, 1e-6)
#: Innovation gate: squared Mahalanobis distance beyond which a measurement is not used
#: (chi-square with 6 degrees of freedom: 1e-6 of in-model measurements exceed 36).
GATE = 36.0
#: Measurements not used in a row after which the filter starts again from the next.
MAX_REJECTED = 5
#: Odometry gap [s, 3 m scale] beyond which the filter starts again from the measurement.
MAX_GAP = 10.0
#: Reports of actuator positions kept for the predictions (the latest ones).
ACTUATORS_KEPT = 64

N_BIAS = 3
_VELOCITIES = (IU, IV, IR)


@lru_cache(maxsize=16)
def _step(model: ShipModel) -> ca.Function:
    """(s = [x; b] (9,), a, w, dt) -> (s after dt, d s/d s): one RK4 step of the model
    plus the bias accelerations; compiled when a C compiler exists."""
    s = ca.SX.sym("s", 6 + N_BIAS)
    a = ca.SX.sym("a", model.n_act)
    w = ca.SX.sym("w", N_ENVIRONMENT)
    dt = ca.SX.sym("dt")

    def sdot(v):
        xdot = model.f(v[:6], a, w)
        bias = ca.SX.zeros(6)
        for k, i in enumerate(_VELOCITIES):
            bias[i] = v[6 + k]
        return ca.vertcat(xdot + bias, ca.SX.zeros(N_BIAS))

    sn = rk4_step(lambda v, _frac: sdot(v), s, dt)
    f = ca.Function("observer_step", [s, a, w, dt], [sn, ca.jacobian(sn, s)]).expand()
    compiled = compiled_functions([f], "observer")
    return compiled["observer_step"] if compiled else f


class StateObserver:
    """The filter of one ship (``model``, the planner's) whose odometry has the standard
    deviations ``noise`` (6,) in lab order [m, m/s, m, m/s, rad, rad/s] (e.g.
    ``disturbances.Sensing.state_noise`` or the Odometry message's covariance)."""

    def __init__(self, model: ShipModel, noise) -> None:
        self._f = _step(model)
        self.n_act = model.n_act
        k = math.sqrt(float(model.params.froude_ratio))  # times and speeds x k, lengths x k^2
        self.max_step = MAX_STEP * k
        self.max_gap = MAX_GAP * k
        # accelerations: surge and sway Froude-invariant, yaw / k^2; per sqrt(s): / sqrt(k)
        per_time = np.array([1.0, 1.0, 1.0 / k**2]) / math.sqrt(k)
        self._q_acc = (np.array(ACCELERATION_NOISE) * per_time) ** 2
        self._q_bias = (np.array(BIAS_NOISE) * per_time / k) ** 2
        self._p_bias = (np.array(BIAS_START) * np.array([1.0, 1.0, 1.0 / k**2])) ** 2
        self._floor = np.array(MIN_NOISE) * np.array([k**2, k, k**2, k, 1.0, 1.0 / k])
        self.set_noise(noise)
        self._reported: list[tuple[float, np.ndarray]] = []
        self.reset()

    def set_noise(self, noise) -> None:
        """The odometry's standard deviations (6,), lab order; each at least MIN_NOISE."""
        sd = np.asarray(noise, float).reshape(-1)
        if sd.shape != (6,) or not np.all(np.isfinite(sd)) or np.any(sd < 0.0):
            raise ValueError(f"noise: expected 6 finite standard deviations >= 0, got {sd}")
        self.R = np.diag(np.maximum(sd, self._floor) ** 2)

    def reset(self) -> None:
        """Forget the estimate: the next measurement starts the filter again."""
        self.stamp: float | None = None
        self.state = np.zeros(6 + N_BIAS)
        self.P = np.zeros((6 + N_BIAS, 6 + N_BIAS))
        self.rejected = 0  # measurements not used in a row
        self.restarts = 0  # starts from a measurement after the first

    @property
    def estimate(self) -> np.ndarray:
        """The state estimate (6,) at :attr:`stamp`, lab order."""
        return self.state[:6].copy()

    @property
    def bias(self) -> np.ndarray:
        """The bias accelerations (3,): surge, sway [m/s^2], yaw [rad/s^2], body frame."""
        return self.state[6:].copy()

    def actuators(self, t: float, a) -> None:
        """The actuator positions ``a`` (n_act,) the ship reported at ``t`` [s]: held
        from then on in the predictions."""
        a = np.asarray(a, float).reshape(-1)
        if a.shape != (self.n_act,) or not np.all(np.isfinite(a)) or not math.isfinite(t):
            return  # the caller checks reports; a bad one is not used
        if self._reported and t < self._reported[-1][0]:
            self._reported.clear()  # the ship's clock went back
        self._reported.append((float(t), a.copy()))
        del self._reported[:-ACTUATORS_KEPT]

    def update(self, stamp: float, z, environment) -> np.ndarray:
        """Correct with the state ``z`` (6,) measured at ``stamp`` [s] in the planner's
        ``environment`` (ships.model.ENVIRONMENT_NAMES: the wind and current estimates)
        and return the estimate there. A stamp not after the previous one: the estimate
        is kept if equal (a repeated sample), the filter starts again if earlier (a
        ship's clock that went back)."""
        z = np.asarray(z, float).reshape(-1)
        if z.shape != (6,) or not np.all(np.isfinite(z)):
            raise ValueError(f"z: expected 6 finite state components, got {z}")
        if self.stamp is not None and stamp == self.stamp:
            return self.estimate
        if self.stamp is None or stamp < self.stamp or stamp - self.stamp > self.max_gap:
            return self._start(stamp, z)
        s, P = self._predict(stamp, np.asarray(environment, float))
        innovation = z - s[:6]
        innovation[IPSI] = wrap_angle(innovation[IPSI])
        S = P[:6, :6] + self.R
        if float(innovation @ np.linalg.solve(S, innovation)) > GATE:
            self.rejected += 1
            if self.rejected >= MAX_REJECTED:
                return self._start(stamp, z)
            self.stamp, self.state, self.P = stamp, s, P
            return self.estimate
        K = np.linalg.solve(S, P[:6, :]).T  # P H^T S^-1, H = [I 0]
        s = s + K @ innovation
        s[IPSI] = wrap_angle(s[IPSI])
        P = P - K @ P[:6, :]
        self.stamp, self.state, self.P = stamp, s, 0.5 * (P + P.T)
        self.rejected = 0
        return self.estimate

    def _start(self, stamp: float, z: np.ndarray) -> np.ndarray:
        if self.stamp is not None:
            self.restarts += 1
        self.stamp = float(stamp)
        self.state = np.concatenate([z, np.zeros(N_BIAS)])
        self.P = np.diag(np.concatenate([np.diag(self.R), self._p_bias]))
        self.rejected = 0
        return self.estimate

    def _predict(self, stamp: float, env: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """State and covariance at ``stamp`` from those at :attr:`stamp`."""
        s, P = self.state.copy(), self.P.copy()
        t = self.stamp
        n = max(1, math.ceil((stamp - t) / self.max_step - 1e-9))
        h = (stamp - t) / n
        Qd = np.zeros(6 + N_BIAS)
        Qd[list(_VELOCITIES)] = self._q_acc * h
        Qd[6:] = self._q_bias * h
        for j in range(n):
            a = self._actuators_at(t + j * h)
            sn, F = self._f(s, a, env, h)
            s, F = np.asarray(sn).ravel(), np.asarray(F)
            P = F @ P @ F.T + np.diag(Qd)
        s[IPSI] = wrap_angle(s[IPSI])
        return s, P

    def _actuators_at(self, t: float) -> np.ndarray:
        """The positions last reported at or before ``t`` (the oldest kept before them)."""
        if not self._reported:
            raise ValueError("actuators: no positions reported before the prediction")
        chosen = self._reported[0][1]
        for tr, a in self._reported:
            if tr > t + 1e-9:
                break
            chosen = a
        return chosen
