"""SE(2) and SE(3) helpers.

Poses in the plane are arrays ``(..., 3)`` of x, y, yaw; rigid transforms in space are 4 x 4
homogeneous matrices. Every function broadcasts over leading dimensions, so one call handles a
whole trajectory.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def _rotation() -> Any:
    """scipy's ``Rotation``, imported on first use: scipy.spatial takes about 0.6 s to import, which every
    command (and ``mplog --help``) would pay for otherwise."""
    from scipy.spatial.transform import Rotation

    return Rotation


def wrap_angle(angle: ArrayLike) -> FloatArray:
    """Angles wrapped to [-pi, pi)."""
    a = np.asarray(angle, dtype=float)
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def se2_compose(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """The pose ``a * b``: ``b`` expressed in the frame of ``a``, brought to the frame ``a`` lives in."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = a[..., 0] + c * b[..., 0] - s * b[..., 1]
    y = a[..., 1] + s * b[..., 0] + c * b[..., 1]
    return np.stack([x, y, wrap_angle(a[..., 2] + b[..., 2])], axis=-1)


def se2_inverse(a: ArrayLike) -> FloatArray:
    """The pose ``a^-1``."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = -c * a[..., 0] - s * a[..., 1]
    y = s * a[..., 0] - c * a[..., 1]
    return np.stack([x, y, wrap_angle(-a[..., 2])], axis=-1)


def se2_relative(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """The pose of ``b`` in the frame of ``a``: ``a^-1 * b``."""
    return se2_compose(se2_inverse(a), b)


def se2_transform_points(pose: ArrayLike, points: ArrayLike) -> FloatArray:
    """2D points ``(..., 2)`` given in the frame of ``pose``, in the frame ``pose`` lives in."""
    pose = np.asarray(pose, dtype=float)
    p = np.asarray(points, dtype=float)
    c, s = np.cos(pose[..., 2:3]), np.sin(pose[..., 2:3])
    x = pose[..., 0:1] + c * p[..., 0] - s * p[..., 1]
    y = pose[..., 1:2] + s * p[..., 0] + c * p[..., 1]
    return np.stack([x, y], axis=-1)


def yaw_to_quaternion(yaw: ArrayLike) -> FloatArray:
    """Quaternions ``(..., 4)`` as x, y, z, w for rotations about z."""
    half = 0.5 * np.asarray(yaw, dtype=float)
    zeros = np.zeros_like(half)
    return np.stack([zeros, zeros, np.sin(half), np.cos(half)], axis=-1)


def quaternion_to_yaw(q: ArrayLike) -> FloatArray:
    """The yaw (rotation about z, REP-103) of quaternions ``(..., 4)`` given as x, y, z, w."""
    q = np.asarray(q, dtype=float)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def se3_from_xyz_rpy(xyz: ArrayLike, rpy: ArrayLike) -> FloatArray:
    """A 4 x 4 transform from a translation and fixed-axis roll, pitch, yaw (URDF convention)."""
    t = np.eye(4)
    t[:3, :3] = _rotation().from_euler("xyz", np.asarray(rpy, dtype=float)).as_matrix()
    t[:3, 3] = np.asarray(xyz, dtype=float)
    return t


def se3_from_translation_quaternion(xyz: ArrayLike, q_xyzw: ArrayLike) -> FloatArray:
    """A 4 x 4 transform from a translation and a quaternion given as x, y, z, w."""
    t = np.eye(4)
    t[:3, :3] = _rotation().from_quat(np.asarray(q_xyzw, dtype=float)).as_matrix()
    t[:3, 3] = np.asarray(xyz, dtype=float)
    return t


def se3_to_translation_quaternion(t: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Translations ``(..., 3)`` and quaternions ``(..., 4)`` (x, y, z, w) of transforms ``(..., 4, 4)``."""
    t = np.asarray(t, dtype=float)
    quat = _rotation().from_matrix(t[..., :3, :3].reshape(-1, 3, 3)).as_quat()
    return t[..., :3, 3], quat.reshape((*t.shape[:-2], 4))


def se3_to_se2(t: ArrayLike) -> FloatArray:
    """Planar poses ``(..., 3)`` of transforms ``(..., 4, 4)``: x, y and the heading of the x axis.

    The heading is taken from the projection of the body x axis on the ground plane, which stays
    right when tilt estimates drift (as lidar odometry's do indoors).
    """
    t = np.asarray(t, dtype=float)
    yaw = np.arctan2(t[..., 1, 0], t[..., 0, 0])
    return np.stack([t[..., 0, 3], t[..., 1, 3], yaw], axis=-1)


def se2_to_se3(pose: ArrayLike, z: float = 0.0) -> FloatArray:
    """Transforms ``(..., 4, 4)`` of planar poses ``(..., 3)`` at height ``z``."""
    pose = np.asarray(pose, dtype=float)
    out = np.zeros((*pose.shape[:-1], 4, 4))
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = c, -s, s, c
    out[..., 2, 2] = out[..., 3, 3] = 1.0
    out[..., 0, 3], out[..., 1, 3], out[..., 2, 3] = pose[..., 0], pose[..., 1], z
    return out


def se3_interpolate(times: ArrayLike, transforms: ArrayLike, t: ArrayLike) -> FloatArray:
    """Transforms ``(..., 4, 4)`` at times ``t``: translation linear, rotation slerped, clamped to the span.

    ``times`` (N,) must not decrease; ``transforms`` is (N, 4, 4), one per time. Only the segments the
    queries fall in are touched, so sampling a long record costs no more than sampling a short one.
    """
    times = np.asarray(times, dtype=float)
    transforms = np.asarray(transforms, dtype=float)
    t = np.asarray(t, dtype=float)
    flat = t.reshape(-1)
    if times.shape[0] == 1:
        return np.broadcast_to(transforms[0], (*t.shape, 4, 4)).copy()
    i = np.clip(np.searchsorted(times, flat, side="right") - 1, 0, times.shape[0] - 2)
    span = times[i + 1] - times[i]
    alpha = np.clip((flat - times[i]) / np.where(span > 0, span, 1.0), 0.0, 1.0)
    segments, which = np.unique(i, return_inverse=True)
    r0 = transforms[segments, :3, :3]
    turn = _rotation().from_matrix(np.swapaxes(r0, 1, 2) @ transforms[segments + 1, :3, :3]).as_rotvec()
    out = np.zeros((flat.shape[0], 4, 4))
    out[:, :3, :3] = r0[which] @ _rotvec_to_matrix(turn[which] * alpha[:, None])
    out[:, :3, 3] = transforms[i, :3, 3] + alpha[:, None] * (transforms[i + 1, :3, 3] - transforms[i, :3, 3])
    out[:, 3, 3] = 1.0
    return out.reshape((*t.shape, 4, 4))


def _rotvec_to_matrix(v: FloatArray) -> FloatArray:
    """Rotation matrices (M, 3, 3) of rotation vectors (M, 3) by Rodrigues' formula (cheaper than scipy's
    for many small rotations)."""
    theta = np.linalg.norm(v, axis=1)
    k = v / np.where(theta > 1e-12, theta, 1.0)[:, None]
    c, s = np.cos(theta)[:, None, None], np.sin(theta)[:, None, None]
    skew = np.zeros((v.shape[0], 3, 3))
    skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    skew[:, 1, 0], skew[:, 2, 0], skew[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    return c * np.eye(3) + s * skew + (1.0 - c) * (k[:, :, None] * k[:, None, :])
