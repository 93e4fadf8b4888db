import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mplog.geometry import (
    quaternion_to_yaw,
    se2_compose,
    se2_inverse,
    se2_relative,
    se2_to_se3,
    se3_from_xyz_rpy,
    se3_interpolate,
    se3_to_se2,
    se3_to_translation_quaternion,
    wrap_angle,
    yaw_to_quaternion,
)

coord = st.floats(-50, 50)
angle = st.floats(-10, 10)


def test_wrap_angle_range():
    a = np.linspace(-20, 20, 1001)
    w = wrap_angle(a)
    assert np.all((w >= -np.pi) & (w < np.pi))
    assert np.allclose(np.cos(w), np.cos(a)) and np.allclose(np.sin(w), np.sin(a))


@given(coord, coord, angle, coord, coord, angle)
def test_compose_inverse_roundtrip(x1, y1, t1, x2, y2, t2):
    a, b = np.array([x1, y1, t1]), np.array([x2, y2, t2])
    c = se2_compose(a, b)
    back = se2_relative(a, c)
    assert np.allclose(back[:2], b[:2], atol=1e-9)
    assert abs(wrap_angle(back[2] - b[2])) < 1e-9
    ident = se2_compose(a, se2_inverse(a))
    assert np.allclose(ident[:2], 0, atol=1e-9) and abs(wrap_angle(ident[2])) < 1e-9


def test_compose_matches_matrices():
    a, b = np.array([1.0, 2.0, 0.7]), np.array([-0.5, 0.3, -1.9])
    m = se2_to_se3(a) @ se2_to_se3(b)
    assert np.allclose(se3_to_se2(m), se2_compose(a, b))


def test_quaternion_yaw_roundtrip_and_se3():
    yaw = np.linspace(-3, 3, 13)
    assert np.allclose(quaternion_to_yaw(yaw_to_quaternion(yaw)), yaw)
    t = se3_from_xyz_rpy([1, 2, 3], [0.0, 0.0, 0.5])
    xyz, q = se3_to_translation_quaternion(t)
    assert np.allclose(xyz, [1, 2, 3]) and np.isclose(quaternion_to_yaw(q), 0.5)


def test_se3_to_se2_ignores_tilt():
    t = se3_from_xyz_rpy([1, 2, 0.3], [0.05, -0.04, 1.2])
    pose = se3_to_se2(t)
    assert np.allclose(pose[:2], [1, 2]) and abs(pose[2] - 1.2) < 0.01


def test_se3_interpolate_slerps_rotation_and_lerps_translation():
    t = np.array([0.0, 1.0, 3.0])
    xyz = [[0, 0, 0], [1, 2, 0], [1, 2, 4]]
    rpy = [[0, 0, 0], [0, 0, 1.0], [0.4, 0, 1.0]]
    poses = np.stack([se3_from_xyz_rpy(p, r) for p, r in zip(xyz, rpy, strict=True)])
    out = se3_interpolate(t, poses, [0.25, 1.0, 2.0, -1.0, 9.0])
    assert np.allclose(out[0, :3, 3], [0.25, 0.5, 0.0])
    assert np.allclose(se3_to_se2(out[0]), [0.25, 0.5, 0.25])
    assert np.allclose(out[1], poses[1]) and np.allclose(out[3], poses[0]) and np.allclose(out[4], poses[2])
    assert np.allclose(out[2, :3, 3], [1, 2, 2])
    roll = np.arctan2(out[2, 2, 1], out[2, 2, 2])
    assert roll == pytest.approx(0.2)
    assert np.allclose(out[:, :3, :3] @ np.swapaxes(out[:, :3, :3], 1, 2), np.eye(3))


def test_se3_interpolate_matches_scipy_slerp_on_random_rotations():
    from scipy.spatial.transform import Rotation, Slerp

    rng = np.random.default_rng(0)
    times = np.cumsum(rng.uniform(0.01, 0.1, 12))
    rotations = Rotation.random(12, random_state=1)
    transforms = np.zeros((12, 4, 4))
    transforms[:, :3, :3] = rotations.as_matrix()
    transforms[:, :3, 3] = rng.normal(size=(12, 3))
    transforms[:, 3, 3] = 1.0
    query = rng.uniform(times[0], times[-1], 200)
    out = se3_interpolate(times, transforms, query)
    assert np.allclose(out[:, :3, :3], Slerp(times, rotations)(query).as_matrix(), atol=1e-9)
    assert se3_interpolate(times, transforms, 0.5 * (times[3] + times[4])).shape == (4, 4)
