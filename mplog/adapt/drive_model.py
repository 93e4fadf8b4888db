"""Beyond the paper: predict what primitives never yet driven will do, from a drive model fitted online.

Voting learns a primitive's degradation only by driving it and failing. A degraded robot's primitives are not
independent, though: one weak motor bends them all, in a way a small drive model captures. The model is the
one the degradation report fits to a whole log (``mplog.report.degradation``): the robot's controller turns a
command into wheel speeds with the nominal kinematics, each side delivers at most its cap (rad/s) and rolls on
an effective radius (its gain), and the yaw comes from the rims' difference over an effective track. Here it
is fitted to the end poses of the primitives executed so far in a run (robust least squares, caps bounded to
what was commanded), and it predicts *corrections*: a primitive's predicted path is its exemplar's, each
sample moved by what the fitted model does differently from the same model without caps and with unit
gains. The healthy robot's own departures from the model (acceleration from rest, scrub) stay in the
exemplar and cancel.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from mplog.geometry import FloatArray, se2_compose, se2_relative, wrap_angle
from mplog.primitives.primitive import MotionPrimitive
from mplog.robot import Robot

YAW_WEIGHT = 0.5
"""Metres per radian in the fit's residuals (a 0.09 m miss weighs about as much as a 0.17 rad one)."""
START_CAPS = (1.0, 0.5)
"""Fractions of the largest commanded wheel speed the fit starts each side's cap from."""
NO_CAP = 100.0
"""rad/s: a cap this high never binds (the Jackal's wheels top out near 20 rad/s)."""


@dataclass(frozen=True)
class DriveModel:
    caps: tuple[float, float]
    """Left and right top wheel speed, rad/s."""
    gains: tuple[float, float]
    """Left and right effective rolling radius over the nominal one."""
    track_scale: float
    """Effective track over the wheel separation (a skid steer's is larger)."""

    def rollout(self, robot: Robot, commands: FloatArray, dt: FloatArray) -> FloatArray:
        """(..., K, 3) poses after each command sample, relative to the start, each command (..., K, 2) held for
        its ``dt`` (..., K)."""
        wheels = robot.twist_to_wheel_speeds(commands[..., 0], commands[..., 1])
        rims = np.clip(wheels, -np.array(self.caps), np.array(self.caps)) * np.array(self.gains) * robot.wheel_radius
        ds = 0.5 * (rims[..., 0] + rims[..., 1]) * dt
        dyaw = (rims[..., 1] - rims[..., 0]) / (robot.track_width * self.track_scale) * dt
        poses = np.zeros((*ds.shape, 3))
        pose = np.zeros((*ds.shape[:-1], 3))
        for k in range(ds.shape[-1]):
            pose = se2_compose(pose, _arc(ds[..., k], dyaw[..., k]))
            poses[..., k, :] = pose
        return poses

    def healthy(self) -> DriveModel:
        """The same robot without caps and with unit gains: what the exemplars were recorded on."""
        return DriveModel((NO_CAP, NO_CAP), (1.0, 1.0), self.track_scale)

    def predict(self, robot: Robot, exemplar: MotionPrimitive) -> FloatArray:
        """(K, 3) the exemplar's path moved sample by sample by what this model changes."""
        return self._predict(robot, exemplar.commands, exemplar.dt, exemplar.path)

    def _predict(self, robot: Robot, commands: FloatArray, dt: FloatArray, paths: FloatArray) -> FloatArray:
        change = se2_relative(self.healthy().rollout(robot, commands, dt), self.rollout(robot, commands, dt))
        return se2_compose(paths, change)


def fit_drive_model(robot: Robot, pairs: Sequence[tuple[MotionPrimitive, MotionPrimitive]]) -> DriveModel:
    """The model whose predictions best match observed end poses; ``pairs`` are (exemplar executed, observation)."""
    commanded = np.abs(np.vstack([robot.twist_to_wheel_speeds(e.commands[:, 0], e.commands[:, 1]) for e, _ in pairs]))
    top = commanded.max(axis=0) + 1e-3
    observed = np.array([o.end_pose for _, o in pairs])

    groups: dict[int, list[int]] = {}  # primitives of one sample count, stacked, so one call predicts them all
    for i, (e, _) in enumerate(pairs):
        groups.setdefault(e.samples, []).append(i)
    stacks = [
        (idx, np.stack([pairs[i][0].commands for i in idx]), np.stack([pairs[i][0].dt for i in idx]),
         np.stack([pairs[i][0].path for i in idx]))
        for idx in groups.values()
    ]  # fmt: skip

    def residuals(p: FloatArray) -> FloatArray:
        model = DriveModel((p[0], p[1]), (p[2], p[3]), p[4])
        ends = np.zeros((len(pairs), 3))
        for idx, commands, dt, paths in stacks:
            ends[idx] = model._predict(robot, commands, dt, paths)[:, -1]
        d = observed - ends
        return np.column_stack([d[:, 0], d[:, 1], YAW_WEIGHT * wrap_angle(d[:, 2])]).ravel()

    lo = np.array([0.5, 0.5, 0.5, 0.5, 0.5])
    hi = np.array([top[0], top[1], 1.5, 1.5, 3.0])
    # A cap above every command has no gradient: start the search from a few caps on each side.
    starts = [np.array([a * top[0], b * top[1], 1.0, 1.0, 1.5]) for a in START_CAPS for b in START_CAPS]
    fits = [
        least_squares(residuals, np.minimum(x0, hi), bounds=(lo, hi), loss="soft_l1", f_scale=0.05) for x0 in starts
    ]
    p = min(fits, key=lambda f: f.cost).x
    caps = tuple(NO_CAP if p[i] >= top[i] * 0.999 else float(p[i]) for i in range(2))
    return DriveModel(caps, (float(p[2]), float(p[3])), float(p[4]))  # type: ignore[arg-type]


def _arc(ds: FloatArray, dyaw: FloatArray) -> FloatArray:
    """(..., 3) the poses after moving ``ds`` along arcs turning ``dyaw``."""
    straight = np.abs(dyaw) < 1e-9
    safe = np.where(straight, 1.0, dyaw)
    x = np.where(straight, ds, ds / safe * np.sin(dyaw))
    y = np.where(straight, 0.0, ds / safe * (1.0 - np.cos(dyaw)))
    return np.stack([x, y, dyaw], axis=-1)
