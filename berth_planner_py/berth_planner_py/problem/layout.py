"""Where everything sits in the NLP's vectors: decision variables, parameters, constraints.

One place for every offset and scale (docs/nlp.md, "Variables and scaling"): the
transcription builds its expressions through these layouts and the planner packs values
and reads bounds through them, so no index is written twice.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..ships.model import N_ENVIRONMENT, environment

#: Scales of the decision variables: positions, speeds, heading, yaw rate (lab order
#: x, u, y, v, psi, r; the NLP sees value / scale), and of the final time tf [s].
STATE_SCALE = np.array([10.0, 0.5, 10.0, 0.5, 1.0, 0.05])
TF_SCALE = 100.0
#: The speed-band rows are multiplied by this (metres per second are small numbers).
BAND_SCALE = 10.0
#: Terminal "hold" tolerances on du/dt, dv/dt [m/s^2] and dr/dt [rad/s^2], and the scales
#: the accelerations are divided by in the NLP (typical magnitudes, so that a guess that
#: does not hold still is an O(1) violation, not O(1e4): that scaling stalled IPOPT).
HOLD_TOL = (2e-4, 2e-4, 2e-5)
HOLD_SCALE = (1e-2, 1e-2, 1e-3)


@dataclass(frozen=True, eq=False)
class VariableLayout:
    """The scaled decision vector V = [X (6, N+1), A (na, N+1), tf], column-major: knot by
    knot. ``a_scale`` (na,): the actuators' scales (their largest magnitude)."""

    N: int
    na: int
    a_scale: np.ndarray

    @property
    def nx(self) -> int:
        return 6 * (self.N + 1)

    @property
    def nv(self) -> int:
        return self.nx + self.na * (self.N + 1) + 1

    def pack(self, X: np.ndarray, A: np.ndarray, tf: float) -> np.ndarray:
        """V from states X (6, N+1), actuator positions A (na, N+1) and tf [s]."""
        Xs = (X / STATE_SCALE[:, None]).ravel(order="F")
        As = (A / self.a_scale[:, None]).ravel(order="F")
        return np.concatenate([Xs, As, [tf / TF_SCALE]])

    def unpack(self, V) -> tuple[np.ndarray, np.ndarray, float]:
        """(X (6, N+1), A (na, N+1), tf [s]) from V."""
        V = np.asarray(V, dtype=float).ravel()
        X = V[: self.nx].reshape((6, self.N + 1), order="F") * STATE_SCALE[:, None]
        A = V[self.nx : self.nv - 1].reshape((self.na, self.N + 1), order="F")
        return X, A * self.a_scale[:, None], float(V[-1] * TF_SCALE)

    def tf(self, V) -> float:
        """The final time [s] of V."""
        return float(np.asarray(V).ravel()[-1] * TF_SCALE)

    def symbolic(self, V) -> tuple:
        """(X, A, tf) of a CasADi vector V, unscaled."""
        import casadi as ca

        nx = self.nx
        X = ca.diag(ca.DM(STATE_SCALE)) @ ca.reshape(V[:nx], 6, self.N + 1)
        A = ca.diag(ca.DM(self.a_scale)) @ ca.reshape(V[nx : self.nv - 1], self.na, self.N + 1)
        return X, A, V[-1] * TF_SCALE


#: Length of P before the half-planes: the goal (3) and the environment.
_HEAD = 3 + N_ENVIRONMENT


@dataclass(frozen=True)
class ParameterLayout:
    """The parameter vector P = [goal x, y, psi (3), environment (4: wind speed,
    direction, current c_x, c_y; ``ships.model.ENVIRONMENT_NAMES``), half-plane normals
    (m, 2 S) column-major, half-plane offsets (m, S) column-major]: for each of the S
    collision samples, m half-planes n . z <= b in the earth frame [m]."""

    S: int
    m: int

    @property
    def size(self) -> int:
        return _HEAD + 3 * self.S * self.m

    @property
    def _normals(self) -> slice:
        return slice(_HEAD, _HEAD + 2 * self.S * self.m)

    @property
    def _offsets(self) -> slice:
        return slice(_HEAD + 2 * self.S * self.m, self.size)

    def pack(self, goal, env, normals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        """P from the goal (x, y, psi), the environment (``ships.model.environment``), and
        each sample's half-planes: ``normals`` (S, m, 2), ``offsets`` (S, m)."""
        Amat = np.concatenate([normals[s] for s in range(self.S)], axis=1)  # (m, 2S)
        head = np.concatenate([np.asarray(goal, float), environment(env)])
        return np.concatenate([head, Amat.ravel(order="F"), offsets.ravel()])

    def halfplanes(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(normals (m, 2 S), offsets (m, S)) of a numeric P; sample s uses columns
        2 s, 2 s + 1 of the normals and column s of the offsets."""
        Amat = P[self._normals].reshape((self.m, 2 * self.S), order="F")
        return Amat, P[self._offsets].reshape((self.m, self.S), order="F")

    def symbolic(self, P) -> tuple:
        """(goal (3), environment (4), normals (m, 2 S), offsets (m, S)) of a CasADi
        vector P."""
        import casadi as ca

        normals = ca.reshape(P[self._normals], self.m, 2 * self.S)
        offsets = ca.reshape(P[self._offsets], self.m, self.S)
        return P[0:3], P[3:_HEAD], normals, offsets


@dataclass(frozen=True)
class ConstraintBlock:
    """Rows [start, stop) of the constraint vector g, and their bounds without a request."""

    name: str
    start: int
    stop: int
    lower: np.ndarray
    upper: np.ndarray

    @property
    def rows(self) -> slice:
        return slice(self.start, self.stop)

    @property
    def size(self) -> int:
        return self.stop - self.start


class ConstraintLayout:
    """The ordered named blocks of g (docs/nlp.md lists them with their meaning)."""

    def __init__(self) -> None:
        self.blocks: dict[str, ConstraintBlock] = {}
        self.size = 0

    def add(self, name: str, n: int, lower, upper) -> ConstraintBlock:
        """Append a block of ``n`` rows with bounds ``lower``, ``upper`` (broadcast)."""
        lo = np.broadcast_to(np.asarray(lower, float), n).astype(float)
        hi = np.broadcast_to(np.asarray(upper, float), n).astype(float)
        block = ConstraintBlock(name, self.size, self.size + n, lo, hi)
        self.blocks[name] = block
        self.size += n
        return block

    def __contains__(self, name: str) -> bool:
        return name in self.blocks

    def __getitem__(self, name: str) -> ConstraintBlock:
        return self.blocks[name]

    @property
    def lbg(self) -> np.ndarray:
        return np.concatenate([b.lower for b in self.blocks.values()])

    @property
    def ubg(self) -> np.ndarray:
        return np.concatenate([b.upper for b in self.blocks.values()])

    def violations(self, g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> dict[str, float]:
        """Largest violation of each block [its NLP units; <= 0 when it holds]."""
        out = {}
        for name, b in self.blocks.items():
            r = b.rows
            v = np.maximum(g[r] - ubg[r], lbg[r] - g[r])
            out[name] = float(np.max(v)) if v.size else 0.0
        return out


def uses_terminal_hold(options, actuator_names) -> bool:
    """Whether the plan must end holding still (``options.terminal_hold``; None: on for
    ships with a bow thruster, which can hold a pose against the wind)."""
    hold = options.terminal_hold
    return bool("n_bt" in actuator_names if hold is None else hold)


def constraint_layout(
    options, n_free: int, n_vertices: int, terminal_hold: bool
) -> ConstraintLayout:
    """The blocks of g for ``options`` (``PlannerOptions``), ``n_free`` actuators that are
    not fixed, a ship domain of ``n_vertices`` vertices: sizes and request-free bounds."""
    N = options.n_segments
    S = N * options.rk4_substeps + 1
    tol = options.goal_tolerance
    lay = ConstraintLayout()
    lay.add("dynamics", 6 * N, 0.0, 0.0)
    lay.add("actuator_rate", 2 * n_free * N, -np.inf, 0.0)
    if options.speed_band.enabled:  # (upper, lower) per sample after the start
        lay.add("speed_band", 2 * (S - 1), -np.inf, 0.0)
    if options.collision_avoidance and options.collision_formulation == "winding":
        lay.add("collision", n_vertices * N, -np.inf, 0.0)  # every vertex, knots 1..N
    elif options.collision_avoidance:
        lay.add("collision", S * options.collision_faces, -np.inf, 0.0)  # sample-major
    lay.add("terminal_position", 1, -np.inf, 0.0)
    lay.add("terminal_heading", 1, -tol.heading, tol.heading)
    if terminal_hold:
        lim = np.array(HOLD_TOL) / np.array(HOLD_SCALE)
        lay.add("terminal_hold", 3, -lim, lim)
    return lay
