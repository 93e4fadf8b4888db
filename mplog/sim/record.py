"""What the simulator recorded: the ground truth of one run.

Kept apart from the DART code so that readers of a record (lidar, bag writer, verification) need not
import DART.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from mplog.errors import InputError
from mplog.geometry import FloatArray, se3_interpolate, se3_to_se2
from mplog.timeseries import Trajectory


@dataclass(frozen=True)
class SimRecord:
    """Samples of a simulated run at a fixed rate.

    ``t`` (N,) seconds on the simulator's clock; ``pose_se3`` (N, 4, 4) base_link in the world;
    ``wheel_cmd`` and ``wheel_actual`` (N, 4) wheel speeds in rad/s, order fl fr rl rr (commanded by
    the robot's controller, and the joint's real speed); ``collision`` (N,) whether the chassis touched
    an obstacle at any step since the previous sample. ``poses`` (N, 3) is x, y, yaw of ``pose_se3``.
    """

    t: FloatArray
    pose_se3: FloatArray
    wheel_cmd: FloatArray
    wheel_actual: FloatArray
    collision: np.ndarray
    poses: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = np.asarray(self.t).shape[0]
        for name, shape in (
            ("t", (n,)),
            ("pose_se3", (n, 4, 4)),
            ("wheel_cmd", (n, 4)),
            ("wheel_actual", (n, 4)),
            ("collision", (n,)),
        ):
            value = np.asarray(getattr(self, name), dtype=bool if name == "collision" else float)
            if value.shape != shape:
                raise InputError(f"sim record: {name} has shape {value.shape}, expected {shape}")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "poses", se3_to_se2(self.pose_se3))

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def collided(self) -> bool:
        """Whether the chassis touched an obstacle anywhere in the record."""
        return bool(self.collision.any())

    def to_trajectory(self) -> Trajectory:
        return Trajectory(self.t, self.poses)

    def pose_se3_at(self, t: ArrayLike) -> FloatArray:
        """base_link poses (..., 4, 4) at arbitrary times within the record (clamped at its ends)."""
        return se3_interpolate(self.t, self.pose_se3, t)

    def wheel_actual_at(self, t: ArrayLike) -> FloatArray:
        """Actual wheel speeds (..., 4) at arbitrary times, linearly interpolated."""
        t = np.asarray(t, dtype=float)
        return np.stack([np.interp(t, self.t, self.wheel_actual[:, i]) for i in range(4)], axis=-1)

    def slice(self, t0: float, t1: float) -> SimRecord:
        """The samples with ``t0 <= t <= t1``."""
        keep = (self.t >= t0) & (self.t <= t1)
        return SimRecord(
            self.t[keep], self.pose_se3[keep], self.wheel_cmd[keep], self.wheel_actual[keep], self.collision[keep]
        )
