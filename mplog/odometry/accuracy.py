"""How far an estimated planar trajectory is from the truth: ATE after SE(2) alignment, and yaw error.

The estimate lives in its own map frame (base_link at its first pose), the truth in the world's, so
the estimate is first moved by the rigid planar transform (rotation and translation, no scale) that
best lays its positions on the truth's (least squares, Kabsch/Umeyama in 2D). Poses are paired by
time: the truth is interpolated at the estimate's times inside the truth's span. Where the truth
travels less than ``MIN_EXTENT`` (turning on the spot, standing still) positions cannot fix the
rotation, and the mean heading offset does instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mplog.errors import InputError
from mplog.geometry import FloatArray, wrap_angle
from mplog.timeseries import Trajectory

MIN_EXTENT = 0.5
"""Metres the truth must span for the alignment's rotation to come from positions."""


@dataclass(frozen=True)
class TrajectoryError:
    poses: int
    """Estimate poses paired with the truth."""
    duration: float
    ate_rmse: float
    """Metres, RMSE of the position error after alignment."""
    ate_max: float
    yaw_rmse: float
    """Radians, RMSE of the heading error after alignment."""
    alignment: tuple[float, float, float]
    """x, y, yaw of the transform applied to the estimate."""

    def to_dict(self) -> dict[str, float | int | list[float]]:
        return {
            "poses": self.poses,
            "duration": self.duration,
            "ate_rmse_m": self.ate_rmse,
            "ate_max_m": self.ate_max,
            "yaw_rmse_deg": float(np.degrees(self.yaw_rmse)),
            "alignment_xyyaw": list(self.alignment),
        }


def align_se2(source: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray, float]:
    """Rotation (2, 2), translation (2,) and angle minimising ``|R source + t - target|^2`` over points (N, 2)."""
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    cov = (target - mu_t).T @ (source - mu_s)
    angle = float(np.arctan2(cov[1, 0] - cov[0, 1], cov[0, 0] + cov[1, 1]))
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    return rot, mu_t - rot @ mu_s, angle


def trajectory_error(estimate: Trajectory, truth: Trajectory) -> TrajectoryError:
    """ATE and yaw error of ``estimate`` against ``truth`` after SE(2) alignment."""
    if len(truth) < 2:
        raise InputError("the ground truth holds fewer than two poses")
    inside = (estimate.t >= truth.t[0]) & (estimate.t <= truth.t[-1])
    if np.count_nonzero(inside) < 2:
        raise InputError(
            f"the trajectory ({estimate.t[0]:.3f} to {estimate.t[-1]:.3f} s) and the ground truth "
            f"({truth.t[0]:.3f} to {truth.t[-1]:.3f} s) share fewer than two poses in time"
        )
    t = estimate.t[inside]
    est = estimate.poses[inside]
    ref = truth.interpolate(t)
    if np.ptp(ref[:, :2], axis=0).max() >= MIN_EXTENT:
        rot, shift, angle = align_se2(est[:, :2], ref[:, :2])
    else:
        # Too little travel to fix a rotation from positions: the mean heading offset fixes it instead.
        d = wrap_angle(ref[:, 2] - est[:, 2])
        angle = float(np.arctan2(np.sin(d).mean(), np.cos(d).mean()))
        c, s = np.cos(angle), np.sin(angle)
        rot = np.array([[c, -s], [s, c]])
        shift = ref[:, :2].mean(axis=0) - rot @ est[:, :2].mean(axis=0)
    moved = est[:, :2] @ rot.T + shift
    err = np.hypot(*(moved - ref[:, :2]).T)
    yaw_err = wrap_angle(est[:, 2] + angle - ref[:, 2])
    return TrajectoryError(
        poses=int(t.size),
        duration=float(t[-1] - t[0]),
        ate_rmse=float(np.sqrt(np.mean(err**2))),
        ate_max=float(err.max()),
        yaw_rmse=float(np.sqrt(np.mean(yaw_err**2))),
        alignment=(float(shift[0]), float(shift[1]), angle),
    )
