"""The MPPI controller's parameters, named as nav2_mppi_controller names them.

Defaults are the values of the configuration Nav2 ships (nav2_bringup's ``nav2_params.yaml``), which is
what an engineer starts a new robot from; where the controller's own built-in default differs, the field's
docstring says so. ``for_robot`` puts in the limits a Nav2 user takes from the robot's configuration
(speeds, accelerations) and the one critic setting that follows from its footprint.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from mplog.errors import ConfigError
from mplog.robot import Robot

NAV2_AX_MAX = 3.0
"""m/s^2: nav2_params' ax_max (and the velocity smoother's max_accel)."""
NAV2_AZ_MAX = 3.5
"""rad/s^2: nav2_params' az_max."""


@dataclass(frozen=True)
class ConstraintCritic:
    enabled: bool = True
    cost_weight: float = 4.0
    cost_power: int = 1


@dataclass(frozen=True)
class CostCritic:
    enabled: bool = True
    cost_weight: float = 3.81
    cost_power: int = 1
    consider_footprint: bool = False
    """nav2_params: false (a round TurtleBot); ``for_robot`` sets it for a robot with a footprint polygon."""
    collision_cost: float = 1_000_000.0
    critical_cost: float = 300.0
    near_collision_cost: int = 253
    near_goal_distance: float = 1.0
    """nav2_params: 1.0 (the controller's own default: 0.5)."""
    trajectory_point_step: int = 2


@dataclass(frozen=True)
class GoalCritic:
    enabled: bool = True
    cost_weight: float = 5.0
    cost_power: int = 1
    threshold_to_consider: float = 1.4


@dataclass(frozen=True)
class GoalAngleCritic:
    enabled: bool = True
    cost_weight: float = 3.0
    cost_power: int = 1
    threshold_to_consider: float = 0.5


@dataclass(frozen=True)
class PathAlignCritic:
    enabled: bool = True
    cost_weight: float = 14.0
    """nav2_params: 14.0 (the controller's own default: 10.0)."""
    cost_power: int = 1
    max_path_occupancy_ratio: float = 0.05
    """nav2_params: 0.05 (the controller's own default: 0.07)."""
    offset_from_furthest: int = 20
    trajectory_point_step: int = 4
    threshold_to_consider: float = 0.5
    use_path_orientations: bool = False


@dataclass(frozen=True)
class PathFollowCritic:
    enabled: bool = True
    cost_weight: float = 5.0
    cost_power: int = 1
    offset_from_furthest: int = 5
    """nav2_params: 5 (the controller's own default: 6)."""
    threshold_to_consider: float = 1.4


@dataclass(frozen=True)
class PathAngleCritic:
    enabled: bool = True
    cost_weight: float = 2.0
    """nav2_params: 2.0 (the controller's own default: 2.2)."""
    cost_power: int = 1
    offset_from_furthest: int = 4
    threshold_to_consider: float = 0.5
    max_angle_to_furthest: float = 1.0
    """nav2_params: 1.0 rad (the controller's own default: 0.785398)."""
    mode: int = 0
    """0 forward preference (the default), 1 no directional preference; 2 (path orientations) needs a
    feasible planner's headings, which NavFn does not give, and is refused."""


@dataclass(frozen=True)
class PreferForwardCritic:
    enabled: bool = True
    cost_weight: float = 5.0
    cost_power: int = 1
    threshold_to_consider: float = 0.5


@dataclass(frozen=True)
class TwirlingCritic:
    """Not in nav2_params' critic list (commented out there); off unless named in ``critics``."""

    enabled: bool = True
    cost_weight: float = 10.0
    cost_power: int = 1


DEFAULT_CRITICS = (
    "ConstraintCritic",
    "CostCritic",
    "GoalCritic",
    "GoalAngleCritic",
    "PathAlignCritic",
    "PathFollowCritic",
    "PathAngleCritic",
    "PreferForwardCritic",
)
"""nav2_params' critic list, in its order (the order they score in)."""
KNOWN_CRITICS = (*DEFAULT_CRITICS, "TwirlingCritic")


@dataclass(frozen=True)
class MppiSettings:
    """nav2_mppi_controller's optimizer parameters, its DiffDrive motion model's limits and its critics."""

    model_dt: float = 0.05
    time_steps: int = 56
    batch_size: int = 2000
    """nav2_params: 2000 (the controller's own default: 1000)."""
    iteration_count: int = 1
    temperature: float = 0.3
    gamma: float = 0.015
    vx_std: float = 0.2
    wz_std: float = 0.4
    vx_max: float = 0.5
    vx_min: float = -0.35
    wz_max: float = 1.9
    ax_max: float = NAV2_AX_MAX
    ax_min: float = -NAV2_AX_MAX
    az_max: float = NAV2_AZ_MAX
    retry_attempt_limit: int = 1
    regenerate_noises: bool = True
    """nav2_params: true (the controller's own default: false, one noise draw reused until a reset)."""
    sgf_order: int = 2
    open_loop: bool = False
    controller_frequency: float = 20.0
    """Hz, the controller server's (nav2_params: 20); its period must equal ``model_dt`` for the
    control sequence to shift between cycles, as Nav2 requires."""
    collision_lookahead_time: float = 2.0
    """Seconds of the optimal trajectory the DefaultOptimalTrajectoryValidator checks for collisions."""
    critics: tuple[str, ...] = DEFAULT_CRITICS
    constraint_critic: ConstraintCritic = field(default_factory=ConstraintCritic)
    cost_critic: CostCritic = field(default_factory=CostCritic)
    goal_critic: GoalCritic = field(default_factory=GoalCritic)
    goal_angle_critic: GoalAngleCritic = field(default_factory=GoalAngleCritic)
    path_align_critic: PathAlignCritic = field(default_factory=PathAlignCritic)
    path_follow_critic: PathFollowCritic = field(default_factory=PathFollowCritic)
    path_angle_critic: PathAngleCritic = field(default_factory=PathAngleCritic)
    prefer_forward_critic: PreferForwardCritic = field(default_factory=PreferForwardCritic)
    twirling_critic: TwirlingCritic = field(default_factory=TwirlingCritic)

    def __post_init__(self) -> None:
        positive = ("model_dt", "temperature", "vx_std", "vx_max", "wz_max", "ax_max", "az_max", "controller_frequency")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"MPPI setting {name} must be a positive number, got {value}")
        for name in ("gamma", "wz_std", "collision_lookahead_time"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"MPPI setting {name} must be zero or positive, got {value}")
        if not (self.vx_min <= 0 <= self.vx_max) or self.ax_min >= 0:
            raise ConfigError(
                f"MPPI limits: need vx_min <= 0 <= vx_max and ax_min < 0, got {self.vx_min}, {self.vx_max}, "
                f"{self.ax_min}"
            )
        if self.time_steps < 2 or self.batch_size < 1 or self.iteration_count < 1 or self.retry_attempt_limit < 0:
            raise ConfigError("MPPI time_steps must be at least 2, batch_size and iteration_count at least 1")
        if self.sgf_order not in (1, 2):
            raise ConfigError(f"MPPI sgf_order must be 1 or 2, got {self.sgf_order}")
        if abs(1.0 / self.controller_frequency - self.model_dt) > 1e-6:
            # Nav2 throws for a longer period and cannot shift the sequence for a shorter one.
            raise ConfigError(
                f"MPPI: the controller period (1/{self.controller_frequency:g} Hz) must equal model_dt "
                f"({self.model_dt:g} s)"
            )
        unknown = [c for c in self.critics if c not in KNOWN_CRITICS]
        if unknown:
            raise ConfigError(f"unknown MPPI critic {', '.join(unknown)}: use some of {', '.join(KNOWN_CRITICS)}")
        if self.path_angle_critic.mode not in (0, 1):
            raise ConfigError("PathAngleCritic mode must be 0 or 1 (mode 2 needs path headings, NavFn gives none)")
        for name in ("cost_critic", "path_align_critic"):
            if getattr(self, name).trajectory_point_step < 1:
                raise ConfigError(f"MPPI {name} trajectory_point_step must be at least 1")

    @classmethod
    def for_robot(cls, robot: Robot, track_scale: float = 1.0, **overrides: Any) -> MppiSettings:
        """nav2_params' settings with the robot's limits where a Nav2 user takes them from the robot.

        ``vx_max`` and ``wz_max`` are the description's top speeds (the yaw limit divided by ``track_scale``:
        the robot's controller is asked for ``track_scale`` times the yaw rate the controller wants); the
        accelerations are nav2_params' or the description's, whichever is lower (the Jackal's controller
        ramps at 20 m/s^2 and 25 rad/s^2, far above what Nav2's smoother passes); ``vx_min`` stays Nav2's
        -0.35 m/s (the description has no reverse limit); the CostCritic checks the footprint polygon,
        as Nav2 asks for a robot that is not round.
        """
        base = cls(
            vx_max=robot.max_linear_speed,
            wz_max=robot.max_angular_speed / track_scale,
            ax_max=min(NAV2_AX_MAX, robot.max_linear_accel),
            ax_min=-min(NAV2_AX_MAX, robot.max_linear_accel),
            az_max=min(NAV2_AZ_MAX, robot.max_angular_accel / track_scale),
            cost_critic=CostCritic(consider_footprint=True),
        )
        try:
            return replace(base, **overrides)
        except TypeError as exc:
            raise ConfigError(f"unknown MPPI setting: {exc}") from None

    @property
    def controller_period(self) -> float:
        return 1.0 / self.controller_frequency

    def critic(self, name: str) -> Any:
        """The parameters of critic ``name`` (e.g. ``PathAlignCritic``)."""
        return getattr(self, _snake(name))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the optimizer's parameters and, under their Nav2 names, those of the critics it runs."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if not f.name.endswith("_critic")}
        out["critics"] = list(self.critics)
        out.update({name: asdict(self.critic(name)) for name in self.critics})
        return out


def _snake(name: str) -> str:
    return "".join(f"_{c.lower()}" if c.isupper() else c for c in name).lstrip("_")
