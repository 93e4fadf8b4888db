"""``mplog extract``'s pipeline: from a bag to the trajectory, the map and the motion primitives.

One streaming pass over the bag: each scan is decoded, registered by KISS-ICP, added to the map if it
shows a new view, and dropped, so memory stays flat however long the log. Commands (and poses, with
``--pose-topic``) are small and are kept. Nothing is written until everything has been computed;
``write_outputs`` then replaces the output folder's files together (``io.atomic.staged_outputs``).

Clocks: with ``clock="auto"`` (the default) each topic's header stamps are checked against its receive
times (``io.clock``): sound stamps time the messages, zero, frozen or foreign ones fall back on receive
times with a note. ``clock="header"`` and ``clock="receive"`` force one for every topic; messages
without a header (``geometry_msgs/Twist``) always take their receive time.

The trajectory's source is ``options.localization`` (``mplog.odometry.source``): lidar odometry alone, the
wheel odometry as it is, or both fused (the lidar with the odometry as its prior), ``auto`` choosing from
what the bag holds; a planar lidar's scans are registered by ``mplog.odometry.planar``, a 3D lidar's by
``mplog.odometry.lidar``. Where the bag has wheel odometry the lidar's trajectory is compared with it, and
where the mounting had to be assumed, the motion is checked against it (notes say what was found).

Commands are taken as the robot's base ran them: whether it held each command until the next or stopped
``command_timeout`` after it is judged from the motion (``mplog.command_timing``). A scan stamped before the
scan received before it (it arrived late, out of order) is skipped and counted.
"""

from __future__ import annotations

import time
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mplog import __version__
from mplog.command_timing import COMMAND_TIMEOUT, CommandTiming, decide_command_timing
from mplog.errors import BagError, InputError
from mplog.geometry import FloatArray, se3_from_xyz_rpy, se3_to_se2, se3_to_translation_quaternion
from mplog.grid import OccupancyGrid
from mplog.io.atomic import staged_outputs
from mplog.io.bag import Bag, TopicInfo, open_bag, resolve_bag_path
from mplog.io.clock import ClockChoice, choose_clocks
from mplog.io.jsonfile import write_document
from mplog.io.map_files import save_map
from mplog.io.messages import LASER_SCAN, ODOMETRY, TWIST, message_time
from mplog.io.pointcloud import Scan, scan_decoder
from mplog.io.results_mcap import write_results_mcap
from mplog.io.series import SeriesCollector, read_poses
from mplog.io.side_data import SIDE_FILES, SideData, read_joint_states_and_truth, write_side_files
from mplog.io.topics import (
    TopicChoice,
    choose_command_topic,
    choose_odometry_topic,
    choose_pose_topic,
    choose_scan_topic,
)
from mplog.io.tum import write_tum
from mplog.learned_limits import LearnedLimits, learn_limits
from mplog.odometry.extrinsic import Mounting, read_mounting
from mplog.odometry.ground import Ground, estimate_ground
from mplog.odometry.lidar import MIN_POINTS, LidarOdometry, OdometryConfig, OdometryStats
from mplog.odometry.occupancy import MapConfig, OccupancyMapper
from mplog.odometry.planar import MIN_BEAMS, PlanarConfig, PlanarOdometry
from mplog.odometry.source import SourceChoice, agreement, choose_source, mounting_notes
from mplog.odometry.trajectory import (
    base_to_sensor,
    pitch_of,
    planar,
    sensor_in_map,
    sensor_to_base,
    smooth,
    with_attitude,
)
from mplog.primitives.cluster import ClusterSettings, build_library
from mplog.primitives.extract import ExtractConfig, ExtractStats, extract_primitives
from mplog.primitives.library import Library, source_record
from mplog.primitives.primitive import MotionPrimitive, save_primitives
from mplog.progress import task
from mplog.robot import Robot
from mplog.timeseries import Commands, Trajectory

SUMMARY_FORMAT_VERSION = 1
OUTPUT_NAMES = (
    "trajectory.tum",
    "trajectory_sensor.tum",
    "map.pgm",
    "map.yaml",
    "primitives.json",
    "library.json",
    "summary.json",
    "results.mcap",
    "robot.toml",
    *SIDE_FILES,
)


@dataclass(frozen=True)
class ExtractOptions:
    scan_topic: str | None = None
    cmd_topic: str | None = None
    pose_topic: str | None = None
    """A localization to use instead of lidar odometry (Odometry, PoseStamped, PoseWithCovarianceStamped)."""
    localization: str = "auto"
    """The trajectory's source: ``auto``, ``kiss-icp``, ``wheel-odometry`` or ``fused`` (``mplog.odometry.source``)."""
    extrinsic: tuple[float, float, float, float, float, float] | None = None
    """base_link -> sensor as x y z roll pitch yaw; overrides /tf_static and /tf."""
    base_frame: str = "base_link"
    clock: str = "auto"
    command_timeout: float = COMMAND_TIMEOUT
    smooth: float = 1.1
    """Seconds of the local quadratic fit that takes the scan-to-scan jitter out of the lidar odometry's
    base trajectory (0 keeps the raw poses). Chosen by measurement on three synthesized logs (lab 200 s
    and 40 s, open 60 s): 1.1 s brought the motion primitives' largest path error against the truth
    from 13.3, 6.2 and 14.7 cm to 3.7, 3.3 and 5.1 cm (0.9 s left 5.8, 4.3 and 7.0 cm; 1.5 s made the
    yaw error worse). The sensor trajectory and the map use the raw poses; a given localization
    (``pose_topic``) is taken as it is."""
    odometry: OdometryConfig = field(default_factory=OdometryConfig)
    planar: PlanarConfig = field(default_factory=PlanarConfig)
    map: MapConfig = field(default_factory=MapConfig)
    primitives: ExtractConfig = field(default_factory=ExtractConfig)


@dataclass
class ExtractResult:
    bag: Path
    trajectory: Trajectory
    """The planar base trajectory in the map frame (base_link at the first pose)."""
    base_poses: FloatArray
    """(N, 4, 4) base poses at the trajectory's times: its x, y and heading, with the height, roll and pitch
    of the base following the ground (lidar odometry) or as given (a pose topic)."""
    sensor_t: FloatArray
    sensor_poses: FloatArray
    """(N, 4, 4) sensor poses in the map frame."""
    grid: OccupancyGrid | None
    commands: Commands | None
    primitives: list[MotionPrimitive] | None
    """None without a command topic."""
    summary: dict[str, Any]
    notes: list[str]
    side: SideData
    """The commands as used, the joint states' wheel speeds and a synthesized bag's truth (for reports)."""
    limits: LearnedLimits | None = None
    """The top speed and turn rate the log shows (against the commands where there are any)."""


class _Timer:
    def __init__(self) -> None:
        self.seconds: defaultdict[str, float] = defaultdict(float)

    def add(self, stage: str, since: float) -> float:
        now = time.perf_counter()
        self.seconds[stage] += now - since
        return now


@dataclass
class _ScanPass:
    registered_t: FloatArray | None
    """Odometry pose times, None with a given localization."""
    registered_poses: FloatArray | None
    mapper: OccupancyMapper | None


class _Extraction:
    """The state of one run over one bag."""

    def __init__(self, bag: Bag, options: ExtractOptions) -> None:
        self.bag = bag
        self.options = options
        self.notes: list[str] = list(bag.notes)  # what reading the bag took (recovery, assumed formats)
        self.timer = _Timer()
        self.scan_choice: TopicChoice | None = None
        self.cmd_choice: TopicChoice | None = None
        self.pose_choice: TopicChoice | None = None
        self.odom_choice: TopicChoice | None = None
        self.source = SourceChoice("kiss-icp", "auto", "")
        self.wheel_odometry: Trajectory | None = None
        """The wheel odometry's base trajectory, where the bag has one and the lidar makes the trajectory."""
        self.clocks: dict[str, ClockChoice] = {}
        self.extrinsic: FloatArray | None = None
        self.extrinsic_source = ""
        self.mounting = Mounting([], [])
        self.counts: Counter[str] = Counter()
        self.odometry_stats: OdometryStats | None = None
        self.agreement: dict[str, Any] | None = None
        self.matcher = ""
        self.command_timing: CommandTiming | None = None

    # --- topics and the extrinsic -------------------------------------------------------------
    def choose_topics(self) -> None:
        bag, opts = self.bag, self.options
        if bag.message_count == 0:
            raise BagError(f"{bag.path}: the bag is empty (no messages)")
        self.scan_choice = choose_scan_topic(bag, opts.scan_topic)
        self.cmd_choice = choose_command_topic(bag, opts.cmd_topic)
        self.pose_choice = choose_pose_topic(bag, opts.pose_topic) if opts.pose_topic else None
        self.odom_choice = None if opts.pose_topic else choose_odometry_topic(bag)
        if self.scan_choice is None and self.pose_choice is None and self.odom_choice is None:
            listing = ", ".join(f"{t.name} ({t.msgtype})" for t in bag.topics.values())
            raise BagError(
                f"{bag.path}: no lidar topic (sensor_msgs/PointCloud2, velodyne_msgs/VelodyneScan or "
                f"sensor_msgs/LaserScan) to run odometry on; the bag has {listing}; to use an existing "
                "localization name it with --pose-topic"
            )
        self._choose_source()
        for role, choice in (("scans", self.scan_choice), ("commands", self.cmd_choice)):
            if choice is not None and choice.others and not choice.by_motion:
                self.notes.append(choice.note(role))
        self.clocks = choose_clocks(bag, self.timed_topics(), opts.clock)
        self.notes.append(f"trajectory: {self.source.source}, {self.source.reason}")
        for name, clock in self.clocks.items():
            if opts.clock == "auto" and clock.clock == "receive" and name in bag.topics and _has_header(bag, name):
                self.notes.append(
                    f"{name}: {clock.reason}: its messages are timed by when the bag received them "
                    "(--clock header keeps the stamps)"
                )
        if self.cmd_choice is None:
            self.notes.append(
                "no velocity command topic (geometry_msgs/Twist or TwistStamped): no motion primitives can be cut; "
                "name one with --cmd-topic"
            )
        elif self.cmd_choice.topic.msgtype == ODOMETRY:
            self.notes.append(
                f"commands are the measured twist of {self.cmd_choice.topic.name} (nav_msgs/Odometry), not commands "
                "sent: the motion primitives pair measured velocities with the motion"
            )
        if opts.extrinsic is not None:
            values = np.asarray(opts.extrinsic, dtype=float)
            if values.shape != (6,) or not np.all(np.isfinite(values)):
                raise InputError("--extrinsic needs six finite numbers: x y z roll pitch yaw")
            self.extrinsic = se3_from_xyz_rpy(values[:3], values[3:])
            self.extrinsic_source = "--extrinsic"
        else:
            self.mounting = read_mounting(bag)

    def _choose_source(self) -> None:
        """The trajectory's source; the wheel odometry taken as it is becomes the given localization."""
        scans, odom = self.scan_choice, self.odom_choice
        self.source = choose_source(
            self.options.localization,
            scans.topic.name if scans else None,
            scans is not None and scans.topic.msgtype == LASER_SCAN,
            odom.topic.name if odom else None,
            self.options.pose_topic,
        )
        if self.source.source == "wheel-odometry":
            self.pose_choice = odom

    def command_candidates(self) -> list[TopicInfo]:
        """The command topics to read: the chosen one, or all where the motion is to decide."""
        if self.cmd_choice is None:
            return []
        if not self.cmd_choice.by_motion:
            return [self.cmd_choice.topic]
        return [self.cmd_choice.topic, *(self.bag.topics[name] for name in self.cmd_choice.others)]

    def timed_topics(self) -> list[TopicInfo]:
        chosen = [c.topic for c in (self.scan_choice, self.pose_choice, self.odom_choice) if c is not None]
        chosen = list({t.name: t for t in chosen}.values())
        return [*chosen, *self.command_candidates()]

    def clock_of(self, topic: str) -> str:
        return self.clocks[topic].clock if topic in self.clocks else "receive"

    def decide_commands(self, small: SeriesCollector, trajectory: Trajectory) -> Commands | None:
        """The commands that drove the robot, as its base ran them (held or timed out, judged from the motion):
        the chosen topic's, or of several candidates the one whose commands best explain the motion (noted
        with the residuals)."""
        if self.cmd_choice is None:
            return None
        topic = self.cmd_choice.topic.name
        if self.cmd_choice.by_motion:
            scores = {
                t.name: _unexplained_motion(self._as_run(small.commands(t.name), trajectory).executed, trajectory)
                for t in self.command_candidates()
            }
            ranked = sorted(scores, key=lambda name: (scores[name], name))
            topic = ranked[0]
            shares = ", ".join(f"{name} {scores[name]:.2f}" for name in ranked)
            self.cmd_choice = TopicChoice(
                self.bag.topics[topic],
                tuple(ranked[1:]),
                "--cmd-topic",
                f"whose commands best explain the motion (share of the motion left unexplained: {shares})",
            )
            self.notes.append(self.cmd_choice.note("commands"))
        self.command_timing = self._as_run(small.commands(topic), trajectory)
        if self.command_timing.silences or self.command_timing.stops_added:
            self.notes.append(self.command_timing.note(topic))
        return self.command_timing.executed

    def _as_run(self, commands: Commands | None, trajectory: Trajectory) -> CommandTiming:
        assert commands is not None
        return decide_command_timing(commands, trajectory, self.options.command_timeout)

    def resolve_extrinsic(self, sensor_frame: str) -> FloatArray:
        """base_T_sensor, fixed at the first scan (whose frame names the sensor)."""
        if self.extrinsic is None:
            found = self.mounting.extrinsic(self.options.base_frame, sensor_frame) if sensor_frame else None
            if found is not None:
                self.extrinsic, self.extrinsic_source = found
            else:
                self.extrinsic, self.extrinsic_source = np.eye(4), "assumed identity"
                self.notes.append(
                    f"no {self.options.base_frame} -> {sensor_frame or '(unnamed frame)'} transform in /tf_static or "
                    f"/tf: the sensor is taken to sit at {self.options.base_frame}, facing forward; give --extrinsic "
                    "x y z roll pitch yaw if it does not"
                )
        return self.extrinsic

    # --- the run --------------------------------------------------------------------------------
    def run(self) -> ExtractResult:
        self.choose_topics()
        opts = self.options
        small = SeriesCollector(
            self.command_candidates(),
            self.pose_choice.topic if self.pose_choice else None,
            {name: clock.clock for name, clock in self.clocks.items()},
        )
        given: Trajectory | None = None
        alongside = small.names
        if self.pose_choice is not None:
            # A given localization must be known before scans can be placed on the map: read it first.
            small.read_all(self.bag)
            pose_t, pose_m = small.pose_series()
            if len(pose_t) < 2:
                raise BagError(f"{self.pose_choice.topic.name}: {len(pose_t)} pose(s); a trajectory needs two")
            given = planar(pose_t, pose_m)
            alongside = []
        else:
            self._read_wheel_odometry()
        passed = self._scan_pass(small, alongside, given)
        base_t_sensor = self.extrinsic if self.extrinsic is not None else np.eye(4)
        if given is None:
            assert passed is not None and passed.registered_t is not None and passed.registered_poses is not None
            base = sensor_to_base(passed.registered_poses, base_t_sensor)
            trajectory = smooth(planar(passed.registered_t, base), opts.smooth)
            sensor_t, sensor_poses = passed.registered_t, sensor_in_map(passed.registered_poses, base_t_sensor)
        else:
            trajectory, base = given, small.pose_series()[1]
            sensor_t, sensor_poses = given.t, base_to_sensor(base, base_t_sensor)
            if passed is None:
                self.notes.append("no lidar topic: no map is made; the trajectory is the given localization")
        mapper = passed.mapper if passed is not None else None
        grid = mapper.grid() if mapper is not None and mapper.keyframes else None

        start = time.perf_counter()
        commands = self.decide_commands(small, trajectory)
        self._cross_check(trajectory, commands)
        primitives, mp_stats = None, None
        if commands is not None:
            self._check_overlap(commands, trajectory)
            primitives, mp_stats = extract_primitives(
                trajectory, commands, opts.primitives, source=str(self.bag.path), pitch=pitch_of(base)
            )
        self.timer.add("primitives", start)
        limits = learn_limits(trajectory, None if self.commands_measured else commands)
        if commands is None or self.commands_measured:
            self.notes.append(
                "without commands sent, this log shows how the robot moved (the trajectory, and in summary.json the "
                "top speeds it held), not how it responds to commands: no degradation can be judged from it"
            )
        speeds, truth = read_joint_states_and_truth(self.bag, "header" if opts.clock == "auto" else opts.clock)
        summary = self._summary(trajectory, grid, mapper, commands, primitives, mp_stats, base_t_sensor)
        if limits is not None:
            summary["limits"] = limits.to_dict()
        return ExtractResult(
            self.bag.path,
            trajectory,
            with_attitude(trajectory, base),
            sensor_t,
            sensor_poses,
            grid,
            commands,
            primitives,
            summary,
            self.notes,
            SideData(commands, speeds, truth),
            limits,
        )

    def _read_wheel_odometry(self) -> None:
        """The wheel odometry's trajectory, for the lidar's prior (fused) and to compare the lidar with."""
        if self.odom_choice is None:
            return
        topic = self.odom_choice.topic
        t, poses = read_poses(self.bag, topic, self.clock_of(topic.name))
        if len(t) >= 2:
            self.wheel_odometry = planar(t, poses)

    def _cross_check(self, trajectory: Trajectory, commands: Commands | None) -> None:
        """What the wheel odometry says of the lidar's trajectory, and the motion of an assumed mounting."""
        if self.wheel_odometry is not None and self.source.source in ("kiss-icp", "fused"):
            found = agreement(trajectory, self.wheel_odometry)
            if found is not None:
                self.agreement = found.to_dict()
                self.notes.append(found.note(self.source.source))
        if self.extrinsic_source == "assumed identity" and self.source.source in ("kiss-icp", "fused"):
            self.notes.extend(
                mounting_notes(trajectory, commands, "assumed mounting (the lidar at the base, facing forward)")
            )

    def _make_odometry(self, planar_scans: bool, base_t_sensor: FloatArray) -> LidarOdometry | PlanarOdometry:
        """The lidar odometry of the chosen source, once the first scan has named the sensor."""
        prior = self.wheel_odometry if self.source.source == "fused" else None
        if planar_scans:
            return PlanarOdometry(self.options.planar, base_t_sensor, prior)
        return LidarOdometry(self.options.odometry, prior, base_t_sensor)

    @property
    def commands_measured(self) -> bool:
        """Whether the "commands" are an odometry's own measured twist (named with --cmd-topic), not commands sent."""
        return self.cmd_choice is not None and self.cmd_choice.topic.msgtype == ODOMETRY

    def _scan_pass(self, small: SeriesCollector, alongside: list[str], given: Trajectory | None) -> _ScanPass | None:
        """Stream the scans (and the small topics alongside): odometry unless a trajectory is given, and the map."""
        if self.scan_choice is None:
            return None
        opts = self.options
        topic_name, total = self.scan_choice.topic.name, self.scan_choice.topic.count
        decode = scan_decoder(self.scan_choice.topic.msgtype)
        planar = self.scan_choice.topic.msgtype == LASER_SCAN
        odometry: LidarOdometry | PlanarOdometry | None = None
        mapper: OccupancyMapper | None = None
        times: list[float] = []
        poses: list[FloatArray] = []
        previous: float | None = None
        index = 0
        tick = time.perf_counter()
        with task(f"extract {topic_name}", total) as advance:
            for topic, receive, msg in self.bag.messages([topic_name, *alongside]):
                if topic != topic_name:
                    small.take(topic, receive, msg)
                    continue
                scan: Scan = decode(msg, message_time(msg, receive, self.clock_of(topic)))
                if previous is not None and scan.stamp <= previous:
                    self.counts["late_scans"] += 1  # stamped at or before the scan received before it
                    continue
                previous, index = scan.stamp, index + 1
                self.counts["points_dropped"] += scan.dropped
                self.counts["points"] += len(scan)
                tick = self.timer.add("read", tick)
                base_t_sensor = self.resolve_extrinsic(scan.frame_id)
                if mapper is None:
                    # A planar lidar sees no floor: its points are all obstacles, none is left out as floor.
                    ground = Ground(base_t_sensor, 0.0) if planar else estimate_ground(scan.points, base_t_sensor)
                    mapper = OccupancyMapper(ground, opts.map, planar=planar)
                    odometry = self._make_odometry(planar, base_t_sensor) if given is None else None
                if odometry is not None:
                    registered = odometry.register(scan, None if planar else mapper.ground)
                    tick = self.timer.add("odometry", tick)
                    if registered is None:
                        continue
                    times.append(registered.t)
                    poses.append(registered.pose)
                    base_se3 = sensor_to_base(registered.pose, base_t_sensor)
                    base = se3_to_se2(base_se3)
                    if mapper.wants(base):
                        # The full pose only where odometry follows the ground (else its tilt drifts).
                        full = base_se3 if opts.odometry.follow_ground and not planar else None
                        mapper.add(base, odometry.deskewed(scan), full)
                else:
                    assert given is not None
                    t_mid = 0.5 * (scan.start + scan.end)
                    base = given.interpolate(np.array([t_mid]))[0]
                    if given.t[0] <= t_mid <= given.t[-1] and mapper.wants(base):
                        mapper.add(base, scan.points)
                tick = self.timer.add("map", tick)
                advance(1, rate=f"{index / max(sum(self.timer.seconds.values()), 1e-9):.1f} scans/s")
        self.counts["scans"] = index
        if given is None:
            self._odometry_notes(odometry.stats if odometry else OdometryStats(), index, topic_name, planar)
            if isinstance(odometry, PlanarOdometry):
                self.matcher = odometry.matcher_name
        if self.counts["points_dropped"]:
            self.notes.append(f"{self.counts['points_dropped']} NaN or infinite points dropped")
        if self.counts["late_scans"]:
            self.notes.append(
                f"{topic_name}: {self.counts['late_scans']} scans skipped: stamped at or before the scan received "
                "before them (they arrived late, out of order, or repeat a stamp)"
            )
        if given is not None:
            return _ScanPass(None, None, mapper)
        return _ScanPass(np.asarray(times), np.stack(poses), mapper)

    def _odometry_notes(self, stats: OdometryStats, read: int, topic: str, planar_scans: bool) -> None:
        self.odometry_stats = stats
        least = MIN_BEAMS if planar_scans else MIN_POINTS
        if stats.scans < 2:
            late = self.counts["late_scans"]
            why = (
                f"; {late} more were stamped at or before the scan before them: their header stamps look frozen "
                "(try --clock receive)"
                if late
                else ""
            )
            raise BagError(
                f"{topic}: {read} scan(s), {stats.scans} usable; lidar odometry needs at least two "
                f"(scans with fewer than {least} points in range are skipped){why}"
            )
        for reason, what in (
            ("equal_times", "all their points share one time"),
            ("no_time_field", "they have no per-point time field"),
            ("implausible_times", "their point times span more than a second"),
        ):
            n = getattr(stats, reason)
            if n:
                self.notes.append(f"{n} of {stats.scans} scans registered without deskewing: {what}")
        if stats.too_few_points:
            self.notes.append(f"{stats.too_few_points} scans skipped: fewer than {least} points in range")

    def _check_overlap(self, commands: Commands, trajectory: Trajectory) -> None:
        if len(commands) == 0:
            return
        lo, hi = max(commands.t[0], trajectory.t[0]), min(commands.t[-1], trajectory.t[-1])
        if hi <= lo:
            self.notes.append(
                f"the commands ({commands.t[0]:.3f} to {commands.t[-1]:.3f} s) and the trajectory "
                f"({trajectory.t[0]:.3f} to {trajectory.t[-1]:.3f} s) do not overlap in time, so no motion "
                "primitives were cut; if the header stamps are on another clock, try --clock receive"
            )

    def _summary(
        self,
        trajectory: Trajectory,
        grid: OccupancyGrid | None,
        mapper: OccupancyMapper | None,
        commands: Commands | None,
        primitives: list[MotionPrimitive] | None,
        mp_stats: ExtractStats | None,
        base_t_sensor: FloatArray,
    ) -> dict[str, Any]:
        """``summary.json``'s body: a section per stage that ran."""
        opts = self.options
        xyz, quat = se3_to_translation_quaternion(base_t_sensor)
        summary: dict[str, Any] = {
            "bag": str(Path(self.bag.path).resolve()),
            "storage": self.bag.storage,
            "bag_duration": self.bag.duration,
            "topics": self._topics_doc(),
            "clock": opts.clock,
            "clocks": {name: clock.to_dict() for name, clock in self.clocks.items()},
            "localization": self.source.source,
            "localization_choice": self._localization_doc(),
            "smooth_seconds": 0.0 if self.pose_choice else opts.smooth,
            "extrinsic": {"source": self.extrinsic_source or "assumed identity", "xyz": xyz, "quaternion_xyzw": quat},
            "trajectory": _trajectory_doc(trajectory),
            "scans": self._scans_doc(),
            "points_dropped_nonfinite": self.counts["points_dropped"],
        }
        if self.odometry_stats is not None:
            summary["odometry"] = _odometry_doc(opts.odometry)
        if grid is not None:
            summary["map"] = _map_doc(grid, mapper, opts.map)
        if commands is not None:
            summary["commands"] = self._commands_doc(commands)
        if primitives is not None and mp_stats is not None:
            summary["primitives"] = _primitives_doc(primitives, mp_stats, opts.primitives)
        summary["timings"] = {k: round(v, 6) for k, v in sorted(self.timer.seconds.items())}
        summary["notes"] = self.notes
        summary["mplog_version"] = __version__
        return summary

    def _localization_doc(self) -> dict[str, Any]:
        """Which source and why, the wheel odometry's topic, the planar matcher, and how lidar and odometry agree."""
        doc: dict[str, Any] = self.source.to_dict()
        doc["odometry_topic"] = self.odom_choice.topic.name if self.odom_choice else None
        if self.matcher:
            doc["planar_matcher"] = self.matcher
        doc["against_wheel_odometry"] = self.agreement
        return doc

    def _topics_doc(self) -> dict[str, Any]:
        return {
            role: None if c is None else {"name": c.topic.name, "type": c.topic.msgtype, "messages": c.topic.count}
            for role, c in (("scans", self.scan_choice), ("commands", self.cmd_choice), ("poses", self.pose_choice))
        }

    def _scans_doc(self) -> dict[str, Any]:
        """Scans read, and with lidar odometry what registering them took and left out."""
        doc: dict[str, Any] = {
            "read": self.counts["scans"],
            "points": self.counts["points"],
            "late_skipped": self.counts["late_scans"],
        }
        s = self.odometry_stats
        if s is not None:
            doc.update(
                registered=s.scans,
                register_seconds=round(s.register_seconds, 6),
                deskewed=s.deskewed,
                not_deskewed={
                    "no_time_field": s.no_time_field,
                    "equal_times": s.equal_times,
                    "implausible_times": s.implausible_times,
                },
                skipped_too_few_points=s.too_few_points,
                ground_followed=s.ground_followed,
                ground_seconds=round(s.ground_seconds, 6),
            )
        return doc

    def _commands_doc(self, commands: Commands) -> dict[str, Any]:
        timing = self.command_timing
        stops = timing.stops_added if timing is not None else 0
        return {
            "messages": len(commands) - stops,
            "start": float(commands.t[0]) if len(commands) else None,
            "timeout": self.options.command_timeout,
            "stops_added": stops,
            "timing": timing.to_dict() if timing is not None else None,
            "kind": "measured twist" if self.commands_measured else "sent",
            "chosen_because": self.cmd_choice.reason if self.cmd_choice else "",
        }


def _trajectory_doc(trajectory: Trajectory) -> dict[str, Any]:
    return {
        "poses": len(trajectory),
        "start_pose": [round(float(v), 6) for v in trajectory.poses[0]],
        "start": float(trajectory.t[0]),
        "end": float(trajectory.t[-1]),
        "duration": trajectory.duration,
        "path_length": trajectory.path_length(),
    }


def _odometry_doc(config: OdometryConfig) -> dict[str, Any]:
    return {
        "ground_clearance": config.ground_clearance,
        "voxel_size": config.voxel_size,
        "max_range": config.max_range,
        "min_range": config.min_range,
        "deskew": config.deskew,
        "follow_ground": config.follow_ground,
    }


def _map_doc(grid: OccupancyGrid, mapper: OccupancyMapper | None, config: MapConfig) -> dict[str, Any]:
    return {
        "resolution": grid.resolution,
        "rows": grid.shape[0],
        "cols": grid.shape[1],
        "origin": list(grid.origin),
        "occupied_cells": int(np.count_nonzero(grid.data == 100)),
        "free_cells": int(np.count_nonzero(grid.data == 0)),
        "keyframes": mapper.keyframes if mapper else 0,
        "floor_z": mapper.ground.floor_z if mapper else None,
        "min_height": config.min_height,
        "max_height": config.max_height,
    }


def _primitives_doc(primitives: list[MotionPrimitive], stats: ExtractStats, config: ExtractConfig) -> dict[str, Any]:
    return {
        "count": len(primitives),
        "duration": config.duration,
        "samples": config.samples,
        "motion_runs": stats.runs,
        "moving_seconds": stats.moving_seconds,
        "windows": stats.windows,
        "dropped": dict(stats.dropped),
        "remainder_seconds": stats.remainder_seconds,
        "pose_gap_limit": stats.pose_gap_limit,
        "per_10_seconds_moving": 10.0 * len(primitives) / stats.moving_seconds if stats.moving_seconds else 0.0,
    }


def extract(bag_path: str | Path, options: ExtractOptions | None = None) -> ExtractResult:
    """Run the pipeline over a bag (nothing is written)."""
    start = time.perf_counter()
    with open_bag(bag_path) as bag:
        result = _Extraction(bag, options or ExtractOptions()).run()
    result.summary["timings"]["total_extract"] = round(time.perf_counter() - start, 6)
    return result


def _refuse_overwriting_input(bag_path: Path, output: Path) -> None:
    """The input bag is never written: not overwritten by an output, nor its rosbag2 folder written into."""
    bag = Path(bag_path).resolve()
    out = output.resolve()
    inside_bag_folder = bag.is_dir() and (out == bag or bag in out.parents)
    if (
        inside_bag_folder
        or bag in {out / name for name in OUTPUT_NAMES}
        or resolve_bag_path(bag).resolve() in {out / name for name in OUTPUT_NAMES}
    ):
        raise InputError(f"--output {output} would overwrite or write into the input bag {bag_path}; choose another")


def adopt_robot(result: ExtractResult, robot: Robot) -> Robot:
    """The robot this log's outputs are for: ``robot`` with the caps the log showed (``robot.toml``, the library's
    robot). Says in the notes and the summary where the robot was assumed and what the log capped."""
    adopted = result.limits.robot(robot) if result.limits is not None else robot
    if robot.assumed:
        result.notes.append(
            f"ROBOT ASSUMED: {robot.assumed}; name the robot with --robot (a built-in, a .toml file "
            "or DRIVE:KEY=VALUE,...) for its footprint, wheels and limits"
        )
    if result.limits is not None and adopted is not robot:
        result.notes.append(
            f"the log caps the robot below its description ({robot.name}: {robot.max_linear_speed:g} m/s, "
            f"{robot.max_angular_speed:g} rad/s): "
            + "; ".join(sentence[0].lower() + sentence[1:] for sentence in result.limits.sentences())
            + f"; robot.toml and the library use {adopted.max_linear_speed:.2f} m/s and "
            f"{adopted.max_angular_speed:.2f} rad/s"
        )
    result.summary["robot"] = {
        "name": robot.name,
        "source": robot.source,
        "assumed": robot.assumed or None,
        "max_linear_speed": adopted.max_linear_speed,
        "max_angular_speed": adopted.max_angular_speed,
        "limits_from_log": adopted is not robot,
    }
    return adopted


def learn_library(
    result: ExtractResult, output: str | Path, settings: ClusterSettings | None = None, robot: Robot | None = None
) -> Library | None:
    """The library clustered from the extracted primitives (None without any), with ``output``'s
    ``primitives.json`` as its source, as ``mplog cluster`` on that file would make it."""
    if not result.primitives:
        return None
    source = source_record(Path(output) / "primitives.json", result.primitives, _primitive_metadata(result))
    return build_library(result.primitives, settings, robot, [source])


def write_outputs(
    result: ExtractResult, output: str | Path, library: Library | None = None, robot: Robot | None = None
) -> list[Path]:
    """Write every output (and ``library.json`` when a library is given, ``robot.toml`` when a robot is, as
    ``adopt_robot`` made it) into ``output``, replacing the previous run's files together."""
    output = Path(output)
    _refuse_overwriting_input(result.bag, output)
    start = time.perf_counter()
    t = result.trajectory
    with staged_outputs(output, OUTPUT_NAMES) as stage:
        write_tum(
            stage / "trajectory.tum",
            t.t,
            result.base_poses,
            comment=f"mplog {__version__}: base_link trajectory of {result.bag.name} (map = base_link at start; "
            "x, y, yaw smoothed, height, roll and pitch following the ground)",
        )
        write_tum(
            stage / "trajectory_sensor.tum",
            result.sensor_t,
            result.sensor_poses,
            comment=f"mplog {__version__}: 6-DoF sensor trajectory of {result.bag.name} in the same map frame (raw)",
        )
        if result.grid is not None:
            save_map(stage / "map.yaml", result.grid)
        if result.primitives is not None:
            save_primitives(stage / "primitives.json", result.primitives, _primitive_metadata(result))
        if library is not None:
            library.save(stage / "library.json")
        if robot is not None:
            note = f"# ASSUMED, not named: {robot.assumed}\n" if robot.assumed else ""
            (stage / "robot.toml").write_text(
                f"# mplog {__version__}: the robot of {result.bag.name}, from {robot.source or 'its description'}\n"
                + note
                + robot.to_toml()
            )
        write_results_mcap(stage / "results.mcap", t, result.sensor_t, result.sensor_poses, result.grid)
        write_side_files(stage, result.side)
        result.summary["timings"]["write"] = round(time.perf_counter() - start, 6)
        write_document(stage / "summary.json", "extract_summary", SUMMARY_FORMAT_VERSION, result.summary)
        written = sorted(p.name for p in stage.iterdir())
    return [output / name for name in written]


def _primitive_metadata(result: ExtractResult) -> dict[str, Any]:
    s = result.summary
    return {
        "bag": str(Path(result.bag).resolve()),
        "commands_topic": s["topics"]["commands"],
        "localization": s["localization"],
        "duration": s.get("primitives", {}).get("duration"),
        "samples": s.get("primitives", {}).get("samples"),
        "mplog_version": __version__,
    }


def _has_header(bag: Bag, topic: str) -> bool:
    return bag.topics[topic].msgtype != TWIST


def _unexplained_motion(commands: Commands, trajectory: Trajectory) -> float:
    """How much of the motion a command stream leaves unexplained: the mean squared difference between
    the commanded and the travelled forward speed and yaw rate, each over the travelled one's mean square
    (0 explains it all; commands that never moved the robot give about 1)."""
    t = trajectory.t
    if len(t) < 3 or len(commands) == 0:
        return float("inf")
    dt = np.diff(t)
    mid = 0.5 * (t[1:] + t[:-1])
    yaw = np.unwrap(trajectory.poses[:, 2])
    step = np.diff(trajectory.poses[:, :2], axis=0)
    heading = 0.5 * (yaw[1:] + yaw[:-1])
    v = (step[:, 0] * np.cos(heading) + step[:, 1] * np.sin(heading)) / dt
    w = np.diff(yaw) / dt
    held = commands.at(mid)
    score = 0.0
    for measured, commanded in ((v, held[:, 0]), (w, held[:, 1])):
        power = float(np.mean(measured**2))
        if power > 1e-6:
            score += float(np.mean((commanded - measured) ** 2)) / power
    return score
