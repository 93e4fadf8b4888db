"""From sensor poses to the robot's trajectory.

The map frame is base_link at the first scan. With ``S_k`` the sensor pose KISS-ICP reports (in the
sensor's frame at the first scan) and ``B`` the base_link -> sensor extrinsic, the base pose is
``B S_k B^-1`` and the sensor pose in the map frame ``B S_k``. The planar trajectory planning uses is
the base pose's x, y and heading: lidar odometry drifts in tilt and height indoors, and the plane is
where the robot drives.
"""

from __future__ import annotations

import numpy as np

from mplog.geometry import FloatArray, se2_to_se3, se3_to_se2, wrap_angle
from mplog.timeseries import Trajectory


def sensor_to_base(sensor_poses: FloatArray, base_t_sensor: FloatArray) -> FloatArray:
    """Base poses (N, 4, 4) in the map frame from odometry sensor poses (N, 4, 4)."""
    return base_t_sensor @ np.asarray(sensor_poses, dtype=float) @ np.linalg.inv(base_t_sensor)


def sensor_in_map(sensor_poses: FloatArray, base_t_sensor: FloatArray) -> FloatArray:
    """Sensor poses (N, 4, 4) in the map frame from odometry sensor poses (N, 4, 4)."""
    return base_t_sensor @ np.asarray(sensor_poses, dtype=float)


def base_to_sensor(base_poses: FloatArray, base_t_sensor: FloatArray) -> FloatArray:
    """Sensor poses (N, 4, 4) in the map frame from base poses (N, 4, 4) (for a given localization)."""
    return np.asarray(base_poses, dtype=float) @ base_t_sensor


def planar(t: FloatArray, base_poses: FloatArray) -> Trajectory:
    """The SE(2) trajectory (x, y, heading) of base poses (N, 4, 4)."""
    return Trajectory(np.asarray(t, dtype=float), se3_to_se2(base_poses))


def smooth(trajectory: Trajectory, window: float) -> Trajectory:
    """The trajectory with each pose replaced by a local quadratic fit (in time) over ``window`` seconds.

    Lidar odometry's poses jitter from scan to scan (KISS-ICP at voxel 0.5 m: about 1.5 cm a scan in
    the simulated lab) while a robot's body moves smoothly on that scale; a quadratic follows constant
    acceleration exactly. x, y and the unwrapped yaw are fitted separately; neighbours farther than
    half the window in time (across a gap) are left out, and poses with fewer than four neighbours in
    reach are kept as they are.
    """
    n = len(trajectory)
    if window <= 0.0 or n < 4:
        return trajectory
    t = trajectory.t - trajectory.t[0]
    half = 0.5 * window
    k = max(int(np.ceil(half / max(float(np.median(np.diff(t))), 1e-6))), 1)
    values = np.c_[trajectory.poses[:, :2], np.unwrap(trajectory.poses[:, 2])]
    index = np.arange(n)[:, None] + np.arange(-k, k + 1)[None, :]
    inside = (index >= 0) & (index < n)
    index = np.clip(index, 0, n - 1)
    u = t[index] - t[:, None]
    weight = (inside & (np.abs(u) <= half + 1e-9)).astype(float)
    powers = u[..., None] ** np.arange(3)  # (n, 2k+1, 3): 1, u, u^2
    normal = np.einsum("nj,nja,njb->nab", weight, powers, powers)
    rhs = np.einsum("nj,nja,njc->nac", weight, powers, values[index])
    fitted = values.copy()
    ok = weight.sum(axis=1) >= 4
    fitted[ok] = np.linalg.solve(normal[ok], rhs[ok])[:, 0, :]
    return Trajectory(trajectory.t, np.c_[fitted[:, :2], wrap_angle(fitted[:, 2])])


def pitch_of(base_poses: FloatArray) -> FloatArray:
    """REP-103 pitch (N,) of base poses (N, 4, 4), radians: positive nose down."""
    return np.arcsin(np.clip(-np.asarray(base_poses, dtype=float)[:, 2, 0], -1.0, 1.0))


def with_attitude(trajectory: Trajectory, base_poses: FloatArray) -> FloatArray:
    """Poses (N, 4, 4) of the planar trajectory (x, y, heading, e.g. smoothed) lifted and tilted as the base
    poses (N, 4, 4) at the same times are: their height, and their tilt relative to their own heading."""
    base_poses = np.asarray(base_poses, dtype=float)
    out = se2_to_se3(trajectory.poses)
    heading = se2_to_se3(se3_to_se2(base_poses))[:, :3, :3]
    tilt = np.swapaxes(heading, 1, 2) @ base_poses[:, :3, :3]
    out[:, :3, :3] = out[:, :3, :3] @ tilt
    out[:, 2, 3] = base_poses[:, 2, 3]
    return out
