"""Where the navigator believes the robot is: the simulator's pose, the same with noise, or lidar odometry.

A localizer is asked for the pose at the start of the run (``start``, which may let the simulator run a
little, e.g. to take a first scan standing still) and after every command sample (``pose``). Each answer
is x, y, yaw in the world (map) frame. The navigator sees nothing else of the simulator.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from mplog.errors import InputError
from mplog.geometry import FloatArray, wrap_angle
from mplog.sim.dart_robot import SkidSteerSim


class Localizer(Protocol):
    name: str

    def start(self, sim: SkidSteerSim) -> FloatArray: ...

    def pose(self, sim: SkidSteerSim) -> FloatArray: ...


class GroundTruth:
    """The simulator's own pose: perfect localization."""

    name = "ground-truth"

    def start(self, sim: SkidSteerSim) -> FloatArray:
        return self.pose(sim)

    def pose(self, sim: SkidSteerSim) -> FloatArray:
        return np.array(sim.pose)


class NoisyGroundTruth:
    """The simulator's pose plus independent Gaussian noise (``sigma_xy`` m per axis, ``sigma_yaw`` rad), seeded."""

    name = "ground-truth+noise"

    def __init__(self, sigma_xy: float, sigma_yaw: float, rng: np.random.Generator) -> None:
        if not (np.isfinite(sigma_xy) and np.isfinite(sigma_yaw) and sigma_xy >= 0 and sigma_yaw >= 0):
            raise InputError(f"pose noise must be two finite numbers >= 0 (m, rad), got {sigma_xy}, {sigma_yaw}")
        self.sigma = np.array([sigma_xy, sigma_xy, sigma_yaw])
        self.rng = rng

    def start(self, sim: SkidSteerSim) -> FloatArray:
        return self.pose(sim)

    def pose(self, sim: SkidSteerSim) -> FloatArray:
        pose = np.array(sim.pose) + self.rng.normal(0.0, 1.0, 3) * self.sigma
        pose[2] = float(wrap_angle(pose[2]))
        return pose
