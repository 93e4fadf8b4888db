"""Wheel odometry as a skid steer's diff_drive_controller computes it: blind to what the wheels cannot feel.

The encoders' speeds (the simulator's actual wheel speeds, left and right the mean of a side) become a twist
through the nominal wheel radius and the calibrated track, and the twist is integrated into a pose. A soft
tyre rolls less far than its encoder says, a slipping wheel turns without moving the robot, and odometry
believes the encoders in both cases, as a real robot's does. The twist it reports is a rolling mean over
the last ``velocity_window`` seconds (diff_drive_controller: 10 samples at 50 Hz).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from mplog.geometry import FloatArray, wrap_angle
from mplog.robot import Robot
from mplog.sim.record import SimRecord
from mplog.timeseries import Trajectory

VELOCITY_WINDOW = 0.2
"""Seconds of encoder twist averaged into the reported velocity."""


class WheelOdometry:
    """Integrates the encoders of simulator records, chunk after chunk, from a known start pose."""

    def __init__(
        self, robot: Robot, track_scale: float, start: ArrayLike, velocity_window: float = VELOCITY_WINDOW
    ) -> None:
        self.robot = robot
        self.track_scale = float(track_scale)
        self.velocity_window = float(velocity_window)
        self._t = [0.0]
        self._poses = [np.asarray(start, dtype=float).reshape(3).copy()]
        self._twist_t = np.zeros(0)
        self._twists = np.zeros((0, 2))

    @property
    def pose(self) -> FloatArray:
        """(3,) x, y, yaw the encoders say the robot is at."""
        return self._poses[-1].copy()

    @property
    def twist(self) -> FloatArray:
        """(2,) v (m/s), w (rad/s): the encoders' twist averaged over the last ``velocity_window`` seconds."""
        if len(self._twist_t) == 0:
            return np.zeros(2)
        recent = self._twist_t > self._twist_t[-1] - self.velocity_window
        return self._twists[recent].mean(axis=0)

    @property
    def trajectory(self) -> Trajectory:
        """Every pose odometry has held, on the simulator's clock."""
        return Trajectory(np.array(self._t), np.stack(self._poses))

    def update(self, chunk: SimRecord) -> None:
        """Integrate a chunk whose first sample is the last one integrated (as ``SkidSteerSim.step`` returns)."""
        if len(chunk) < 2:
            return
        speeds = chunk.wheel_actual
        left = 0.5 * (speeds[:, 0] + speeds[:, 2])
        right = 0.5 * (speeds[:, 1] + speeds[:, 3])
        twist = self.robot.wheel_speeds_to_twist(left, right, self.track_scale)
        # Each interval moves by the mean of its end twists (the wheel angles' change), heading at its middle.
        step = 0.5 * (twist[1:] + twist[:-1])
        dt = np.diff(chunk.t)
        x, y, yaw = self._poses[-1]
        for (v, w), h, t in zip(step.tolist(), dt.tolist(), chunk.t[1:].tolist(), strict=True):
            mid = yaw + 0.5 * w * h
            x += v * h * np.cos(mid)
            y += v * h * np.sin(mid)
            yaw = float(wrap_angle(yaw + w * h))
            self._t.append(t)
            self._poses.append(np.array([x, y, yaw]))
        keep = self._twist_t > chunk.t[-1] - self.velocity_window
        self._twist_t = np.concatenate([self._twist_t[keep], chunk.t[1:]])
        self._twists = np.concatenate([self._twists[keep], twist[1:]])
