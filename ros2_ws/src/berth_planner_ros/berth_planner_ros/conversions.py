"""ROS messages <-> planner data. Frame conventions are applied only through
``berth_planner_py.frames`` (MMG earth/ship frame inside, ENU/FLU on ROS)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path

from berth_planner_py import frames

# lab order of the planner's state vector
IX, IU, IY, IV, IPSI, IR = range(6)

POSE_VARIANCE = (1e-4, 1e-4, 1e-6, 1e-6, 1e-6, 1e-4)  # x y z roll pitch yaw
TWIST_VARIANCE = (1e-4, 1e-4, 1e-6, 1e-6, 1e-6, 1e-4)


def stamp_to_sec(stamp: Time) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def sec_to_stamp(t: float) -> Time:
    sec = math.floor(t)
    nanosec = min(round((t - sec) * 1e9), 999_999_999)
    return Time(sec=int(sec), nanosec=int(nanosec))


def _diag6(values: Sequence[float]) -> list[float]:
    cov = [0.0] * 36
    for i, v in enumerate(values):
        cov[7 * i] = float(v)
    return cov


def odom_to_state(msg: Odometry) -> tuple[float, ...]:
    """Odometry (pose ENU, twist FLU) -> MMG state (x0, u, y0, v, psi, r), lab order."""
    p = msg.pose.pose.position
    q = msg.pose.pose.orientation
    yaw = frames.quaternion_to_yaw(q.x, q.y, q.z, q.w)
    x0, y0, psi = frames.enu_pose_to_mmg(p.x, p.y, yaw)
    tw = msg.twist.twist
    u, v, r = frames.flu_twist_to_mmg(tw.linear.x, tw.linear.y, tw.angular.z)
    return (float(x0), float(u), float(y0), float(v), float(psi), float(r))


def state_to_odom(state: Sequence[float], stamp: float, frame_id: str,
                  child_frame_id: str) -> Odometry:
    """MMG state (lab order) -> Odometry with pose in ENU and twist in FLU."""
    x, y, yaw = frames.mmg_pose_to_enu(state[IX], state[IY], state[IPSI])
    qx, qy, qz, qw = frames.yaw_to_quaternion(yaw)
    vx, vy, wz = frames.mmg_twist_to_flu(state[IU], state[IV], state[IR])
    msg = Odometry()
    msg.header.stamp = sec_to_stamp(stamp)
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    pose = msg.pose.pose
    pose.position.x, pose.position.y = float(x), float(y)
    pose.orientation.x, pose.orientation.y = float(qx), float(qy)
    pose.orientation.z, pose.orientation.w = float(qz), float(qw)
    msg.pose.covariance = _diag6(POSE_VARIANCE)
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = float(vx), float(vy)
    msg.twist.twist.angular.z = float(wz)
    msg.twist.covariance = _diag6(TWIST_VARIANCE)
    return msg


def wind_msg_to_mmg(msg: Vector3Stamped) -> tuple[float, float]:
    """True-wind velocity in ENU -> (speed [m/s], direction FROM, cw from x0 [rad])."""
    speed, direction = frames.wind_enu_vector_to_mmg(msg.vector.x, msg.vector.y)
    return float(speed), float(direction)


def mmg_wind_to_msg(speed: float, direction: float, stamp: float,
                    frame_id: str) -> Vector3Stamped:
    """(speed, direction) in the paper's convention -> true-wind velocity in ENU."""
    vx, vy = frames.wind_mmg_to_enu_vector(speed, direction)
    msg = Vector3Stamped()
    msg.header.stamp = sec_to_stamp(stamp)
    msg.header.frame_id = frame_id
    msg.vector.x, msg.vector.y = float(vx), float(vy)
    return msg


def plan_to_path(plan: dict, frame_id: str) -> Path:
    """A Plan dict (MMG earth frame) -> nav_msgs/Path in ENU, one pose per knot, stamped
    with the knot's absolute time."""
    s = plan["states"]
    xs, ys, yaws = frames.mmg_pose_to_enu(s["x"], s["y"], s["psi"])
    qx, qy, qz, qw = frames.yaw_to_quaternion(yaws)
    stamp0 = float(plan["stamp"])
    path = Path()
    path.header.stamp = sec_to_stamp(stamp0)
    path.header.frame_id = frame_id
    for k, tk in enumerate(plan["t"]):
        ps = PoseStamped()
        ps.header.stamp = sec_to_stamp(stamp0 + float(tk))
        ps.header.frame_id = frame_id
        ps.pose.position.x, ps.pose.position.y = float(xs[k]), float(ys[k])
        ps.pose.orientation.x, ps.pose.orientation.y = float(qx[k]), float(qy[k])
        ps.pose.orientation.z, ps.pose.orientation.w = float(qz[k]), float(qw[k])
        path.poses.append(ps)
    return path

