"""From sensor poses to the robot's trajectory.

The map frame is base_link at the first scan. With ``S_k`` the sensor pose KISS-ICP reports (in the
sensor's frame at the first scan) and ``B`` the base_link -> sensor extrinsic, the base pose is
``B S_k B^-1`` and the sensor pose in the map frame ``B S_k``. The planar trajectory planning uses is
the base pose's x, y and heading: lidar odometry drifts in tilt and height indoors, and the plane is
where the robot drives.
"""

from __future__ import annotations

import numpy as np

from mplog.geometry import FloatArray, se3_to_se2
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
