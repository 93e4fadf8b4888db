"""Where a navigator believes the robot is: the simulator's pose, the same with noise, wheel odometry or lidar
odometry. Every navigator (ours, the DWA baseline) takes its poses from one of these, so two methods on the
same localization see the same kind of error.

A localizer is asked for the pose at the start of the run (``start``, which may let the simulator run a
little, e.g. to take a first scan standing still) and after every command sample (``pose``). Each answer
is x, y, yaw in the world (map) frame. The navigator sees nothing else of the simulator.

``LidarLocalizer`` closes the loop through the simulated VLP-16 and KISS-ICP (``mplog.odometry.lidar``, the
same wrapper, floor filter and ground following ``mplog extract`` uses): every scan period the revolution is cast
from the simulator's record, registered, and the sensor pose turned into base_link in the map. The
odometry frame is anchored by one scan taken standing still at the known start pose, so the run starts one
scan period (0.1 s) late. The pose reported after a sample is the latest registered scan's, which ends
exactly then when samples are whole scan periods (the 0.2 s of 5-sample, 1 s primitives).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

import numpy as np

from mplog.defaults import LOCALIZATIONS
from mplog.errors import ConfigError, InputError
from mplog.geometry import FloatArray, se2_to_se3, se3_to_se2, wrap_angle
from mplog.odometry.trajectory import sensor_to_base
from mplog.odometry.wheel import WheelOdometry
from mplog.robot import Robot
from mplog.sim.lidar import Vlp16
from mplog.world import World

if TYPE_CHECKING:
    from mplog.odometry.ground import Ground
    from mplog.odometry.lidar import OdometryConfig
    from mplog.sim.dart_robot import SkidSteerSim
    from mplog.sim.run_result import NavigationTask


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


class LidarLocalizer:
    """KISS-ICP on simulated VLP-16 scans; ``scan_sink(t0, points)`` (if set) receives every scan (for the log)."""

    name = "kiss-icp"

    def __init__(
        self,
        world: World,
        robot: Robot,
        rng: np.random.Generator,
        lidar: Vlp16 | None = None,
        odometry: OdometryConfig | None = None,
    ) -> None:
        from mplog.odometry.lidar import LidarOdometry

        self.world = world
        self.lidar = lidar or Vlp16()
        self.rng = rng
        self.extrinsic = robot.lidar_extrinsic
        self.odometry = LidarOdometry(odometry)
        self.scan_sink: Callable[[float, np.ndarray], None] | None = None
        self._ground: Ground | None = None
        self._next_scan = 0.0
        self._anchor = np.eye(4)
        self._pose = np.zeros(3)

    def start(self, sim: SkidSteerSim) -> FloatArray:
        """Stand still for one scan at the start pose and anchor the odometry frame there."""
        self._anchor = se2_to_se3(np.array(sim.pose))
        self._next_scan = sim.time
        sim.step(0.0, 0.0, self.lidar.period)
        self._pose = np.array(sim.pose)
        return self.pose(sim)

    def pose(self, sim: SkidSteerSim) -> FloatArray:
        """Register every scan that has ended since the last call; the pose after the latest."""
        from mplog.io.pointcloud import Scan
        from mplog.odometry.ground import estimate_ground

        period, record = self.lidar.period, sim.record
        while self._next_scan + period <= sim.time + 1e-9:
            t0 = self._next_scan
            points = self.lidar.scan(self.world, lambda t: record.pose_se3_at(t) @ self.extrinsic, t0, self.rng)
            self._next_scan = t0 + period
            if self.scan_sink is not None:
                self.scan_sink(t0, points)
            xyz = np.column_stack([points["x"], points["y"], points["z"]]).astype(float)
            scan = Scan(t0, t0, xyz, points["time"].astype(float), "velodyne")
            if self._ground is None:
                self._ground = estimate_ground(xyz, self.extrinsic)
            registered = self.odometry.register(scan, self._ground)
            if registered is not None:
                self._pose = se3_to_se2(self._anchor @ sensor_to_base(registered.pose, self.extrinsic))
        return self._pose.copy()


class WheelOdometryLocalizer:
    """The encoders integrated as the robot's diff_drive_controller does (``mplog.odometry.wheel``), on the track
    calibrated once on the healthy robot: blind to soft tyres and slip, as a real robot's odometry is."""

    name = "wheel-odometry"

    def __init__(self, robot: Robot, track_scale: float) -> None:
        self.robot = robot
        self.track_scale = float(track_scale)
        self.odometry: WheelOdometry | None = None
        self._integrated_to = 0.0

    def start(self, sim: SkidSteerSim) -> FloatArray:
        self.odometry = WheelOdometry(self.robot, self.track_scale, np.array(sim.pose))
        self._integrated_to = sim.time
        return self.odometry.pose

    def pose(self, sim: SkidSteerSim) -> FloatArray:
        """Integrate the encoder samples recorded since the last call."""
        assert self.odometry is not None, "start() first"
        if sim.time > self._integrated_to:
            self.odometry.update(sim.record.slice(self._integrated_to, sim.time))
            self._integrated_to = sim.time
        return self.odometry.pose


def localizer_for(name: str, task: NavigationTask, azimuth_step: float = 1.0) -> Localizer:
    """A fresh localizer of kind ``name`` for one run of ``task`` (lidar noise seeded by the task's seed).

    ``azimuth_step``: degrees between the simulated VLP-16's firings (the real sensor's 0.2 costs five times
    the ray casting of 1.0). KISS-ICP runs on one registration thread, so a run repeats bit for bit.
    """
    if name == "ground-truth":
        return GroundTruth()
    if name == "wheel-odometry":
        from mplog.baseline.calibration import default_calibration

        return WheelOdometryLocalizer(task.robot, default_calibration(task.robot).track_scale)
    if name == "kiss-icp":
        from mplog.odometry.lidar import OdometryConfig

        rng = np.random.default_rng(task.seed)
        lidar = Vlp16(azimuth_step_deg=azimuth_step)
        return LidarLocalizer(task.world, task.robot, rng, lidar, OdometryConfig(threads=1))
    raise ConfigError(f"localization '{name}': use one of {', '.join(LOCALIZATIONS)}")
