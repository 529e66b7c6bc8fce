"""The simulated ship as the outside world sees it (docs/disturbances.md): the ship model
(``ShipModel.f_disturbed``) and its physical actuators under :class:`Disturbances`, its
actuator faults between the commands and the actuators, and its sensors (odometry and
wind readings with noise, latency, a sampling period and dropouts). The ROS-free closed
loop and the mock ship integrate the ship through it; nothing here knows about ROS.
"""

from __future__ import annotations

import numpy as np

from .actuators import ActuatorLimits
from .disturbances import ActuatorFault, Disturbances
from .frames import wrap_angle
from .ships.model import IPSI, ShipModel
from .simulate import SimResult, disturbance_columns, simulate


class Plant:
    """A ship at state ``x0`` (lab order) with actuator positions ``a0`` at time ``t0``
    [s], integrated in steps of ``dt`` [s] under ``disturbances``; ``wind`` (speed m/s,
    direction rad) is the steady wind when the disturbances have no gusts."""

    def __init__(
        self,
        model: ShipModel,
        lim: ActuatorLimits,
        x0,
        a0,
        disturbances: Disturbances | None = None,
        wind=(0.0, 0.0),
        t0: float = 0.0,
        dt: float = 0.05,
    ) -> None:
        self.model, self.lim, self.dt = model, lim, float(dt)
        self.dist = disturbances or Disturbances()
        self.wind = (float(wind[0]), float(wind[1]))
        self.t = float(t0)
        self.x = np.asarray(x0, float).copy()
        self.a = np.asarray(a0, float).copy()
        self._faults: list[tuple[ActuatorFault, int]] = []
        for fault in self.dist.faults:
            self.add_fault(fault)
        self._stuck: dict[int, float] = {}
        self._n = 1  # steps recorded, the start included
        self._T = np.empty(1024)
        self._X = np.empty((1024, 6))
        self._T[0], self._X[0] = self.t, self.x

    def add_fault(self, fault: ActuatorFault) -> None:
        """A fault from ``fault.at`` on (e.g. one timed by the run, halfway along a plan);
        InputError when the ship has no such actuator."""
        self._faults.append((fault, fault.target(self.lim.names)))

    def true_wind(self, t) -> np.ndarray:
        """True wind (speed [m/s], direction it blows from [rad]) at times ``t``: (n, 2)."""
        t = np.atleast_1d(np.asarray(t, float))
        if self.dist.gusts is not None:
            return self.dist.gusts.at(t)
        return np.tile(self.wind, (t.size, 1))

    def current(self, t) -> np.ndarray:
        """Current over ground (c_x, c_y) [m/s] in the earth frame at times ``t``: (n, 2)."""
        t = np.atleast_1d(np.asarray(t, float))
        if self.dist.current is None:
            return np.zeros((t.size, 2))
        return self.dist.current.at(t)

    def faulty(self, t: np.ndarray, commands: np.ndarray) -> np.ndarray:
        """The commands (n, n_act) at step times ``t`` as the faulty actuators take them."""
        out = np.array(commands, float)
        for fault, j in self._faults:
            hit = t >= fault.at
            if not hit.any():
                continue
            if fault.kind == "thruster_stops":
                out[hit, j] = 0.0
            elif fault.kind == "propeller_reduced":
                out[hit, j] *= fault.factor
            else:  # rudder_sticks: where it was at the start of the call it stuck in
                if j not in self._stuck:
                    self._stuck[j] = float(self.a[j])
                out[hit, j] = self._stuck[j]
        return out

    def advance(self, commands: np.ndarray) -> SimResult:
        """Apply per-step ``commands`` (n, n_act) for n steps of ``dt``; the run (times on
        this plant's clock) with the commands the actuators took."""
        commands = np.atleast_2d(np.asarray(commands, float))
        n = commands.shape[0]
        t = self.t + self.dt * np.arange(n)
        C = self.faulty(t, commands)
        d = disturbance_columns(n, self.true_wind(t), self.current(t), self.dist.errors)
        sim = simulate(self.model, self.x, self.a, C, self.dt, disturbance=d)
        sim.t = self.t + sim.t
        self.t = float(sim.t[-1])
        self.x, self.a = sim.states[-1].copy(), sim.actuators[-1].copy()
        self._record(sim.t[1:], sim.states[1:])
        return sim

    def _record(self, t: np.ndarray, states: np.ndarray) -> None:
        end = self._n + t.size
        if end > self._T.size:  # grow by doubling: appending stays O(1) per step
            size = max(end, 2 * self._T.size)
            self._T = np.resize(self._T, size)
            self._X = np.resize(self._X, (size, 6))
        self._T[self._n : end], self._X[self._n : end] = t, states
        self._n = end

    def history(self) -> tuple[np.ndarray, np.ndarray]:
        """(t (n,), states (n, 6)) of the whole run so far (views: copy to keep)."""
        return self._T[: self._n], self._X[: self._n]

    def state_at(self, t: float) -> np.ndarray:
        """The true state at time ``t`` of the run (linear between steps, clamped to the
        run; heading unwrapped, as integrated)."""
        T, X = self.history()
        j = int(np.clip(np.searchsorted(T, t), 1, max(1, T.size - 1)))
        if T.size == 1:
            return X[0].copy()
        w = float(np.clip((t - T[j - 1]) / (T[j] - T[j - 1]), 0.0, 1.0))
        return X[j - 1] + w * (X[j] - X[j - 1])

    def odometry(self, t: float) -> tuple[float, np.ndarray] | None:
        """The newest odometry delivered by time ``t``: (stamp [s], measured state), the
        state when the sample was taken plus the sensor's noise; None before the first."""
        s = self.dist.sensing
        k = s.sample_index(t)
        if k is None:
            return None
        tk = k * s.period
        if tk < self._T[0] - 1e-9:
            return None
        x = self.state_at(tk) + s.state_noise() * s.noise(0, k, 6)
        x[IPSI] = float(wrap_angle(x[IPSI]))
        return tk, x

    def wind_reading(self, t: float) -> tuple[float, float]:
        """The wind sensor's reading (speed [m/s], direction [rad]) of the sample taken
        at ``t`` (sampled like the odometry, without its latency)."""
        s = self.dist.sensing
        k = round(t / s.period)
        speed, direction = self.true_wind(t)[0]
        e = s.noise(1, k, 2)
        return max(0.0, speed + s.wind_speed * e[0]), float(
            wrap_angle(direction + s.wind_direction * e[1])
        )

    def current_reading(self, t: float) -> tuple[float, float]:
        """The current sensor's reading (c_x, c_y) [m/s, earth frame] of the sample taken
        at ``t`` (sampled like the wind)."""
        s = self.dist.sensing
        c = self.current(t)[0] + s.current * s.noise(2, round(t / s.period), 2)
        return float(c[0]), float(c[1])
