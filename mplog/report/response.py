"""What the robot was told and what it did, side by side on one clock, through one filter.

The observed body twist comes from differentiating the trajectory: poses are resampled onto a
uniform grid and a Savitzky-Golay derivative is taken of the neighbours' positions expressed in each
pose's own frame (forward speed) and of the unwrapped yaw (yaw rate). Differentiating smooths, and a
smoothed signal compared with a raw command looks late and rounded. So the commanded side gets the
very same filter: any signal of the command (a wheel speed, or the same passed through a saturation)
is integrated on a fine grid and given the same derivative weights at the same times. What remains
between the two is the robot, not the filter; a physical or clock lag is estimated separately and
applied by shifting the command.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_coeffs

from mplog.errors import InputError
from mplog.geometry import FloatArray
from mplog.robot import Robot
from mplog.timeseries import Commands, Trajectory


@dataclass(frozen=True)
class ResponseConfig:
    smoothing_window: float = 1.0
    """Seconds spanned by the derivative filter (at 10 Hz poses: 11 samples). Wide, because lidar odometry's
    errors are correlated over several scans, and the commands pass through the same filter, so a wide one
    costs no bias; ``mplog bench report`` measures the estimates against the truth at this window."""
    fine_step: float = 0.01
    """Seconds per step of the grid the command signals are integrated on."""
    max_pose_gap: float = 0.35
    """Seconds; samples whose filter window spans a longer gap between poses are not used."""
    block_seconds: float = 1.0
    """Length of the windows resampled by the bootstrap (one motion primitive)."""


@dataclass(frozen=True)
class Response:
    """Observed twist at uniform times, and the commanded wheel speeds on a fine grid, ready to be filtered alike.

    ``t`` (N,) sample times; ``v_obs`` (N,) m/s and ``w_obs`` (N,) rad/s the observed body twist;
    ``valid`` (N,) where the filter window had poses; ``fine_t`` (M,) and ``fine_wheels`` (M, 2) the
    commanded left and right wheel speeds (rad/s, nominal kinematics, zero-order hold) shifted by
    ``lag`` seconds; ``block`` (N,) the bootstrap window each sample belongs to.
    """

    t: FloatArray
    v_obs: FloatArray
    w_obs: FloatArray
    valid: np.ndarray
    fine_t: FloatArray
    fine_wheels: FloatArray
    lag: float
    block: np.ndarray
    sample_step: float
    _coeffs: FloatArray
    """The commands' filter: the observation's derivative, composed with any smoothing the trajectory had."""
    _taps: np.ndarray
    """Fine-grid index of each sample's filter taps (N, taps)."""

    def filtered(self, fine_signal: FloatArray) -> FloatArray:
        """A fine-grid signal (M,) or (M, k) through the observed twist's filter, at the sample times."""
        q = np.asarray(fine_signal, dtype=float)
        step = self.fine_t[1] - self.fine_t[0]
        integral = np.concatenate([np.zeros((1, *q.shape[1:])), np.cumsum(q, axis=0) * step])
        return np.tensordot(integral[self._taps], self._coeffs, axes=([1], [0]))

    def commanded_wheels(self) -> FloatArray:
        """The commanded left and right wheel speeds (N, 2) as the filter sees them."""
        return self.filtered(self.fine_wheels)

    def commanded_twist(self, robot: Robot) -> FloatArray:
        """The commanded twist (N, 2) v, w as the filter sees it."""
        wheels = self.commanded_wheels()
        return robot.wheel_speeds_to_twist(wheels[:, 0], wheels[:, 1])

    def with_lag(self, commands: Commands, robot: Robot, lag: float) -> Response:
        """The same observations against the command shifted by another ``lag``."""
        return _with_command(self, commands, robot, lag)


def observe(
    trajectory: Trajectory,
    commands: Commands,
    robot: Robot,
    lag: float = 0.0,
    config: ResponseConfig | None = None,
    presmoothed: float = 0.0,
) -> Response:
    """The observed twist of ``trajectory`` and the commanded wheel speeds, filtered alike.

    ``presmoothed`` is the window (s) of the local quadratic fit the trajectory has already been through
    (``mplog extract --smooth``, in its ``summary.json``); the commands are given that smoothing too.
    """
    config = config or ResponseConfig()
    if len(trajectory) < 3:
        raise InputError(f"the trajectory has {len(trajectory)} poses; estimating the response needs at least 3")
    if len(commands) == 0:
        raise InputError("the log has no velocity commands; the response to commands cannot be estimated")
    gaps = np.diff(trajectory.t)
    step = float(np.median(gaps[gaps > 0])) if np.any(gaps > 0) else 0.0
    if not step > 0:
        raise InputError("the trajectory's poses all share one time stamp")
    half = max(1, round(0.5 * config.smoothing_window / step))
    t = np.arange(trajectory.t[0], trajectory.t[-1] + 1e-9, step)
    poses = trajectory.interpolate(t)
    yaw = np.unwrap(poses[:, 2])
    coeffs = savgol_coeffs(2 * half + 1, 2, deriv=1, delta=step, use="dot")
    # A local quadratic fit over +-pre samples (fewer than two a side leave a pose as it is) is a
    # Savitzky-Golay smoothing; the commands get it composed with the derivative.
    pre = int(np.floor(0.5 * presmoothed / step + 1e-6))
    command_coeffs = np.convolve(coeffs, savgol_coeffs(2 * pre + 1, 2, use="dot")) if pre >= 2 else coeffs
    reach = (len(command_coeffs) - 1) // 2
    n = len(t)
    valid = np.zeros(n, dtype=bool)
    valid[reach : n - reach] = True
    # Where the original poses leave a gap, the interpolated samples are not observations.
    next_pose = np.searchsorted(trajectory.t, t, side="left").clip(1, len(trajectory) - 1)
    bad = (trajectory.t[next_pose] - trajectory.t[next_pose - 1]) > config.max_pose_gap
    if bad.any():
        near_bad = np.convolve(bad.astype(float), np.ones(2 * reach + 1), mode="same") > 0
        valid &= ~near_bad
    v_obs = np.full(n, np.nan)
    w_obs = np.full(n, np.nan)
    idx = np.nonzero(valid)[0]
    window = idx[:, None] + np.arange(-half, half + 1)[None, :]
    v_obs[idx] = _arc_lengths(poses, yaw, idx, window) @ coeffs
    w_obs[idx] = yaw[window] @ coeffs
    block = np.floor((t - t[0]) / config.block_seconds).astype(int)
    blank = Response(
        t=t,
        v_obs=v_obs,
        w_obs=w_obs,
        valid=valid,
        fine_t=np.zeros(0),
        fine_wheels=np.zeros((0, 2)),
        lag=0.0,
        block=block,
        sample_step=step,
        _coeffs=command_coeffs,
        _taps=np.zeros((n, len(command_coeffs)), dtype=int),
    )
    return _with_command(blank, commands, robot, lag, config.fine_step)


def _arc_lengths(poses: FloatArray, yaw: FloatArray, idx: np.ndarray, window: np.ndarray) -> FloatArray:
    """Signed distance along the path from each sample ``idx`` to its neighbours ``window`` (n, taps).

    On a circular arc the chord to a neighbour points half its heading change off the heading, so its
    forward component times turn / sin(turn) is the arc length: a constant speed on a curve then
    differentiates to that speed, where the bare forward component loses speed on curves (1.2% at
    1 rad/s through a 0.6 s filter, on an exact kinematic plant). The correction stays linear in the
    positions, so pose noise does not bias it (the chord's length would: noise only adds to it).
    """
    dx = poses[window, 0] - poses[idx, 0][:, None]
    dy = poses[window, 1] - poses[idx, 1][:, None]
    heading = poses[idx, 2][:, None]
    turn = np.clip(yaw[window] - yaw[idx][:, None], -1.2, 1.2)
    safe = np.where(np.abs(turn) < 1e-6, 1.0, turn)
    arc_over_forward = np.where(np.abs(turn) < 1e-6, 1.0, safe / np.sin(safe))
    return (np.cos(heading) * dx + np.sin(heading) * dy) * arc_over_forward


def _with_command(
    response: Response, commands: Commands, robot: Robot, lag: float, fine_step: float | None = None
) -> Response:
    """``response`` with the commanded wheel speeds (shifted by ``lag``) on a fine grid around its samples."""
    fine_step = fine_step if fine_step is not None else float(response.fine_t[1] - response.fine_t[0])
    half = (len(response._coeffs) - 1) // 2
    offsets = np.arange(-half, half + 1) * response.sample_step
    start = response.t[0] + offsets[0] - fine_step
    stop = response.t[-1] + offsets[-1] + fine_step
    fine_t = np.arange(start, stop + fine_step, fine_step)
    held = commands.at(fine_t - lag)
    v = np.clip(held[:, 0], -robot.max_linear_speed, robot.max_linear_speed)
    w = np.clip(held[:, 1], -robot.max_angular_speed, robot.max_angular_speed)
    fine_wheels = robot.twist_to_wheel_speeds(v, w)
    # integral[k] is the integral up to fine_t[k]: the tap for time s is the nearest fine index to s.
    taps = np.rint((response.t[:, None] + offsets[None, :] - fine_t[0]) / fine_step).astype(int)
    return Response(
        t=response.t,
        v_obs=response.v_obs,
        w_obs=response.w_obs,
        valid=response.valid,
        fine_t=fine_t,
        fine_wheels=fine_wheels,
        lag=float(lag),
        block=response.block,
        sample_step=response.sample_step,
        _coeffs=response._coeffs,
        _taps=taps,
    )
