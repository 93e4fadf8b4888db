"""nav2_mppi_controller's Optimizer: one control cycle of Model Predictive Path Integral control.

``eval_control`` follows Optimizer::evalControl with ``iteration_count`` iterations of:

1. the control sequence's first column is pinned to the current speed (the sequence shifts between cycles,
   because the controller period equals ``model_dt``, so its first column stands for "now");
2. noise: ``batch_size`` x ``time_steps`` Gaussian draws of ``vx_std`` and ``wz_std``, fresh every cycle
   (``regenerate_noises``), added to the sequence: the raw sampled controls;
3. the DiffDrive model turns them into velocities within the acceleration limits and integrates poses;
4. the critics score every trajectory; the information-theoretic control cost
   ``gamma / std^2 * sum_t u_t * (raw_t - u_t)`` is added;
5. softmax weights ``exp(-(cost - min cost) / temperature)``, normalised; the new sequence is the weighted
   mean of the raw controls, smoothed by the 9-point Savitzky-Golay filter against the last four sent
   commands, then clamped to the speed limits and, step by step, to the acceleration limits.

The optimal trajectory (the sequence integrated from the robot's pose) is checked by the default trajectory
validator over ``collision_lookahead_time``; if every sampled trajectory collided or the check fails, the
optimizer resets (zero sequence) and tries again, up to ``retry_attempt_limit`` times, then raises
``NoValidControl`` for the controller server to handle. The command sent is the sequence's second column
(the first after "now"); afterwards the sequence shifts one step left, its last column repeated (warm start).
The starting speed is odometry's twist moved one controller period towards the last command, within the
acceleration limits (``open_loop`` false). All arithmetic is float32, as in Nav2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mplog.baseline.mppi import motion_model
from mplog.baseline.mppi.critics import CriticData, score
from mplog.baseline.mppi.settings import MppiSettings
from mplog.baseline.mppi.window import RollingWindow
from mplog.geometry import FloatArray

Array = NDArray[np.float32]

SAVITZKY_GOLAY = {
    1: np.full(9, 1.0 / 9.0, dtype=np.float32),
    2: np.array([-21, 14, 39, 54, 59, 54, 39, 14, -21], dtype=np.float32) / np.float32(231.0),
}
"""9-point Savitzky-Golay coefficients by polynomial order (``sgf_order``)."""


class NoValidControl(Exception):
    """The optimizer found no trajectory it may follow (nav2_core::NoValidControl)."""


@dataclass(frozen=True)
class Control:
    """One cycle's command and what it came from: the optimal trajectory (T, 3) and how many tries it took."""

    v: float
    w: float
    trajectory: FloatArray
    attempts: int


def softmax_weights(costs: Array, temperature: float) -> Array:
    """Normalised ``exp(-(costs - min) / temperature)``: the optimizer's trajectory weights."""
    costs = np.asarray(costs, dtype=np.float32)
    weights = np.exp(-(costs - costs.min()) / np.float32(temperature))
    return (weights / weights.sum()).astype(np.float32)


def savitzky_golay(sequence: Array, history: Array, order: int) -> Array:
    """utils::savitskyGolayFilter on one axis: each of the first ``T - 1`` points smoothed over a 9-point
    window whose past is ``history`` (the last four sent commands, oldest first) and whose future runs off
    the end as the last point; the last point is left as it was. Sequences shorter than 21 are untouched."""
    size = len(sequence)
    if size - 1 < 20:
        return sequence
    padded = np.concatenate([history, sequence, np.full(4, sequence[-1], dtype=np.float32)])
    out = sequence.copy()
    out[:-1] = np.convolve(padded, SAVITZKY_GOLAY[order][::-1], mode="valid")[: size - 1]
    return out


class Optimizer:
    """The MPPI optimizer's state between cycles: the control sequence, the sent-command history, the noise."""

    def __init__(self, settings: MppiSettings, window: RollingWindow, rng: np.random.Generator) -> None:
        self.settings = settings
        self.window = window
        self.rng = rng
        self.xy_goal_tolerance = 0.25
        """The goal checker's tolerance, which the TwirlingCritic reads."""
        self.reset()

    def reset(self) -> None:
        """Optimizer::reset: a zero sequence and history, the last command forgotten, new noise."""
        t = self.settings.time_steps
        self.vx = np.zeros(t, dtype=np.float32)
        self.wz = np.zeros(t, dtype=np.float32)
        self.history = np.zeros((4, 2), dtype=np.float32)
        self.last_command = (0.0, 0.0)
        self._draw_noise()

    def _draw_noise(self) -> None:
        s = self.settings
        shape = (s.batch_size, s.time_steps)
        self.noise_vx = (self.rng.standard_normal(shape, dtype=np.float32) * np.float32(s.vx_std)).astype(np.float32)
        self.noise_wz = (self.rng.standard_normal(shape, dtype=np.float32) * np.float32(s.wz_std)).astype(np.float32)

    def eval_control(self, pose: FloatArray, speed: FloatArray, path: FloatArray, path_length: float) -> Control:
        """This cycle's command from the believed pose (x, y, yaw), odometry's twist (v, w) and the local path
        (N, 3) of length ``path_length``; ``NoValidControl`` when every retry failed."""
        s = self.settings
        start = self._start_speed(speed)
        attempts = 0
        while True:
            attempts += 1
            failed = False
            for _ in range(s.iteration_count):
                failed = self._iterate(pose, start, path, path_length)
            trajectory = self.optimal_trajectory(pose)
            if not failed and self._trajectory_valid(trajectory):
                break
            self.reset()
            if attempts > s.retry_attempt_limit:
                raise NoValidControl(f"MPPI: no valid trajectory after {attempts} attempts")
        v, w = float(self.vx[1]), float(self.wz[1])
        self.last_command = (v, w)
        self._shift()
        return Control(v, w, trajectory, attempts)

    def _start_speed(self, speed: FloatArray) -> tuple[float, float]:
        """Odometry's twist predicted one controller period towards the last command (Optimizer::prepare)."""
        if self.settings.open_loop:
            return self.last_command
        dt = self.settings.controller_period
        v, w = (float(x) for x in speed)
        last_v, last_w = self.last_command
        s = self.settings
        return (
            float(np.clip(last_v, v + dt * s.ax_min, v + dt * s.ax_max)),
            float(np.clip(last_w, w - dt * s.az_max, w + dt * s.az_max)),
        )

    def _iterate(self, pose: FloatArray, start: tuple[float, float], path: FloatArray, path_length: float) -> bool:
        """One MPPI iteration; whether every sampled trajectory collided."""
        s = self.settings
        self.vx[0], self.wz[0] = start
        if s.regenerate_noises:
            self._draw_noise()
        cvx = self.noise_vx + self.vx
        cwz = self.noise_wz + self.wz
        vx, wz = motion_model.predict(s, cvx, cwz, start)
        x, y, yaws = motion_model.integrate(pose, vx, wz, s.model_dt)
        data = CriticData(vx, wz, x, y, yaws, path, pose, path_length, s.model_dt, self.window, self.xy_goal_tolerance)
        score(data, s)
        costs = data.costs
        costs += np.float32(s.gamma / s.vx_std**2) * ((cvx - self.vx) * self.vx).sum(axis=1)
        if s.wz_std > 0:
            costs += np.float32(s.gamma / s.wz_std**2) * ((cwz - self.wz) * self.wz).sum(axis=1)
        weights = softmax_weights(costs, s.temperature)
        self.vx = savitzky_golay(weights @ cvx, self.history[:, 0], s.sgf_order)
        self.wz = savitzky_golay(weights @ cwz, self.history[:, 1], s.sgf_order)
        self.history = np.vstack([self.history[1:], [[self.vx[1], self.wz[1]]]])
        self._constrain(start)
        return data.fail_flag

    def _constrain(self, start: tuple[float, float]) -> None:
        """Optimizer::applyControlSequenceConstraints: the first column is "now", then speed limits and one
        ``model_dt`` of acceleration from each column to the next."""
        s = self.settings
        dt = s.model_dt
        vx, wz = self.vx, self.wz
        vx[0], wz[0] = start
        for i in range(1, len(vx)):
            v = min(max(float(vx[i]), s.vx_min), s.vx_max)
            vx[i] = motion_model.clamp_by_accel(np.float32(vx[i - 1]), np.float32(v), dt * s.ax_min, dt * s.ax_max)
            w = min(max(float(wz[i]), -s.wz_max), s.wz_max)
            wz[i] = min(max(w, float(wz[i - 1]) - dt * s.az_max), float(wz[i - 1]) + dt * s.az_max)

    def optimal_trajectory(self, pose: FloatArray) -> FloatArray:
        """(T, 3) poses the control sequence leads to from ``pose`` (Optimizer::getOptimizedTrajectory)."""
        x, y, yaws = motion_model.integrate(pose, self.vx, self.wz, self.settings.model_dt)
        return np.column_stack([x, y, yaws]).astype(float)

    def _trajectory_valid(self, trajectory: FloatArray) -> bool:
        """DefaultOptimalTrajectoryValidator (point check): no lethal or inscribed cell within the lookahead;
        points off the window are skipped."""
        s = self.settings
        n = min(s.time_steps, int(s.collision_lookahead_time / s.model_dt))
        xy = trajectory[:n, :2]
        cost = self.window.cost_at(xy)
        inside = self.window.contains(xy)
        return not bool((inside & (cost >= 253)).any())

    def _shift(self) -> None:
        """Optimizer::shiftControlSequence: one column left, the last repeated (the next cycle's warm start)."""
        self.vx = np.append(self.vx[1:], self.vx[-1])
        self.wz = np.append(self.wz[1:], self.wz[-1])
