"""Froude similarity between a ship's planning problem and its reference copy's
(docs/scaling.md).

A ship whose length is not ``ships.scaling.REFERENCE_LENGTH`` is planned as its
Froude-similar reference copy in the port scaled by 1/lambda: requests go in through
:meth:`Similarity.to_reference`, plans come out through :meth:`Similarity.from_reference`.
Lengths scale with lambda, speeds and times with sqrt(lambda), angles not, yaw rates and
propeller revolutions with 1/sqrt(lambda). This is the one place where a problem or a plan
changes scale.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import shapely.affinity

from .port import Berth, BerthFace, DockingPose, Port
from .problem import PlanRequest
from .ships.model import STATE_NAMES
from .ships.scaling import ACTUATOR_POWERS, REFERENCE_LENGTH, STATE_POWERS
from .trajectory import PlanResult, Trajectory, WarmStart
from .verify import Checks

#: Powers of lambda of the dimensional entries of a plan's checks (all others are flags,
#: ratios or angles).
CHECK_POWERS = {
    "min_clearance": 1.0,
    "max_defect": 1.0,
    "open_loop_drift": 1.0,
    "open_loop_drift_lagged": 1.0,
    "band_violation": 0.5,
    "path_length": 1.0,
    "route_length": 1.0,
}
#: Powers of lambda of the terminal errors.
TERMINAL_POWERS = {"position": 1.0, "heading": 0.0, "speed": 0.5, "yaw_rate": -0.5}


@dataclass(frozen=True)
class Similarity:
    """Lambda = L_ship / L_reference and the range power of each actuator (0 for angles,
    -0.5 for revolutions)."""

    ratio: float
    actuator_powers: tuple[float, ...]

    @classmethod
    def of(cls, params) -> Similarity:
        """The similarity of a ship (``ShipParams``) to its reference copy."""
        powers = tuple(ACTUATOR_POWERS[a.unit][0] for a in params.actuators)
        return cls(params.froude_ratio, powers)

    def _k(self, up: bool, power: float) -> float:
        return (self.ratio if up else 1.0 / self.ratio) ** power

    def states(self, X, up: bool) -> np.ndarray:
        """States (6,) or (6, n), lab order, to (``up``) or from the ship's scale."""
        k = np.array([self._k(up, p) for p in STATE_POWERS])
        X = np.asarray(X, float)
        return X * (k if X.ndim == 1 else k[:, None])

    def actuators(self, A, up: bool) -> np.ndarray:
        """Actuator positions (n_act,) or (n_act, n)."""
        k = np.array([self._k(up, p) for p in self.actuator_powers])
        A = np.asarray(A, float)
        return A * (k if A.ndim == 1 else k[:, None])

    def time(self, t, up: bool):
        return t * self._k(up, 0.5)

    def length(self, d, up: bool):
        return d * self._k(up, 1.0)

    def pose(self, g: DockingPose, up: bool) -> DockingPose:
        x, u, y, v, _, r = self.states([g.x, g.u, g.y, g.v, g.psi, g.r], up)
        return DockingPose(float(x), float(y), g.psi, float(u), float(v), float(r))

    def port(self, port: Port, up: bool) -> Port:
        """The port with its water, berth faces and berths scaled about the origin."""
        k = self._k(up, 1.0)
        water = shapely.affinity.scale(port.water, k, k, origin=(0.0, 0.0))
        faces = tuple(
            BerthFace(f.name, (f.p0[0] * k, f.p0[1] * k), (f.p1[0] * k, f.p1[1] * k))
            for f in port.berth_faces
        )
        berths = tuple(Berth(b.name, self.pose(b.pose, up)) for b in port.berths)
        return Port(port.name, port.source, water, faces, berths)

    def request(self, req: PlanRequest, up: bool) -> PlanRequest:
        acts = req.start_actuators
        return PlanRequest(
            tuple(float(s) for s in self.states(req.start, up)),
            self.pose(req.goal, up),
            float(req.wind_speed * self._k(up, 0.5)),
            req.wind_direction,
            float(self.time(req.stamp, up)),
            None if acts is None else tuple(float(a) for a in self.actuators(acts, up)),
            tuple(float(c * self._k(up, 0.5)) for c in req.current),
            req.lost_actuators,
        )

    def warm_start(self, w: WarmStart | None, up: bool, stamp: float | None = None):
        """A warm start at the other scale (``stamp``: its exact stamp there, if known).
        Its corridor regions stay those of the reference problem: only the planner that
        made them uses them."""
        if w is None:
            return None
        s = self.time(w.stamp, up) if stamp is None else stamp
        return WarmStart(
            self.time(w.t, up),
            self.states(w.X, up),
            self.actuators(w.A, up),
            s,
            w.regions,
            w.own,
            w.equilibrium,
        )

    def checks_dict(self, d: dict, up: bool) -> dict:
        """The dimensional entries of checks (``CHECK_POWERS``, terminal errors) scaled."""
        out = dict(d)
        for key, power in CHECK_POWERS.items():
            if isinstance(out.get(key), (int, float)) and not isinstance(out[key], bool):
                out[key] = out[key] * self._k(up, power)
        if isinstance(out.get("terminal_error"), dict):
            out["terminal_error"] = {
                k: v * self._k(up, TERMINAL_POWERS.get(k, 0.0))
                for k, v in out["terminal_error"].items()
            }
        return out

    def checks(self, c: Checks | None, up: bool) -> Checks | None:
        """A plan's verification at the other scale (``checks_dict`` on its fields)."""
        if c is None:
            return None
        fields = self.checks_dict({f.name: getattr(c, f.name) for f in dataclasses.fields(c)}, up)
        fields["quality"] = self.checks_dict(c.quality, up)
        fields["length_unit"] = self.length(c.length_unit, up)
        return dataclasses.replace(c, **fields)

    def trajectory(self, tr: Trajectory, ship: str, stamp: float) -> Trajectory:
        """A reference plan at the ship's scale, named ``ship``, stamped ``stamp``."""
        problem = dict(tr.problem)
        for key in ("start", "goal"):
            if key in problem:
                X = self.states([problem[key][n] for n in STATE_NAMES], True)
                problem[key] = dict(zip(STATE_NAMES, map(float, X), strict=True))
        if isinstance(problem.get("wind"), dict):
            w = problem["wind"]
            problem["wind"] = {**w, "speed": w["speed"] * self._k(True, 0.5)}
        if isinstance(problem.get("current"), dict):
            problem["current"] = {k: v * self._k(True, 0.5) for k, v in problem["current"].items()}
        if isinstance(problem.get("ship"), dict):
            sh = problem["ship"]
            problem["ship"] = {
                **sh,
                "name": ship,
                "L": self.length(sh["L"], True),
                "B": self.length(sh["B"], True),
                "reference": sh["name"],
            }
        problem["froude_scale"] = {
            "ratio": self.ratio,
            "reference_length": REFERENCE_LENGTH,
            "note": "ship, start, goal, wind and current are at the ship's scale; the other blocks "
            "describe the problem solved for the ship's reference copy in the port "
            "scaled by 1/ratio (docs/scaling.md)",
        }
        return dataclasses.replace(
            tr,
            stamp=stamp,
            ship=ship,
            message=self.note(tr.message),
            wind=(tr.wind[0] * self._k(True, 0.5), tr.wind[1]),
            current=tuple(c * self._k(True, 0.5) for c in tr.current),
            t=self.time(tr.t, True),
            X=self.states(tr.X, True),
            A=self.actuators(tr.A, True),
            checks=self.checks_dict(tr.checks, True),
            problem=problem,
        )

    def result(self, res: PlanResult, ship: str, stamp: float) -> PlanResult:
        """A reference plan call's result at the ship's scale."""
        traj = res.trajectory
        return dataclasses.replace(
            res,
            reason=self.note(res.reason),
            trajectory=None if traj is None else self.trajectory(traj, ship, stamp),
            checks=self.checks(res.checks, True),
            tf=None if res.tf is None else float(self.time(res.tf, True)),
            warm_start=self.warm_start(res.warm_start, True, stamp),
        )

    def note(self, text: str) -> str:
        """``text`` marked as a statement about the reference copy (its numbers)."""
        return f"{text} [reference copy, 1:{self.ratio:.4g}]"
