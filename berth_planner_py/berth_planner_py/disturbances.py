"""What the simulated ship meets besides the planner's model (docs/disturbances.md): gusty
wind, a slowly varying current, per-group model errors, imperfect sensing and actuator
faults. One implementation, seeded and reproducible, used by the ROS-free closed loop,
the closed-loop study and the mock ship (through :class:`~berth_planner_py.plant.Plant`).

Times are seconds since the start of a run (the simulated ship's clock); angles radians;
the earth frame is the MMG frame (x0, y0, headings clockwise from x0).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .ships.model import ERROR_GROUPS

#: Davenport's length scale [m] (Davenport 1961, "The spectrum of horizontal gustiness
#: near the ground in high winds", Q. J. R. Meteorol. Soc. 87: 194-211), for full-scale
#: winds around ships of order FULL_SCALE_SHIP_LENGTH.
DAVENPORT_LENGTH = 1200.0
#: Ship length [m] Davenport's length scale is taken to belong to: a model of length L
#: meets Froude-similar gusts with the length scale DAVENPORT_LENGTH * L / this
#: (docs/disturbances.md, "Gusty wind"; 36 m for the 3 m models).
FULL_SCALE_SHIP_LENGTH = 100.0
#: Standard deviation of the lateral gust component per unit of the longitudinal one
#: (IEC 61400-1 turbulence model: sigma_2 = 0.8 sigma_1); it turns the wind direction.
LATERAL_RATIO = 0.8
#: Harmonics per gust component and the band of x = length f / U they cover (the
#: spectrum's peak lies near x = 1; outside the band is under 5 % of the variance,
#: which the normalisation puts back into the band).
GUST_HARMONICS = 200
GUST_BAND = (0.01, 100.0)
#: Slow variation of the current: relative amplitude of its speed, swing of its
#: direction [rad] and period [s] at the 3 m model scale (times scale with sqrt of the
#: Froude ratio).
CURRENT_VARIATION = 0.2
CURRENT_SWING = math.radians(10.0)
CURRENT_PERIOD = 300.0
ACTUATOR_FAULTS = ("thruster_stops", "rudder_sticks", "propeller_reduced")
#: Most wind readings a WindEstimator keeps (a 100 Hz sensor over 100 s).
MAX_READINGS = 10_000


def davenport(f: np.ndarray, mean_speed: float, length: float) -> np.ndarray:
    """Davenport's spectrum shape S(f) [(m/s)^2 / Hz] up to a constant factor: f S(f) is
    proportional to x^2 / (1 + x^2)^(4/3), x = ``length`` f / ``mean_speed``."""
    x = length * np.asarray(f, float) / mean_speed
    return x**2 / (1.0 + x**2) ** (4.0 / 3.0) / np.asarray(f, float)


@dataclass(frozen=True)
class Gusts:
    """Gusty wind: a mean wind ``mean_speed`` [m/s] from ``mean_direction`` [rad] with
    longitudinal and lateral turbulence of Davenport's spectrum, standard deviations
    ``intensity`` * mean speed and LATERAL_RATIO times that, length scale ``length`` [m];
    a sum of GUST_HARMONICS cosines per component with random frequencies (within
    log-spaced bins) and phases drawn from ``seed``."""

    mean_speed: float
    mean_direction: float
    intensity: float = 0.0
    length: float = DAVENPORT_LENGTH * 3.0 / FULL_SCALE_SHIP_LENGTH
    seed: int = 0
    _harmonics: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name, value in (("mean_speed", self.mean_speed), ("intensity", self.intensity)):
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"gusts.{name}", f"expected a finite value >= 0, got {value}")
        if not math.isfinite(self.mean_direction):
            raise InputError("gusts.mean_direction", f"not finite: {self.mean_direction}")
        if not (math.isfinite(self.length) and self.length > 0.0):
            raise InputError("gusts.length", f"expected a length > 0 m, got {self.length}")
        object.__setattr__(self, "_harmonics", self._draw())

    def _draw(self) -> tuple:
        """(frequencies [Hz], amplitudes [m/s], phases [rad]), each (2, GUST_HARMONICS):
        longitudinal then lateral."""
        rng = np.random.default_rng(np.random.SeedSequence([int(self.seed), 0x6057]))
        sigma = self.intensity * self.mean_speed
        if sigma == 0.0:
            return np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1))
        scale = self.mean_speed / self.length
        edges = scale * np.geomspace(*GUST_BAND, GUST_HARMONICS + 1)
        out_f, out_a, out_p = [], [], []
        for std in (sigma, LATERAL_RATIO * sigma):
            f = np.exp(rng.uniform(np.log(edges[:-1]), np.log(edges[1:])))
            a = np.sqrt(2.0 * davenport(f, self.mean_speed, self.length) * np.diff(edges))
            a *= std / math.sqrt(0.5 * np.sum(a**2))  # variance sum a^2 / 2 = std^2
            out_f.append(f)
            out_a.append(a)
            out_p.append(rng.uniform(0.0, 2.0 * math.pi, f.size))
        return np.array(out_f), np.array(out_a), np.array(out_p)

    def fluctuation(self, t) -> np.ndarray:
        """Longitudinal and lateral gust components [m/s] at times ``t`` (n,): (2, n)."""
        f, a, p = self._harmonics
        t = np.atleast_1d(np.asarray(t, float))
        return np.einsum("ck,ckn->cn", a, np.cos(2.0 * math.pi * f[:, :, None] * t + p[:, :, None]))

    def at(self, t) -> np.ndarray:
        """True wind (speed [m/s], direction it blows from [rad]) at times ``t``: (n, 2)."""
        du, dv = self.fluctuation(t)
        c, s = math.cos(self.mean_direction), math.sin(self.mean_direction)
        fx = (self.mean_speed + du) * c - dv * s  # the "from" vector: speed along it
        fy = (self.mean_speed + du) * s + dv * c
        return np.column_stack([np.hypot(fx, fy), np.arctan2(fy, fx)])


@dataclass(frozen=True)
class Current:
    """A current uniform in space, ``speed`` [m/s] setting toward ``direction`` [rad],
    slowly varying: speed x (1 + ``variation`` sin) and direction + ``swing`` sin, period
    ``period`` [s], phases from ``seed``."""

    speed: float
    direction: float
    variation: float = CURRENT_VARIATION
    swing: float = CURRENT_SWING
    period: float = CURRENT_PERIOD
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("speed", "variation", "swing"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"current.{name}", f"expected a finite value >= 0, got {value}")
        if not math.isfinite(self.direction):
            raise InputError("current.direction", f"not finite: {self.direction}")
        if not (math.isfinite(self.period) and self.period > 0.0):
            raise InputError("current.period", f"expected a period > 0 s, got {self.period}")
        if self.variation >= 1.0:
            raise InputError("current.variation", f"expected < 1, got {self.variation}")

    def at(self, t) -> np.ndarray:
        """Current velocity over ground (c_x, c_y) [m/s] in the earth frame at ``t``: (n, 2)."""
        rng = np.random.default_rng(np.random.SeedSequence([int(self.seed), 0xC0]))
        p1, p2 = rng.uniform(0.0, 2.0 * math.pi, 2)
        w = 2.0 * math.pi * np.atleast_1d(np.asarray(t, float)) / self.period
        speed = self.speed * (1.0 + self.variation * np.sin(w + p1))
        heading = self.direction + self.swing * np.sin(w + p2)
        return np.column_stack([speed * np.cos(heading), speed * np.sin(heading)])


@dataclass(frozen=True)
class ActuatorFault:
    """From time ``at`` [s] on: ``thruster_stops`` (the bow thruster's command is 0),
    ``rudder_sticks`` (actuator ``actuator``, default the first rudder, stays where it
    was at ``at``) or ``propeller_reduced`` (the propeller's commands times ``factor``)."""

    kind: str
    at: float
    actuator: str | None = None
    factor: float = 0.5

    def __post_init__(self) -> None:
        if self.kind not in ACTUATOR_FAULTS:
            raise InputError("fault.kind", f"{self.kind!r}: expected one of {ACTUATOR_FAULTS}")
        if not (math.isfinite(self.at) and self.at >= 0.0):
            raise InputError("fault.at", f"expected a time >= 0 s, got {self.at}")
        if not (math.isfinite(self.factor) and 0.0 <= self.factor <= 1.0):
            raise InputError("fault.factor", f"expected 0..1, got {self.factor}")

    def target(self, names: tuple[str, ...]) -> int:
        """Index of the faulty actuator in ``names``; InputError naming ``fault.actuator``
        when the ship has none of that kind (e.g. a bow thruster on ship B)."""
        if self.actuator is not None:
            wanted = [self.actuator]
        else:
            wanted = {
                "thruster_stops": ["n_bt"],
                "rudder_sticks": ["delta_port", "delta"],
                "propeller_reduced": ["n_prop"],
            }[self.kind]
        for name in wanted:
            if name in names:
                return names.index(name)
        raise InputError("fault.actuator", f"{self.kind}: the ship has no {wanted[0]!r}")


@dataclass(frozen=True)
class Sensing:
    """Odometry and wind sensing: white noise of standard deviations ``position`` [m],
    ``heading`` [rad], ``speed`` [m/s] (u, v) and ``yaw_rate`` [rad/s]; samples every
    ``period`` [s], each delivered ``latency`` [s] after it was taken; none taken during
    ``dropouts`` ((start, duration) [s] pairs). The wind sensor: noise ``wind_speed``
    [m/s] and ``wind_direction`` [rad]. The current sensor (a Doppler log's velocity
    through the water against the ship's velocity over ground): noise ``current`` [m/s]
    on each earth-frame component. Noise from ``seed``."""

    position: float = 0.0
    heading: float = 0.0
    speed: float = 0.0
    yaw_rate: float = 0.0
    latency: float = 0.0
    period: float = 0.1
    dropouts: tuple[tuple[float, float], ...] = ()
    wind_speed: float = 0.0
    wind_direction: float = 0.0
    current: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in (
            "position",
            "heading",
            "speed",
            "yaw_rate",
            "latency",
            "wind_speed",
            "wind_direction",
            "current",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"sensing.{name}", f"expected a finite value >= 0, got {value}")
        if not (math.isfinite(self.period) and self.period > 0.0):
            raise InputError("sensing.period", f"expected a period > 0 s, got {self.period}")
        drops = tuple((float(a), float(b)) for a, b in self.dropouts)
        if any(not (math.isfinite(a) and math.isfinite(b) and b > 0.0) for a, b in drops):
            raise InputError("sensing.dropouts", f"expected (start, duration > 0) pairs: {drops}")
        object.__setattr__(self, "dropouts", drops)

    def state_noise(self) -> np.ndarray:
        """Standard deviations of the state in lab order [x, u, y, v, psi, r]."""
        p, s = self.position, self.speed
        return np.array([p, s, p, s, self.heading, self.yaw_rate])

    def sample_index(self, t: float) -> int | None:
        """Index k of the newest odometry sample (taken at k * period) delivered by time
        ``t`` [s]: the last one taken outside the dropouts; None before the first."""
        k = math.floor((t - self.latency) / self.period + 1e-9)
        while k >= 0:
            tk = k * self.period
            drop = next(((a, b) for a, b in self.dropouts if a <= tk < a + b), None)
            if drop is None:
                return k
            k = math.ceil(drop[0] / self.period - 1e-9) - 1
        return None

    def noise(self, stream: int, k: int, size: int) -> np.ndarray:
        """Standard normal noise of sample ``k`` of ``stream`` (0 odometry, 1 wind, 2
        current): the same for the same seed, whoever asks and in which order."""
        rng = np.random.default_rng(np.random.SeedSequence([int(self.seed), stream, k % (1 << 62)]))
        return rng.standard_normal(size)


@dataclass(frozen=True)
class Disturbances:
    """Everything the simulated ship meets beyond the planner's model. ``wind``: gusts
    (None: the calm or steady wind of the caller); ``errors``: factors by model-error
    group (ERROR_GROUPS; missing groups exact)."""

    gusts: Gusts | None = None
    current: Current | None = None
    errors: dict = field(default_factory=dict)
    sensing: Sensing = field(default_factory=Sensing)
    faults: tuple[ActuatorFault, ...] = ()

    def __post_init__(self) -> None:
        for group, factor in self.errors.items():
            if group not in ERROR_GROUPS:
                raise InputError("errors", f"{group!r}: expected groups of {ERROR_GROUPS}")
            if not (math.isfinite(factor) and factor > 0.0):
                raise InputError(f"errors.{group}", f"expected a factor > 0, got {factor}")
        object.__setattr__(self, "faults", tuple(self.faults))


def sample_errors(rng: np.random.Generator, bound: float) -> dict[str, float]:
    """Model-error factors 1 + e per group, e uniform in [-bound, bound]."""
    return {g: float(1.0 + rng.uniform(-bound, bound)) for g in ERROR_GROUPS}


class WindowMean:
    """The mean of a sensor's 2-vectors over the last ``window`` seconds (``name``: the
    parameter that set the window, for its error)."""

    def __init__(self, window: float, name: str = "window") -> None:
        if not (math.isfinite(window) and window >= 0.0):
            raise InputError(name, f"expected a window >= 0 s, got {window}")
        self.window = float(window)
        self._readings: deque[tuple[float, float, float]] = deque()  # t, vector
        self._sum = np.zeros(2)

    def add_vector(self, t: float, vx: float, vy: float) -> None:
        """A reading (vx, vy) at time ``t`` [s]."""
        if self._readings and t < self._readings[-1][0]:  # a clock that went back
            self._readings.clear()
            self._sum[:] = 0.0
        self._readings.append((float(t), float(vx), float(vy)))
        self._sum += (vx, vy)
        cut = float(t) - self.window
        while len(self._readings) > 1 and (
            self._readings[0][0] < cut or len(self._readings) > MAX_READINGS
        ):  # out of the window, or more than a sensor sends (stamps that do not move)
            _, fx, fy = self._readings.popleft()
            self._sum -= (fx, fy)

    def mean(self) -> np.ndarray | None:
        """The mean vector over the window; None before any reading."""
        if not self._readings:
            return None
        return self._sum / len(self._readings)


class WindEstimator(WindowMean):
    """The wind the planner freezes at a request: the mean of the wind sensor's "from"
    vectors over the last ``window`` seconds (docs/disturbances.md, "What the planner
    freezes"), so that a gust sampled at the request is not taken for the wind."""

    def __init__(self, window: float) -> None:
        super().__init__(window, "wind_window")

    def add(self, t: float, speed: float, direction: float) -> None:
        """A reading at time ``t`` [s]: speed [m/s], direction it blows from [rad]."""
        self.add_vector(t, speed * math.cos(direction), speed * math.sin(direction))

    def estimate(self) -> tuple[float, float] | None:
        """(speed [m/s], direction [rad]) of the mean over the window; None before any."""
        m = self.mean()
        if m is None:
            return None
        return float(math.hypot(*m)), float(math.atan2(m[1], m[0]))


class CurrentEstimator(WindowMean):
    """The current the planner freezes at a request: the mean over the last ``window``
    seconds of the current sensor's velocities over ground (c_x, c_y) [m/s, earth frame]
    (docs/disturbances.md, "What the planner freezes")."""

    def __init__(self, window: float) -> None:
        super().__init__(window, "current_window")

    def add(self, t: float, cx: float, cy: float) -> None:
        """A reading (c_x, c_y) [m/s] at time ``t`` [s]."""
        self.add_vector(t, cx, cy)

    def estimate(self) -> tuple[float, float] | None:
        """(c_x, c_y) [m/s] of the mean over the window; None before any reading."""
        m = self.mean()
        return None if m is None else (float(m[0]), float(m[1]))


def from_parameters(
    model,
    wind=(0.0, 0.0),
    period: float = 0.1,
    gust_intensity: float = 0.0,
    current=(0.0, 0.0),
    model_errors=None,
    odom_latency: float = 0.0,
    wind_noise=(0.0, 0.0),
    noise=(0.0, 0.0, 0.0, 0.0),
    noise_seed: int = 0,
    current_noise: float = 0.0,
) -> Disturbances:
    """Disturbances from the mock ship's parameters (docs/ros_interface.md), for a ship
    ``model`` in the mean ``wind`` (speed m/s, direction rad) sampled every ``period`` s:
    ``gust_intensity`` (Davenport gusts, length scale from the ship's length),
    ``current`` (speed m/s, direction it sets toward rad), ``model_errors`` (factors in
    ERROR_GROUPS order), ``odom_latency`` s, ``wind_noise`` (m/s, rad), ``noise``
    (odometry 1-sigma: position m, heading rad, speed m/s, yaw rate rad/s),
    ``noise_seed`` (of the noise, the gusts and the current's variation),
    ``current_noise`` (current sensor 1-sigma per component, m/s).
    InputError naming the parameter when one is malformed."""
    current = [float(v) for v in current]
    if len(current) != 2 or not all(math.isfinite(v) for v in current) or current[0] < 0:
        raise InputError("current", f"expected [speed >= 0 m/s, direction rad], got {current}")
    errors = [1.0] * len(ERROR_GROUPS) if model_errors is None else [float(v) for v in model_errors]
    if len(errors) != len(ERROR_GROUPS):
        raise InputError(
            "model_errors", f"expected {len(ERROR_GROUPS)} factors ({', '.join(ERROR_GROUPS)})"
        )
    wind_noise = [float(v) for v in wind_noise]
    noise = [float(v) for v in noise]
    if len(wind_noise) != 2:
        raise InputError("wind_noise", f"expected 2 sigmas (m/s, rad), got {wind_noise}")
    if len(noise) != 4:
        raise InputError("noise", f"expected 4 sigmas, got {noise}")
    if not (math.isfinite(current_noise) and current_noise >= 0.0):
        raise InputError("current_noise", f"expected a sigma >= 0 m/s, got {current_noise}")
    k = math.sqrt(model.params.froude_ratio)
    L = float(model.params["principal"]["L"])
    noise_seed = int(noise_seed)
    gusts = None
    if gust_intensity > 0.0:
        length = DAVENPORT_LENGTH * L / FULL_SCALE_SHIP_LENGTH
        gusts = Gusts(float(wind[0]), float(wind[1]), float(gust_intensity), length, noise_seed)
    flow = None
    if current[0] > 0.0:
        flow = Current(current[0], current[1], period=CURRENT_PERIOD * k, seed=noise_seed)
    sp, sh, sv, sr = noise
    return Disturbances(
        gusts=gusts,
        current=flow,
        errors={g: f for g, f in zip(ERROR_GROUPS, errors, strict=True) if f != 1.0},
        sensing=Sensing(
            position=sp,
            heading=sh,
            speed=sv,
            yaw_rate=sr,
            latency=float(odom_latency),
            period=float(period),
            wind_speed=wind_noise[0],
            wind_direction=wind_noise[1],
            current=float(current_noise),
            seed=noise_seed,
        ),
    )
