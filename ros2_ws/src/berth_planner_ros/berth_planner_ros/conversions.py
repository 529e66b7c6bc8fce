"""ROS messages <-> planner data. Frame conventions are applied only through
``berth_planner_py.frames`` (MMG earth/ship frame inside, ENU/FLU on ROS)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState

from berth_planner_py import frames, sensing
from berth_planner_py.errors import InputError
from berth_planner_py.problem.request import MAX_CURRENT_SPEED, MAX_WIND_SPEED
from berth_planner_py.trajectory import Trajectory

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


def odom_to_state(msg: Odometry, frame_id: str | None = None) -> tuple[float, ...]:
    """Odometry (pose ENU, twist FLU) -> MMG state (x0, u, y0, v, psi, r), lab order.
    InputError (``sensing``) for an orientation that is not a ship's, or, when
    ``frame_id`` is given, a pose in another frame."""
    if frame_id is not None:
        sensing.check_frame(msg.header.frame_id, frame_id)
    p = msg.pose.pose.position
    q = msg.pose.pose.orientation
    yaw = sensing.planar_yaw(q.x, q.y, q.z, q.w)
    x0, y0, psi = frames.enu_pose_to_mmg(p.x, p.y, yaw)
    tw = msg.twist.twist
    u, v, r = frames.flu_twist_to_mmg(tw.linear.x, tw.linear.y, tw.angular.z)
    return (float(x0), float(u), float(y0), float(v), float(psi), float(r))


def odom_noise(msg: Odometry) -> tuple[float, ...]:
    """The 1-sigma noise of an Odometry message's state in lab order (position [m],
    speed [m/s], position, speed, heading [rad], yaw rate [rad/s]) from its covariance
    diagonals (the larger of x and y for position and speed). InputError for a negative
    or non-finite variance."""
    pose, twist = msg.pose.covariance, msg.twist.covariance
    values = {"pose.covariance": (pose[0], pose[7], pose[35])}
    values["twist.covariance"] = (twist[0], twist[7], twist[35])
    for field, var in values.items():
        if not all(math.isfinite(v) and v >= 0.0 for v in var):
            raise InputError(field, f"expected variances >= 0 on the diagonal, got {var}")
    sp = math.sqrt(max(pose[0], pose[7]))
    sv = math.sqrt(max(twist[0], twist[7]))
    return (sp, sv, sp, sv, math.sqrt(pose[35]), math.sqrt(twist[35]))


def state_to_odom(
    state: Sequence[float],
    stamp: float,
    frame_id: str,
    child_frame_id: str,
    noise: Sequence[float] | None = None,
) -> Odometry:
    """MMG state (lab order) -> Odometry with pose in ENU and twist in FLU. ``noise``
    (1-sigma of position, heading, speed, yaw rate) raises the covariance diagonal."""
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
    pose_var, twist_var = list(POSE_VARIANCE), list(TWIST_VARIANCE)
    if noise is not None:
        sp, sh, sv, sr = (float(v) ** 2 for v in noise)
        pose_var = [max(a, b) for a, b in zip(pose_var, (sp, sp, 0, 0, 0, sh), strict=True)]
        twist_var = [max(a, b) for a, b in zip(twist_var, (sv, sv, 0, 0, 0, sr), strict=True)]
    msg.pose.covariance = _diag6(pose_var)
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = float(vx), float(vy)
    msg.twist.twist.angular.z = float(wz)
    msg.twist.covariance = _diag6(twist_var)
    return msg


def _planar_velocity(msg: Vector3Stamped, frame_id: str, limit: float) -> tuple[float, float]:
    """(vx, vy) [m/s, ENU] of a velocity message in frame ``frame_id``; InputError for
    another frame, a non-finite component, or a horizontal speed above ``limit``."""
    sensing.check_frame(msg.header.frame_id, frame_id)
    v = msg.vector
    if not all(math.isfinite(c) for c in (v.x, v.y, v.z)):
        raise InputError("vector", f"not finite: ({v.x}, {v.y}, {v.z})")
    speed = math.hypot(v.x, v.y)
    if speed > limit:
        raise InputError("vector", f"{speed:.2f} m/s, above {limit:g} m/s (the model's validity)")
    return float(v.x), float(v.y)


def _velocity_msg(vx: float, vy: float, stamp: float, frame_id: str) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.header.stamp = sec_to_stamp(stamp)
    msg.header.frame_id = frame_id
    msg.vector.x, msg.vector.y = float(vx), float(vy)
    return msg


def wind_msg_to_mmg(msg: Vector3Stamped, frame_id: str) -> tuple[float, float]:
    """True-wind velocity in ENU, in frame ``frame_id`` -> (speed [m/s], direction FROM,
    cw from x0 [rad]). InputError for a vector in another frame, a non-finite one, or
    one above MAX_WIND_SPEED."""
    speed, direction = frames.wind_enu_vector_to_mmg(
        *_planar_velocity(msg, frame_id, MAX_WIND_SPEED)
    )
    return float(speed), float(direction)


def mmg_wind_to_msg(speed: float, direction: float, stamp: float, frame_id: str) -> Vector3Stamped:
    """(speed, direction) in the paper's convention -> true-wind velocity in ENU."""
    return _velocity_msg(*frames.wind_mmg_to_enu_vector(speed, direction), stamp, frame_id)


def current_msg_to_mmg(msg: Vector3Stamped, frame_id: str) -> tuple[float, float]:
    """Current velocity over ground in ENU, in frame ``frame_id`` -> (c_x, c_y) [m/s] in
    the MMG earth frame. InputError for a vector in another frame, a non-finite one, or
    one faster than MAX_CURRENT_SPEED."""
    cx, cy = frames.current_enu_to_mmg(*_planar_velocity(msg, frame_id, MAX_CURRENT_SPEED))
    return float(cx), float(cy)


def mmg_current_to_msg(cx: float, cy: float, stamp: float, frame_id: str) -> Vector3Stamped:
    """(c_x, c_y) [m/s, MMG earth] -> the current's velocity over ground in ENU."""
    return _velocity_msg(*frames.current_mmg_to_enu(cx, cy), stamp, frame_id)


def plan_to_path(plan: Trajectory, frame_id: str) -> Path:
    """A trajectory (MMG earth frame) -> nav_msgs/Path in ENU, one pose per knot, stamped
    with the knot's absolute time."""
    xs, ys, yaws = frames.mmg_pose_to_enu(plan.state("x"), plan.state("y"), plan.state("psi"))
    qx, qy, qz, qw = frames.yaw_to_quaternion(yaws)
    path = Path()
    path.header.stamp = sec_to_stamp(plan.stamp)
    path.header.frame_id = frame_id
    for k, tk in enumerate(plan.knot_times()):
        ps = PoseStamped()
        ps.header.stamp = sec_to_stamp(float(tk))
        ps.header.frame_id = frame_id
        ps.pose.position.x, ps.pose.position.y = float(xs[k]), float(ys[k])
        ps.pose.orientation.x, ps.pose.orientation.y = float(qx[k]), float(qy[k])
        ps.pose.orientation.z, ps.pose.orientation.w = float(qz[k]), float(qw[k])
        path.poses.append(ps)
    return path


def pose_msg_to_goal(msg: PoseStamped, frame_id: str | None = None) -> tuple[float, float, float]:
    """berth_goal (PoseStamped, ENU) -> docking pose (x0, y0, psi) in the MMG earth frame;
    InputError as ``odom_to_state``."""
    if frame_id is not None:
        sensing.check_frame(msg.header.frame_id, frame_id)
    p, q = msg.pose.position, msg.pose.orientation
    yaw = sensing.planar_yaw(q.x, q.y, q.z, q.w)
    x0, y0, psi = frames.enu_pose_to_mmg(p.x, p.y, yaw)
    return float(x0), float(y0), float(psi)


def _line_marker(ns: str, mid: int, points_mmg, frame_id: str, rgba, width: float = 0.1):
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker

    m = Marker()
    m.header.frame_id = frame_id
    m.ns, m.id, m.type, m.action = ns, mid, Marker.LINE_STRIP, Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x = width
    m.color.r, m.color.g, m.color.b, m.color.a = rgba
    for x0, y0 in points_mmg:
        x, y = frames.mmg_point_to_enu(x0, y0)
        m.points.append(Point(x=float(x), y=float(y), z=0.0))
    return m


def _pose_arrow(ns: str, k: int, pose, frame_id: str, rgba, length: float):
    """An ARROW marker at a pose (x0, y0, psi) of the MMG frame, in ENU."""
    from visualization_msgs.msg import Marker

    m = Marker()
    m.header.frame_id = frame_id
    m.ns, m.id, m.type, m.action = ns, k, Marker.ARROW, Marker.ADD
    x, y, yaw = frames.mmg_pose_to_enu(pose[0], pose[1], pose[2])
    qx, qy, qz, qw = frames.yaw_to_quaternion(yaw)
    m.pose.position.x, m.pose.position.y = float(x), float(y)
    m.pose.orientation.x, m.pose.orientation.y = float(qx), float(qy)
    m.pose.orientation.z, m.pose.orientation.w = float(qz), float(qw)
    m.scale.x, m.scale.y, m.scale.z = length, 0.3, 0.3
    m.color.r, m.color.g, m.color.b, m.color.a = rgba
    return m


def port_markers(water, goal, domain_polygon, frame_id: str, berths=()):
    """MarkerArray (ENU) of the port: water boundary, holes (piers, islands, obstacles:
    the interior rings), the docking pose (arrow), the ship domain at the docking pose and
    the port's ``berths`` (poses (x0, y0, psi), smaller arrows). Shapes are given in the
    MMG frame."""
    from visualization_msgs.msg import MarkerArray

    arr = MarkerArray()
    arr.markers.append(
        _line_marker("port", 0, list(water.exterior.coords), frame_id, (0.1, 0.3, 0.9, 1.0), 0.15)
    )
    for k, ring in enumerate(water.interiors):
        arr.markers.append(
            _line_marker("pier", k, list(ring.coords), frame_id, (0.4, 0.4, 0.4, 1.0), 0.15)
        )
    dom = [tuple(p) for p in domain_polygon] + [tuple(domain_polygon[0])]
    arr.markers.append(_line_marker("ship_domain", 0, dom, frame_id, (0.9, 0.2, 0.2, 1.0), 0.05))
    arr.markers.append(_pose_arrow("goal", 0, goal, frame_id, (0.0, 0.8, 0.0, 1.0), 2.0))
    for k, pose in enumerate(berths):
        arr.markers.append(_pose_arrow("berth", k, pose, frame_id, (0.5, 0.5, 0.1, 1.0), 1.0))
    return arr


def actuators_to_msg(names: Sequence[str], positions, stamp: float) -> JointState:
    """A ship's actuator positions (model units: rad for rudders and blades, rps for
    propellers and thrusters) as sensor_msgs/JointState on ``actuators``."""
    msg = JointState()
    msg.header.stamp = sec_to_stamp(stamp)
    msg.name = list(names)
    msg.position = [float(v) for v in positions]
    return msg


def msg_to_actuators(msg: JointState, wanted: Sequence[str], lo, hi) -> list[float]:
    """The positions of ``wanted`` from a JointState (``sensing.actuator_positions``)."""
    return sensing.actuator_positions(list(msg.name), list(msg.position), wanted, lo, hi)


def diagnostic(
    name: str, hardware_id: str, level: int, message: str, values: dict, stamp: Time
) -> DiagnosticArray:
    """One DiagnosticStatus (``level`` 0 OK, 1 WARN, 2 ERROR; ``values`` str -> str) in a
    DiagnosticArray stamped ``stamp``."""
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    d = DiagnosticStatus(level=bytes([level]), name=name, message=message)
    d.hardware_id = hardware_id
    d.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    arr.status = [d]
    return arr
