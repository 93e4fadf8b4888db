"""nav2_behaviors' Spin, BackUp and Wait, as the behavior server runs them (``cycle_frequency``, 10 Hz).

- Spin turns ``spin_dist`` on the spot at ``sqrt(2 * rotational_acc_lim * remaining)``, clamped between
  ``min_rotational_vel`` and ``max_rotational_vel``; it fails if the footprint would touch a lethal cell
  within ``simulate_ahead_time`` of the turn, or after ``time_allowance``.
- BackUp (DriveOnHeading backwards) drives ``backup_dist`` at ``backup_speed``, ramped by
  ``acceleration_limit`` and ``deceleration_limit`` per cycle, slowed to stop at the distance, never below
  ``minimum_speed``; it fails on the same collision look-ahead or after ``time_allowance``.
- Wait stands still for ``wait_duration``.

Each reads the believed pose (the odometry frame in Nav2); the yaw turned is summed cycle by cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from mplog.baseline.local_costmap import LocalCostmap
from mplog.errors import ConfigError
from mplog.geometry import FloatArray, wrap_angle


@dataclass(frozen=True)
class BehaviorSettings:
    """behavior_server's parameters (nav2_params) and the default tree's Spin, Wait and BackUp inputs."""

    cycle_frequency: float = 10.0
    simulate_ahead_time: float = 2.0
    max_rotational_vel: float = 1.0
    min_rotational_vel: float = 0.4
    rotational_acc_lim: float = 3.2
    spin_dist: float = 1.57
    wait_duration: float = 5.0
    backup_dist: float = 0.30
    backup_speed: float = 0.15
    acceleration_limit: float = 2.5
    deceleration_limit: float = -2.5
    minimum_speed: float = 0.10
    time_allowance: float = 10.0
    """Seconds the default tree's Spin and BackUp nodes allow (their time_allowance input's default)."""

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if name != "deceleration_limit" and not (math.isfinite(value) and value > 0):
                raise ConfigError(f"Nav2 behavior setting {name} must be a positive number, got {value}")
        if not (math.isfinite(self.deceleration_limit) and self.deceleration_limit < 0):
            raise ConfigError(f"Nav2 behavior deceleration_limit must be negative, got {self.deceleration_limit}")

    @property
    def period(self) -> float:
        return 1.0 / self.cycle_frequency


class Behavior(Protocol):
    name: str

    def step(self, t: float, pose: FloatArray) -> tuple[float, float, str]:
        """This cycle's (v, w) and status: ``running``, ``succeeded`` or ``failed``."""
        ...


def _lethal(costmap: LocalCostmap, poses: FloatArray) -> bool:
    return bool((costmap.footprint_cost(poses) == -1).any())


class Spin:
    name = "spin"

    def __init__(self, settings: BehaviorSettings, costmap: LocalCostmap, t: float, pose: FloatArray) -> None:
        self.s, self.costmap = settings, costmap
        self.end_time = t + settings.time_allowance
        self.prev_yaw = float(pose[2])
        self.turned = 0.0

    def step(self, t: float, pose: FloatArray) -> tuple[float, float, str]:
        s = self.s
        if t > self.end_time:
            return 0.0, 0.0, "failed"
        self.turned += float(wrap_angle(float(pose[2]) - self.prev_yaw))
        self.prev_yaw = float(pose[2])
        remaining = abs(s.spin_dist) - abs(self.turned)
        if remaining < 1e-6:
            return 0.0, 0.0, "succeeded"
        speed = min(max(math.sqrt(2 * s.rotational_acc_lim * remaining), s.min_rotational_vel), s.max_rotational_vel)
        w = math.copysign(speed, s.spin_dist)
        # isCollisionFree: the turn ahead, cycle by cycle, up to simulate_ahead_time or the end of the spin.
        ahead = w * np.arange(1, round(s.simulate_ahead_time * s.cycle_frequency) + 1) * s.period
        ahead = ahead[np.abs(self.turned + ahead) <= abs(s.spin_dist)]
        poses = np.column_stack([np.full_like(ahead, pose[0]), np.full_like(ahead, pose[1]), pose[2] + ahead])
        if len(poses) and _lethal(self.costmap, poses):
            return 0.0, 0.0, "failed"
        return 0.0, w, "running"


class BackUp:
    name = "backup"

    def __init__(self, settings: BehaviorSettings, costmap: LocalCostmap, t: float, pose: FloatArray) -> None:
        self.s, self.costmap = settings, costmap
        self.end_time = t + settings.time_allowance
        self.start = np.asarray(pose, dtype=float).copy()
        self.last_v = 0.0

    def step(self, t: float, pose: FloatArray) -> tuple[float, float, str]:
        s = self.s
        if t > self.end_time:
            return 0.0, 0.0, "failed"
        travelled = float(np.hypot(*(np.asarray(pose[:2]) - self.start[:2])))
        if travelled >= s.backup_dist:
            return 0.0, 0.0, "succeeded"
        speed = -abs(s.backup_speed)
        low = self.last_v - s.acceleration_limit * s.period
        high = self.last_v - s.deceleration_limit * s.period
        v = min(max(speed, low), high)
        stop_speed = math.sqrt(-2.0 * s.deceleration_limit * (s.backup_dist - travelled))
        v = max(v, -stop_speed)
        v = min(v, -s.minimum_speed)
        # isCollisionFree: straight back along the start heading, cycle by cycle, up to the distance.
        ahead = travelled + abs(v) * np.arange(1, round(s.simulate_ahead_time * s.cycle_frequency) + 1) * s.period
        ahead = ahead[ahead <= s.backup_dist]
        yaw = float(self.start[2])
        poses = np.column_stack(
            [self.start[0] - ahead * math.cos(yaw), self.start[1] - ahead * math.sin(yaw), np.full_like(ahead, yaw)]
        )
        if len(poses) and _lethal(self.costmap, poses):
            return 0.0, 0.0, "failed"
        self.last_v = v
        return v, 0.0, "running"


class Wait:
    name = "wait"

    def __init__(self, settings: BehaviorSettings, costmap: LocalCostmap, t: float, pose: FloatArray) -> None:
        self.end_time = t + settings.wait_duration

    def step(self, t: float, pose: FloatArray) -> tuple[float, float, str]:
        return 0.0, 0.0, "succeeded" if t >= self.end_time - 1e-9 else "running"
