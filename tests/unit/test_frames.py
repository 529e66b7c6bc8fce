"""MMG earth/ship frames <-> ROS ENU/FLU, quaternions, wind (berth_planner_py.frames)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from berth_planner_py import frames as fr

finite = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False, allow_infinity=False)
angle = st.floats(min_value=-50.0, max_value=50.0, allow_nan=False, allow_infinity=False)


def ang_diff(a: float, b: float) -> float:
    return abs(fr.wrap_angle(a - b))


# --- wrap_angle ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("a", "expected"),
    [(0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi, math.pi),
     (2 * math.pi, 0.0), (-0.5, -0.5), (7.0, 7.0 - 2 * math.pi)],
)  # fmt: skip
def test_wrap_angle_values(a: float, expected: float) -> None:
    assert fr.wrap_angle(a) == pytest.approx(expected, abs=1e-12)


@given(angle)
def test_wrap_angle_range_and_equivalence(a: float) -> None:
    w = fr.wrap_angle(a)
    assert isinstance(w, float)
    assert -math.pi < w <= math.pi
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)


def test_wrap_angle_array() -> None:
    a = np.array([-math.pi, 0.0, 4.0, -4.0])
    w = fr.wrap_angle(a)
    assert isinstance(w, np.ndarray) and w.shape == (4,)
    assert np.all((w > -math.pi) & (w <= math.pi))


# --- poses ------------------------------------------------------------------------------


def test_pose_signs() -> None:
    # heading along +x0 ("north") is ENU yaw pi/2
    x, y, yaw = fr.mmg_pose_to_enu(10.0, 2.0, 0.0)
    assert (x, y) == (2.0, 10.0)
    assert yaw == pytest.approx(math.pi / 2)
    # heading along +y0 ("east", psi = pi/2) is ENU yaw 0
    assert fr.mmg_pose_to_enu(0.0, 0.0, math.pi / 2)[2] == pytest.approx(0.0, abs=1e-15)
    # heading pi (toward -x0, the berth heading) is ENU yaw -pi/2
    assert fr.mmg_pose_to_enu(0.0, 0.0, math.pi)[2] == pytest.approx(-math.pi / 2)


def test_point_swap() -> None:
    assert fr.mmg_point_to_enu(1.0, 2.0) == (2.0, 1.0)
    assert fr.enu_point_to_mmg(2.0, 1.0) == (1.0, 2.0)


@given(finite, finite, angle)
def test_pose_round_trip(x0: float, y0: float, psi: float) -> None:
    x, y, yaw = fr.mmg_pose_to_enu(x0, y0, psi)
    bx0, by0, bpsi = fr.enu_pose_to_mmg(x, y, yaw)
    assert (bx0, by0) == (x0, y0)
    assert ang_diff(bpsi, psi) < 1e-9
    assert -math.pi < bpsi <= math.pi


@given(finite, finite, angle)
def test_enu_pose_round_trip(x: float, y: float, yaw: float) -> None:
    back = fr.mmg_pose_to_enu(*fr.enu_pose_to_mmg(x, y, yaw))
    assert back[:2] == (x, y)
    assert ang_diff(back[2], yaw) < 1e-9


def test_pose_kinematics_consistent() -> None:
    """A ship moving at u along psi moves the same way in both frames."""
    psi, u, dt = 0.7, 1.0, 0.1
    x0, y0 = 3.0, -2.0
    x0n, y0n = x0 + u * math.cos(psi) * dt, y0 + u * math.sin(psi) * dt  # MMG kinematics
    x, y, yaw = fr.mmg_pose_to_enu(x0, y0, psi)
    xn, yn, _ = fr.mmg_pose_to_enu(x0n, y0n, psi)
    assert xn - x == pytest.approx(u * math.cos(yaw) * dt)
    assert yn - y == pytest.approx(u * math.sin(yaw) * dt)


# --- twists -----------------------------------------------------------------------------


def test_twist_signs() -> None:
    # turning to starboard (r > 0, clockwise) is a negative (clockwise) ROS yaw rate
    vx, vy, wz = fr.mmg_twist_to_flu(0.5, 0.1, 0.02)
    assert vx == 0.5
    assert vy == pytest.approx(-0.1)  # sway to starboard = to the right = -y in FLU
    assert wz < 0.0


def test_twist_matches_pose_derivative() -> None:
    """d(yaw_enu)/dt = -d(psi)/dt = -r = wz."""
    psi, r, dt = 0.3, 0.05, 1e-3
    y1 = fr.mmg_pose_to_enu(0.0, 0.0, psi)[2]
    y2 = fr.mmg_pose_to_enu(0.0, 0.0, psi + r * dt)[2]
    assert (y2 - y1) / dt == pytest.approx(fr.mmg_twist_to_flu(0.0, 0.0, r)[2], rel=1e-6)


@given(finite, finite, finite)
def test_twist_round_trip(u: float, v: float, r: float) -> None:
    assert fr.flu_twist_to_mmg(*fr.mmg_twist_to_flu(u, v, r)) == (u, v, r)


# --- quaternions ------------------------------------------------------------------------


@given(angle)
def test_quaternion_round_trip(yaw: float) -> None:
    q = fr.yaw_to_quaternion(yaw)
    assert q[0] == 0.0 and q[1] == 0.0
    assert math.hypot(*q) == pytest.approx(1.0)
    assert ang_diff(fr.quaternion_to_yaw(*q), yaw) < 1e-9


def test_quaternion_values() -> None:
    _, _, qz, qw = fr.yaw_to_quaternion(math.pi / 2)
    assert (qz, qw) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)))
    # a non-unit quaternion gives the same yaw
    assert fr.quaternion_to_yaw(0.0, 0.0, 2 * qz, 2 * qw) == pytest.approx(math.pi / 2)
    # identity
    assert fr.quaternion_to_yaw(0.0, 0.0, 0.0, 1.0) == 0.0


# --- wind -------------------------------------------------------------------------------


def test_wind_signs() -> None:
    U = 2.0
    # wind FROM +x0 (gamma_T = 0) blows toward -x0 = ENU -y
    assert fr.wind_mmg_to_enu_vector(U, 0.0) == pytest.approx((0.0, -U), abs=1e-12)
    # wind FROM +y0 ("east", gamma_T = pi/2) blows toward ENU -x
    assert fr.wind_mmg_to_enu_vector(U, math.pi / 2) == pytest.approx((-U, 0.0), abs=1e-12)
    # air moving toward ENU +x (east) comes FROM -y0, gamma_T = 3 pi / 2
    speed, direction = fr.wind_enu_vector_to_mmg(3.0, 0.0)
    assert speed == 3.0
    assert direction == pytest.approx(1.5 * math.pi)
    # gamma_T = psi is a head wind: the air moves against the heading
    psi = 0.4
    vx, vy = fr.wind_mmg_to_enu_vector(1.0, psi)
    yaw = fr.mmg_pose_to_enu(0.0, 0.0, psi)[2]
    assert vx * math.cos(yaw) + vy * math.sin(yaw) == pytest.approx(-1.0)


def test_wind_zero() -> None:
    assert fr.wind_enu_vector_to_mmg(0.0, 0.0) == (0.0, 0.0)
    assert fr.wind_mmg_to_enu_vector(0.0, 1.0) == (0.0, 0.0)


@given(st.floats(0.0, 50.0), st.floats(0.0, 2 * math.pi, exclude_max=True))
def test_wind_round_trip(speed: float, direction: float) -> None:
    s, d = fr.wind_enu_vector_to_mmg(*fr.wind_mmg_to_enu_vector(speed, direction))
    assert s == pytest.approx(speed, abs=1e-12)
    assert 0.0 <= d < 2 * math.pi
    if speed > 1e-9:
        assert ang_diff(d, direction) < 1e-9


@given(finite, finite)
def test_wind_vector_round_trip(vx: float, vy: float) -> None:
    back = fr.wind_mmg_to_enu_vector(*fr.wind_enu_vector_to_mmg(vx, vy))
    assert back == pytest.approx((vx, vy), abs=1e-9 * (1.0 + math.hypot(vx, vy)))


def test_current_signs_and_round_trip() -> None:
    # water setting toward +x0 ("north") moves toward ENU +y; toward +y0 ("east"), ENU +x
    assert fr.current_mmg_to_enu(0.5, 0.0) == (0.0, 0.5)
    assert fr.current_mmg_to_enu(0.0, 0.5) == (0.5, 0.0)
    assert fr.current_enu_to_mmg(*fr.current_mmg_to_enu(0.3, -0.2)) == (0.3, -0.2)


def test_wind_arrays() -> None:
    speed, direction = fr.wind_enu_vector_to_mmg(
        np.array([0.0, 1.0, -1e-20]), np.array([0.0, 0.0, -1.0])
    )
    assert speed.shape == (3,)
    assert direction[0] == 0.0
    assert np.all((direction >= 0.0) & (direction < 2 * math.pi))
