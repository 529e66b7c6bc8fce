"""Which measurements of the ship the planner accepts (docs/ros_interface.md, "Odometry
and actuator feedback the planner refuses").

A refused measurement raises :class:`~berth_planner_py.errors.InputError` naming the
field and the reason; the caller keeps what it had. ROS-free: the planner node converts
its messages to plain numbers first.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from . import frames
from .errors import InputError

#: A quaternion whose norm is further than this from 1 is refused (unitless).
NORM_TOLERANCE = 0.01
#: Largest roll or pitch [rad] of a ship's pose: beyond it the pose is not of a ship afloat
#: (30 deg; berthing trims and heels a few degrees).
MAX_TILT = math.radians(30.0)
#: Fastest ship clock accepted, in ship-clock seconds per wall second (a simulated clock
#: at 50x real time; the mock ship's demos run at 1-10x).
MAX_CLOCK_RATE = 50.0
#: Slack [s, ship clock] on a stamp's expected range: delivery jitter and reordering.
STAMP_SLACK = 1.0
#: A refused stamp that starts a new, self-consistent stream (a restarted ship or
#: simulator) is accepted as the ship's new clock after this many wall seconds [s].
NEW_CLOCK_AFTER = 2.0


def planar_yaw(qx: float, qy: float, qz: float, qw: float) -> float:
    """Yaw [rad] (ENU, ZYX convention) of a ship's orientation quaternion (x, y, z, w);
    InputError naming ``pose.orientation`` when it is not finite, not a unit quaternion
    (within NORM_TOLERANCE) or tilted more than MAX_TILT (roll or pitch)."""
    field = "pose.orientation"
    q = (qx, qy, qz, qw)
    if not all(math.isfinite(v) for v in q):
        raise InputError(field, f"non-finite quaternion {q}")
    norm = math.sqrt(sum(v * v for v in q))
    if abs(norm - 1.0) > NORM_TOLERANCE:
        raise InputError(
            field, f"not a unit quaternion (norm {norm:.4g}, tolerance {NORM_TOLERANCE:g})"
        )
    roll, pitch = frames.quaternion_to_roll_pitch(qx, qy, qz, qw)
    if max(abs(roll), abs(pitch)) > MAX_TILT:
        raise InputError(
            field,
            f"not a ship's pose: roll {math.degrees(roll):.1f} deg, pitch "
            f"{math.degrees(pitch):.1f} deg (at most {math.degrees(MAX_TILT):.0f} deg)",
        )
    return float(frames.quaternion_to_yaw(qx, qy, qz, qw))


def check_frame(frame_id: str, expected: str, field: str = "header.frame_id") -> None:
    """InputError unless ``frame_id`` is ``expected`` (a pose in another frame, or in none,
    cannot be used without a transform the planner does not have)."""
    if frame_id != expected:
        raise InputError(field, f"{frame_id!r} is not the planner's frame {expected!r}")


class ShipClock:
    """The ship's clock as its odometry stamps show it, guarded against implausible stamps.

    A stamp is accepted when it lies between STAMP_SLACK before the last accepted one and
    what the clock can have reached since at MAX_CLOCK_RATE (plus STAMP_SLACK). Others are
    refused (InputError naming ``header.stamp``) and do not move the clock. A refused
    stamp that starts a stream consistent in itself for NEW_CLOCK_AFTER wall seconds (a
    ship or simulator that restarted) becomes the new clock: ``check`` then returns True,
    so that estimates over the old clock (its rate) are dropped."""

    def __init__(self) -> None:
        self._last: tuple[float, float] | None = None  # (stamp s, wall s) last accepted
        self._new: tuple[float, float, float, float] | None = None  # candidate stream

    def check(self, stamp: float, wall: float) -> bool:
        """Accept ``stamp`` [s] received at ``wall`` [s, monotonic]; True when it starts a
        new clock (the first stamp, or a restarted one)."""
        if not math.isfinite(stamp):
            raise InputError("header.stamp", f"non-finite stamp {stamp}")
        if self._last is None:
            self._last, self._new = (stamp, wall), None
            return True
        if _follows(self._last, stamp, wall):
            self._last, self._new = (stamp, wall), None
            return False
        new = self._new
        if new is not None and _follows((new[2], new[3]), stamp, wall):
            if wall - new[1] >= NEW_CLOCK_AFTER:
                self._last, self._new = (stamp, wall), None
                return True
            self._new = (new[0], new[1], stamp, wall)
        else:
            self._new = (stamp, wall, stamp, wall)
        s0, w0 = self._last
        raise InputError(
            "header.stamp",
            f"{stamp:.3f} s is {stamp - s0:+.3f} s from the last accepted stamp {s0:.3f} s, "
            f"received {wall - w0:.2f} s ago (the ship's clock runs forward, at most "
            f"{MAX_CLOCK_RATE:g}x real time)",
        )


def _follows(last: tuple[float, float], stamp: float, wall: float) -> bool:
    s0, w0 = last
    return s0 - STAMP_SLACK <= stamp <= s0 + MAX_CLOCK_RATE * max(wall - w0, 0.0) + STAMP_SLACK


def actuator_positions(
    names: Sequence[str], positions: Sequence[float], wanted: Sequence[str], lo, hi
) -> list[float]:
    """The positions of the actuators ``wanted`` (model units: rad, rps) from a report of
    ``names`` and ``positions``; InputError naming ``actuators`` when one is missing, not
    finite or outside its physical range [lo, hi] (by more than 1 % of its span)."""
    if len(names) != len(positions):
        raise InputError("actuators", f"{len(names)} names but {len(positions)} positions")
    given = dict(zip(names, positions, strict=True))
    out = []
    for i, name in enumerate(wanted):
        if name not in given:
            raise InputError("actuators", f"no position for {name!r} (got {sorted(given)})")
        v = float(given[name])
        check_actuator_range(name, [v], lo[i], hi[i])
        out.append(v)
    return out


def check_actuator_range(name: str, values, lo: float, hi: float) -> None:
    """InputError naming ``actuators.<name>`` unless every value is finite and inside the
    actuator's physical range [lo, hi] (model units) within 1 % of its span."""
    v = np.asarray(values, float)
    slack = 0.01 * (hi - lo)
    bad = ~np.isfinite(v) | (v < lo - slack) | (v > hi + slack)
    if bad.any():
        raise InputError(
            f"actuators.{name}", f"{v[bad][0]:.6g} is outside its range [{lo:.4g}, {hi:.4g}]"
        )
