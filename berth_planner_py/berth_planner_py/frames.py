"""Frame conventions: the ONLY module that knows both the MMG and the ROS conventions.

MMG (inside the planner; docs/ship_model.md, "State and frames"):
  earth frame O0-x0y0: x0 forward ("north"), y0 starboard ("east", 90 deg clockwise
  from x0), heading psi clockwise from x0 [rad]; ship frame: u forward, v_m starboard
  [m/s], r clockwise (bow to starboard) [rad/s].
ROS (REP-103/105, at every ROS interface; docs/ros_interface.md, "Frames"): ``map``/``odom``
ENU, ``base_link`` FLU.

  x_enu = y0,  y_enu = x0,  yaw_enu = pi/2 - psi
  u_flu = u,   v_flu = -v_m, r_flu = -r

The relation of the pond's x0 axis to true north is not published; x0 is treated as
"north" (docs/ship_model.md, "State and frames").

Wind: ROS carries the true wind *velocity* (where the air moves TO) in ENU [m/s]. Inside,
(U_T [m/s], gamma_T [rad]) with gamma_T the direction the wind blows FROM, clockwise from
x0, so gamma_T = psi is a head wind (docs/ship_model.md, "State and frames").

Current: ROS carries the water's velocity over ground (where it sets TO) in ENU [m/s];
inside, its MMG earth components (c_x, c_y) [m/s], also where it sets to.

All functions accept floats or numpy arrays (broadcasting); floats in give floats out.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

__all__ = [
    "current_enu_to_mmg",
    "current_mmg_to_enu",
    "enu_point_to_mmg",
    "enu_pose_to_mmg",
    "flu_twist_to_mmg",
    "mmg_point_to_enu",
    "mmg_pose_to_enu",
    "mmg_twist_to_flu",
    "quaternion_to_yaw",
    "wind_enu_vector_to_mmg",
    "wind_mmg_to_enu_vector",
    "wrap_angle",
    "yaw_to_quaternion",
]

ArrayLike = float | npt.ArrayLike
TWO_PI = 2.0 * math.pi


def _out(x: np.ndarray) -> float | np.ndarray:
    """Return a Python float for 0-d results, else the array."""
    return float(x) if np.ndim(x) == 0 else x


def wrap_angle(a: ArrayLike) -> float | np.ndarray:
    """Wrap an angle [rad] to (-pi, pi]."""
    a = np.asarray(a, dtype=float)
    w = a - TWO_PI * np.ceil((a - math.pi) / TWO_PI)
    # guard against rounding onto the open end or just past the closed one
    w = np.where(w <= -math.pi, w + TWO_PI, w)
    w = np.where(w > math.pi, w - TWO_PI, w)
    return _out(w)


def _wrap_2pi(a: np.ndarray) -> np.ndarray:
    """Wrap to [0, 2pi)."""
    w = np.mod(a, TWO_PI)
    return np.where(w >= TWO_PI, 0.0, w)


# --- positions and poses ------------------------------------------------------------


def mmg_point_to_enu(x0: ArrayLike, y0: ArrayLike) -> tuple[float | np.ndarray, ...]:
    """MMG earth point (x0, y0) [m] -> ENU point (x, y) [m]."""
    return _out(np.asarray(y0, dtype=float)), _out(np.asarray(x0, dtype=float))


def enu_point_to_mmg(x: ArrayLike, y: ArrayLike) -> tuple[float | np.ndarray, ...]:
    """ENU point (x, y) [m] -> MMG earth point (x0, y0) [m]."""
    return _out(np.asarray(y, dtype=float)), _out(np.asarray(x, dtype=float))


def current_enu_to_mmg(vx: ArrayLike, vy: ArrayLike) -> tuple[float | np.ndarray, ...]:
    """Current velocity over ground in ENU (vx, vy) [m/s] -> MMG earth (c_x, c_y) [m/s]."""
    return enu_point_to_mmg(vx, vy)


def current_mmg_to_enu(cx: ArrayLike, cy: ArrayLike) -> tuple[float | np.ndarray, ...]:
    """Current velocity over ground in the MMG earth frame (c_x, c_y) [m/s] -> ENU (vx, vy)."""
    return mmg_point_to_enu(cx, cy)


def mmg_pose_to_enu(x0: ArrayLike, y0: ArrayLike, psi: ArrayLike) -> tuple[float | np.ndarray, ...]:
    """MMG pose (x0, y0 [m], psi [rad, cw from x0]) -> ENU (x, y [m], yaw [rad, ccw from x])."""
    x, y = mmg_point_to_enu(x0, y0)
    return x, y, wrap_angle(math.pi / 2 - np.asarray(psi, dtype=float))


def enu_pose_to_mmg(x: ArrayLike, y: ArrayLike, yaw: ArrayLike) -> tuple[float | np.ndarray, ...]:
    """ENU pose (x, y [m], yaw [rad]) -> MMG pose (x0, y0 [m], psi [rad] in (-pi, pi])."""
    x0, y0 = enu_point_to_mmg(x, y)
    return x0, y0, wrap_angle(math.pi / 2 - np.asarray(yaw, dtype=float))


# --- body velocities ----------------------------------------------------------------


def mmg_twist_to_flu(u: ArrayLike, v_m: ArrayLike, r: ArrayLike) -> tuple[float | np.ndarray, ...]:
    """MMG body velocity (u, v_m [m/s], r [rad/s] cw) -> FLU twist (vx, vy [m/s], wz [rad/s])."""
    return (
        _out(np.asarray(u, dtype=float)),
        _out(-np.asarray(v_m, dtype=float)),
        _out(-np.asarray(r, dtype=float)),
    )


def flu_twist_to_mmg(vx: ArrayLike, vy: ArrayLike, wz: ArrayLike) -> tuple[float | np.ndarray, ...]:
    """FLU twist (vx, vy [m/s], wz [rad/s] ccw) -> MMG body velocity (u, v_m, r)."""
    # the map is an involution
    return mmg_twist_to_flu(vx, vy, wz)


# --- quaternions (yaw only; ROS order x, y, z, w) ----------------------------------------


def mmg_earth_velocity_to_ship(
    dx0: ArrayLike, dy0: ArrayLike, psi: ArrayLike
) -> tuple[float | np.ndarray, ...]:
    """Velocity in the MMG earth frame (dx0/dt, dy0/dt) [m/s] at heading psi [rad] -> the
    ship-frame surge and sway (u forward, v to starboard) [m/s]."""
    dx0, dy0, psi = (np.asarray(a, dtype=float) for a in (dx0, dy0, psi))
    c, s = np.cos(psi), np.sin(psi)
    return _out(c * dx0 + s * dy0), _out(-s * dx0 + c * dy0)


def yaw_to_quaternion(yaw: ArrayLike) -> tuple[float | np.ndarray, ...]:
    """ENU yaw [rad] -> unit quaternion (qx, qy, qz, qw) for a rotation about +z."""
    h = 0.5 * np.asarray(yaw, dtype=float)
    zero = np.zeros_like(h)
    return _out(zero), _out(zero.copy()), _out(np.sin(h)), _out(np.cos(h))


def quaternion_to_yaw(
    qx: ArrayLike, qy: ArrayLike, qz: ArrayLike, qw: ArrayLike
) -> float | np.ndarray:
    """Quaternion (x, y, z, w; need not be unit) -> yaw [rad] in (-pi, pi] (ZYX convention)."""
    qx, qy, qz, qw = (np.asarray(q, dtype=float) for q in (qx, qy, qz, qw))
    # scale-invariant form of atan2(2(wz + xy), 1 - 2(y^2 + z^2))
    yaw = np.arctan2(2.0 * (qw * qz + qx * qy), qw**2 + qx**2 - qy**2 - qz**2)
    return wrap_angle(yaw)


def quaternion_to_roll_pitch(qx: float, qy: float, qz: float, qw: float) -> tuple[float, float]:
    """Unit quaternion (x, y, z, w) -> roll and pitch [rad] (ZYX convention, ENU/FLU)."""
    roll = math.atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (qw * qy - qz * qx))))
    return roll, pitch


# --- wind ---------------------------------------------------------------------------


def wind_enu_vector_to_mmg(vx: ArrayLike, vy: ArrayLike) -> tuple[float | np.ndarray, ...]:
    """True-wind velocity in ENU (vx, vy) [m/s], air moving TO -> (U_T [m/s], gamma_T [rad]).

    gamma_T in [0, 2pi) is the direction the wind blows FROM, clockwise from x0.
    A zero vector gives (0, 0).
    """
    vx = np.asarray(vx, dtype=float)
    vy = np.asarray(vy, dtype=float)
    speed = np.hypot(vx, vy)
    # air velocity in MMG: (dx0, dy0) = (vy, vx) = -U (cos gamma, sin gamma)
    direction = np.where(speed > 0.0, _wrap_2pi(np.arctan2(-vx, -vy)), 0.0)
    return _out(speed), _out(direction)


def wind_mmg_to_enu_vector(
    speed: ArrayLike, direction: ArrayLike
) -> tuple[float | np.ndarray, ...]:
    """(U_T [m/s], gamma_T [rad] FROM, cw from x0) -> ENU true-wind velocity (vx, vy) [m/s]."""
    speed = np.asarray(speed, dtype=float)
    direction = np.asarray(direction, dtype=float)
    # the air moves toward gamma_T + pi: MMG components -U (cos, sin); ENU swaps the axes
    vx = -speed * np.sin(direction)
    vy = -speed * np.cos(direction)
    return _out(vx + 0.0), _out(vy + 0.0)  # + 0.0 turns -0.0 into 0.0
