"""The robot's own low-level controller: twist set points to wheel speed commands.

It is what runs on the robot, so it knows only the nominal description (kinematics with
``track_scale`` 1.0, speed and acceleration limits), never the faults. Set points are clamped to the
robot's speed limits and ramped at its acceleration limits, as a diff_drive_controller does, so a
command step does not make a loaded robot hop.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from mplog.geometry import FloatArray
from mplog.robot import Robot


class TwistController:
    """Ramps twist set points and turns them into wheel speed commands (rad/s, order fl fr rl rr)."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.twist = (0.0, 0.0)
        """The ramped twist (v, w) last commanded."""

    def reset(self) -> None:
        self.twist = (0.0, 0.0)

    def ramp(self, targets: ArrayLike, dt: float) -> FloatArray:
        """Ramped twists (N, 2) for set points (N, 2) held one control period ``dt`` each."""
        targets = np.asarray(targets, dtype=float).reshape(-1, 2)
        r = self.robot
        v_target = np.clip(targets[:, 0], -r.max_linear_speed, r.max_linear_speed).tolist()
        w_target = np.clip(targets[:, 1], -r.max_angular_speed, r.max_angular_speed).tolist()
        dv, dw = r.max_linear_accel * dt, r.max_angular_accel * dt
        v, w = self.twist
        out = np.empty((len(v_target), 2))
        for i, (vt, wt) in enumerate(zip(v_target, w_target, strict=True)):
            v += min(max(vt - v, -dv), dv)
            w += min(max(wt - w, -dw), dw)
            out[i] = v, w
        self.twist = (v, w)
        return out

    def wheel_commands(self, targets: ArrayLike, dt: float) -> FloatArray:
        """Wheel speed commands (N, 4) for set points (N, 2) held ``dt`` each: ramp, then kinematics."""
        twists = self.ramp(targets, dt)
        left_right = self.robot.twist_to_wheel_speeds(twists[:, 0], twists[:, 1])
        return left_right[:, [0, 1, 0, 1]]
