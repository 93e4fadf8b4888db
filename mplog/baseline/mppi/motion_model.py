"""nav2_mppi_controller's DiffDrive motion model: sampled controls to velocities, velocities to poses.

``predict`` is MotionModel::predict: the first column of velocities is the robot's current speed, and each
next one is the previous step's raw control clamped to what the acceleration limits allow from the previous
velocity in one ``model_dt`` (the bounds mirror when the velocity is negative, so ``ax_min`` always slows
down). ``integrate`` is Optimizer::integrateStateVelocities: headings are the running sum of ``wz * dt``
from the start heading, and each step moves ``vx * dt`` along the heading the step started with. The
trajectories hold the ``time_steps`` poses after the start, not the start itself. No model delay
(``model_delay_*`` 0, Nav2's default) and no clamping of the raw controls (``clamp_raw_controls`` false).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from mplog.baseline.mppi.settings import MppiSettings

Array = NDArray[np.float32]


def clamp_by_accel(last: Array | np.float32, current: Array | np.float32, min_delta: float, max_delta: float) -> Array:
    """utils::clampVelocityByAccel, elementwise: ``current`` within one step's change of ``last``, with the
    bounds mirrored for a negative ``last`` (so decelerating always means towards zero)."""
    forward = last >= 0
    low = np.where(forward, last + min_delta, last - max_delta)
    high = np.where(forward, last + max_delta, last - min_delta)
    return np.minimum(np.maximum(current, low), high)


def predict(settings: MppiSettings, cvx: Array, cwz: Array, speed: tuple[float, float]) -> tuple[Array, Array]:
    """Velocities (B, T) the robot would follow under raw controls ``cvx``, ``cwz`` (B, T) from ``speed``."""
    dt = settings.model_dt
    vx = np.empty_like(cvx)
    wz = np.empty_like(cwz)
    vx[:, 0], wz[:, 0] = speed
    max_dv, min_dv, max_dw = dt * settings.ax_max, dt * settings.ax_min, dt * settings.az_max
    for i in range(1, cvx.shape[1]):
        vx[:, i] = clamp_by_accel(vx[:, i - 1], cvx[:, i - 1], min_dv, max_dv)
        wz[:, i] = np.clip(cwz[:, i - 1], wz[:, i - 1] - max_dw, wz[:, i - 1] + max_dw)
    return vx, wz


def integrate(pose: NDArray[np.floating], vx: Array, wz: Array, dt: float) -> tuple[Array, Array, Array]:
    """x, y, yaw (..., T) of the poses reached by velocities ``vx``, ``wz`` (..., T) from ``pose`` (x, y, yaw)."""
    x0, y0, yaw0 = (np.float32(p) for p in pose)
    yaws = yaw0 + np.cumsum(wz * np.float32(dt), axis=-1, dtype=np.float32)
    heading = np.concatenate([np.full((*yaws.shape[:-1], 1), yaw0, dtype=np.float32), yaws[..., :-1]], axis=-1)
    step = vx * np.float32(dt)
    x = x0 + np.cumsum(step * np.cos(heading), axis=-1, dtype=np.float32)
    y = y0 + np.cumsum(step * np.sin(heading), axis=-1, dtype=np.float32)
    return x, y, yaws
