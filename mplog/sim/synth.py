"""Log synthesis: drive the DART robot in a world and write the bag a real robot would have recorded.

One scan period (0.1 s) at a time, the driver (scripted teleop, or a command file) sets the twist at
20 Hz from the pose the simulator reports, the simulator moves the robot, the simulated VLP-16 fires its
revolution from the poses of that period, and every message of the period goes to the bag writer in time
order. Nothing accumulates but the simulator's own record, so a long bag at full resolution (``mplog bench synth``
prints a bag's size) streams through in constant memory.

Bag contents (``TOPICS``; every header stamp equals the message's bag timestamp):

- ``/cmd_vel`` geometry_msgs/msg/Twist at 20 Hz (TwistStamped, frame ``base_link``, with ``stamped``);
- ``/velodyne_points`` sensor_msgs/msg/PointCloud2 at 10 Hz, frame ``velodyne``, stamped at the scan
  start, fields ``x y z intensity ring time`` as the velodyne driver writes them (``mplog.sim.lidar``);
- ``/ground_truth`` nav_msgs/msg/Odometry at 50 Hz: base_link in ``map`` (the world frame) with its
  twist in base_link;
- ``/joint_states`` sensor_msgs/msg/JointState at 50 Hz: the four wheels' actual angle and speed;
- ``/mplog/wheel_commands`` sensor_msgs/msg/JointState at 50 Hz: the wheel speeds the robot's own
  controller commanded (what a capped or soft wheel fails to deliver);
- ``/tf_static`` tf2_msgs/msg/TFMessage, latched: base_link -> velodyne;
- ``/mplog/truth`` std_msgs/msg/String, latched: a versioned JSON document (``mplog.truth``) with the
  world, the robot, the faults, the seed, the driver, the lidar settings, the log's habits and the
  mplog version.

``habits`` (``mplog.sim.habits``) make the log behave like a real robot's where asked: dropouts, dropped
scans, jittered, offset or frozen stamps, joystick commands, a twist_mux, an IMU.

Time in the bag starts at ``START_NS`` (a fixed instant, so the same arguments give the same bytes, and
far from zero, which ROS tools read as "no stamp"); inside, time is seconds since the start.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from mplog.errors import InputError
from mplog.geometry import FloatArray, se3_interpolate
from mplog.io.bag_writer import BagWriter
from mplog.io.jsonfile import dumps_document
from mplog.robot import Robot
from mplog.sim.dart_robot import SkidSteerSim
from mplog.sim.faults import Faults
from mplog.sim.habits import (
    MUX_INPUT,
    MUX_OUTPUT,
    MUX_OVERRIDDEN,
    MUX_OVERRIDDEN_COMMAND,
    Imu,
    LogHabits,
    dropout_keep,
    joystick_times,
)
from mplog.sim.lidar import Vlp16
from mplog.sim.record import SimRecord
from mplog.sim.teleop import Driver, ScriptedCommands, ScriptedTeleop
from mplog.timeseries import Commands
from mplog.world import World

START_NS = 1_700_000_000 * 1_000_000_000
"""Bag time of the simulation's t = 0 (2023-11-14T22:13:20Z)."""
CMD_RATE = 20.0
STATE_RATE = 50.0
"""Rate of /ground_truth, /joint_states and /mplog/wheel_commands."""

CMD_VEL = "/cmd_vel"
POINTS = "/velodyne_points"
GROUND_TRUTH = "/ground_truth"
JOINT_STATES = "/joint_states"
WHEEL_COMMANDS = "/mplog/wheel_commands"
TF_STATIC = "/tf_static"
TRUTH = "/mplog/truth"
IMU = "/imu/data"
WHEEL_JOINTS = ("front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel")
"""Jackal's wheel joint names, in the simulator's wheel order fl fr rl rr."""
MAP_FRAME, BASE_FRAME, LIDAR_FRAME = "map", "base_link", "velodyne"


@dataclass(frozen=True)
class SynthSettings:
    """Everything a synthesized log depends on; the same settings give the same bag."""

    world: World
    robot: Robot
    duration: float
    seed: int = 0
    faults: Faults = field(default_factory=Faults)
    commands: Commands | None = None
    """A command script to replay; None lets the scripted teleop drive."""
    commands_source: str = ""
    """Where the script came from (recorded in the truth document)."""
    lidar: Vlp16 = field(default_factory=Vlp16)
    stamped: bool = False
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    habits: LogHabits = field(default_factory=LogHabits)

    def __post_init__(self) -> None:
        if self.seed < 0:
            raise InputError(f"seed {self.seed} is negative; give a seed of 0 or more")
        if not (np.isfinite(self.duration) and self.duration >= self.lidar.period):
            raise InputError(f"duration {self.duration} s is too short: give at least one scan ({self.lidar.period} s)")
        self.faults.check_run_length(self.duration, "the log")
        if self.stamped and (self.habits.joystick or self.habits.twist_mux):
            raise InputError("--stamped: joystick and twist_mux commands are unstamped Twist; leave out --stamped")
        types = self.topics()
        stamped = tuple(
            t for t in (CMD_VEL, POINTS, JOINT_STATES, IMU) if t in types and types[t] != "geometry_msgs/msg/Twist"
        )
        self.habits.check_topics(stamped)

    def topics(self) -> dict[str, str]:
        """Topic names and message types of the bag."""
        twist = "geometry_msgs/msg/Twist"
        if self.habits.twist_mux:
            commands = {MUX_INPUT: twist, MUX_OVERRIDDEN: twist, MUX_OUTPUT: twist}
        else:
            commands = {CMD_VEL: "geometry_msgs/msg/TwistStamped" if self.stamped else twist}
        return {
            TRUTH: "std_msgs/msg/String",
            TF_STATIC: "tf2_msgs/msg/TFMessage",
            **commands,
            POINTS: "sensor_msgs/msg/PointCloud2",
            GROUND_TRUTH: "nav_msgs/msg/Odometry",
            JOINT_STATES: "sensor_msgs/msg/JointState",
            WHEEL_COMMANDS: "sensor_msgs/msg/JointState",
            **({IMU: "sensor_msgs/msg/Imu"} if self.habits.imu else {}),
        }

    def truth(self) -> dict[str, Any]:
        """The body of the ``mplog.truth`` document the bag carries."""
        lidar = self.lidar
        return {
            "world": self.world.to_dict(),
            "robot": self.robot.to_dict(),
            "faults": self.faults.to_dict(),
            "faults_summary": self.faults.describe(),
            "seed": self.seed,
            "duration": self.duration,
            "start": list(self.start),
            "driver": "commands" if self.commands is not None else "teleop",
            "commands_source": self.commands_source,
            "lidar": {
                "model": "VLP-16",
                "azimuth_step_deg": lidar.azimuth_step_deg,
                "rotation_hz": lidar.rotation_hz,
                "max_range": lidar.max_range,
                "min_range": lidar.min_range,
                "range_noise": lidar.range_noise,
            },
            "frames": {"world": MAP_FRAME, "base": BASE_FRAME, "lidar": LIDAR_FRAME},
            "start_ns": START_NS,
            **({} if self.habits.is_clean else {"habits": self.habits.to_dict()}),
        }


@dataclass
class SynthSummary:
    """What a synthesis wrote and how long its parts took (wall seconds)."""

    output: Path
    format: str
    duration: float
    counts: dict[str, int]
    size_bytes: int
    wall_time: float
    timings: dict[str, float]
    """Wall seconds in ``sim`` (DART), ``driver`` (teleop), ``lidar`` (ray casting) and ``write``
    (building, serialising and writing messages)."""
    collision_samples: int
    path_length: float

    @property
    def real_time_factor(self) -> float:
        return self.duration / self.wall_time if self.wall_time > 0 else float("inf")

    def describe(self) -> str:
        """One line for people: what was written, how big, how fast."""
        counts = ", ".join(f"{topic} {n}" for topic, n in self.counts.items())
        hits = f"{self.collision_samples} collision samples" if self.collision_samples else "no collision"
        return (
            f"wrote {self.output} ({self.format}, {self.size_bytes / 1e6:.1f} MB): {self.duration:g} s simulated in "
            f"{self.wall_time:.1f} s ({self.real_time_factor:.2f}x real time); messages: {counts}; "
            f"path {self.path_length:.1f} m, {hits}"
        )


def bag_ns(t: float) -> int:
    """Bag time (int64 ns) of a simulation time in seconds."""
    return START_NS + round(t * 1e9)


def synthesize(
    settings: SynthSettings,
    output: str | Path,
    fmt: str | None = None,
    on_progress: Callable[[float], None] | None = None,
    custom_data: dict[str, str] | None = None,
) -> SynthSummary:
    """Simulate ``settings`` and write the bag to ``output`` (format from ``fmt`` or the suffix); ``custom_data``
    goes into a rosbag2 bag's metadata (``BagWriter``)."""
    wall_start = time.perf_counter()
    timings = {"sim": 0.0, "driver": 0.0, "lidar": 0.0, "write": 0.0}
    s = settings
    # A third stream for the habits, so a clean log's draws stay what they always were.
    teleop_seed, lidar_seed, habits_seed = np.random.SeedSequence(s.seed).spawn(3)
    driver: Driver = (
        ScriptedCommands(s.commands) if s.commands is not None else ScriptedTeleop(s.world, s.robot, seed=teleop_seed)
    )
    lidar_rng = np.random.default_rng(lidar_seed)
    habits_rng = np.random.default_rng(habits_seed)
    stamps = _Stamps(s, habits_rng)
    imu = Imu(habits_rng) if s.habits.imu else None
    sim = SkidSteerSim(s.robot, s.world, s.faults, start=s.start)
    extrinsic = s.robot.lidar_extrinsic
    period = s.lidar.period
    states_per_scan = round(period * STATE_RATE)
    scans = int(np.floor(s.duration / period + 1e-9))
    path_length = 0.0
    output = Path(output)
    with BagWriter(output, fmt, custom_data) as bag:
        for topic, msgtype in s.topics().items():
            bag.add_topic(topic, msgtype, latched=topic in (TF_STATIC, TRUTH))
        _write_latched(bag, s, extrinsic)
        drive = _Drive(sim, driver, StateWindow(sim.record), s.habits.joystick, habits_rng, timings)
        states = drive.states
        for k in range(scans):
            t0 = k * period
            commands = drive.period(t0, period)
            tic = time.perf_counter()
            points = s.lidar.scan(s.world, lambda tq: states.pose_at(tq) @ extrinsic, t0, lidar_rng)
            if s.habits.lidar_dropout:
                points = points[dropout_keep(points, s.lidar.max_range, habits_rng)]
            kept: np.ndarray | None = points
            if s.habits.scan_drop and habits_rng.random() < s.habits.scan_drop:
                kept = None
            toc = time.perf_counter()
            timings["lidar"] += toc - tic
            t_states = t0 + np.arange(states_per_scan) / STATE_RATE
            path_length += states.path_length(t0, t0 + period)
            _write_period(bag, s, commands, t0, kept, t_states, states, stamps, imu)
            states.forget_before(t0 + period - 2.0 / STATE_RATE)
            timings["write"] += time.perf_counter() - toc
            if on_progress is not None:
                on_progress(period)
    return SynthSummary(
        output=output,
        format=bag.format,
        duration=scans * period,
        counts=bag.counts,
        size_bytes=output.stat().st_size,
        wall_time=time.perf_counter() - wall_start,
        timings=timings,
        collision_samples=drive.collisions,
        path_length=path_length,
    )


@dataclass
class _Drive:
    """The driver and the simulator, one scan period at a time: the commands the driver gave (at ``CMD_RATE``, or
    at a joystick's irregular times) and the collision samples so far; ``timings`` gets the driver's and the
    simulator's seconds."""

    sim: SkidSteerSim
    driver: Driver
    states: StateWindow
    joystick: bool
    rng: np.random.Generator
    timings: dict[str, float]
    held: tuple[float, float] = (0.0, 0.0)
    next_joystick: float = 0.0
    collisions: int = 0

    def period(self, t0: float, period: float) -> list[tuple[float, float, float]]:
        """Drive from ``t0`` for ``period`` seconds; the (t, v, w) commands given in it."""
        commands: list[tuple[float, float, float]] = []
        if self.joystick:
            times, self.next_joystick = joystick_times(t0, t0 + period, self.next_joystick, self.rng)
        else:
            times = [t0 + j / CMD_RATE for j in range(round(period * CMD_RATE))]
        ends = [*times[1:], t0 + period] if times else []
        if not times or times[0] > t0 + 1e-9:  # the last command holds until the next one comes
            self._step(*self.held, (times[0] if times else t0 + period) - t0)
        for t, end in zip(times, ends, strict=True):
            tic = time.perf_counter()
            v, w = self.driver.command(t, self.sim.pose)
            toc = time.perf_counter()
            self._step(v, w, end - t)
            self.timings["driver"] += toc - tic
            self.timings["sim"] += time.perf_counter() - toc
            commands.append((t, v, w))
            self.held = (v, w)
        return commands

    def _step(self, v: float, w: float, seconds: float) -> None:
        chunk = self.sim.step(v, w, seconds)
        self.states.extend(chunk)
        self.collisions += int(chunk.collision[1:].sum())


def _write_latched(bag: BagWriter, s: SynthSettings, extrinsic: FloatArray) -> None:
    m, t_ns = bag.messages, bag_ns(0.0)
    bag.write(TRUTH, t_ns, m.string(dumps_document("truth", 1, s.truth())))
    bag.write(TF_STATIC, t_ns, m.tf_message([m.transform_stamped(t_ns, BASE_FRAME, LIDAR_FRAME, extrinsic)]))


def _write_period(
    bag: BagWriter,
    s: SynthSettings,
    commands: list[tuple[float, float, float]],
    t0: float,
    points: np.ndarray | None,
    t_states: FloatArray,
    states: StateWindow,
    stamps: _Stamps,
    imu: Imu | None,
) -> None:
    """Every message of one scan period, in time order (at a tie: command, states, scan); ``points`` None for a
    dropped scan."""
    m = bag.messages
    out: list[tuple[int, int, str, object]] = []
    for t, v, w in commands:
        ns = bag_ns(t)
        if s.habits.twist_mux:
            out += [(ns, 0, MUX_INPUT, m.twist(v, w)), (ns, 0, MUX_OUTPUT, m.twist(v, w))]
        elif s.stamped:
            out.append((ns, 0, CMD_VEL, m.twist_stamped(stamps.ns(CMD_VEL, t), BASE_FRAME, v, w)))
        else:
            out.append((ns, 0, CMD_VEL, m.twist(v, w)))
    if s.habits.twist_mux:
        out.append((bag_ns(t0 + 0.05), 0, MUX_OVERRIDDEN, m.twist(*MUX_OVERRIDDEN_COMMAND)))
    poses, linear, angular = states.pose_twist_at(t_states)
    angles, speeds, wheel_cmds = states.wheels_at(t_states)
    for i, t in enumerate(t_states):
        ns = bag_ns(t)
        out.append((ns, 1, GROUND_TRUTH, m.odometry(ns, MAP_FRAME, BASE_FRAME, poses[i], linear[i], angular[i])))
        out.append((ns, 2, JOINT_STATES, m.joint_state(stamps.ns(JOINT_STATES, t), WHEEL_JOINTS, angles[i], speeds[i])))
        out.append((ns, 3, WHEEL_COMMANDS, m.joint_state(ns, WHEEL_JOINTS, [], wheel_cmds[i])))
    if imu is not None:
        force, gyro = imu.readings(poses[:, :3, :3], states.acceleration_at(t_states), angular)
        for i, t in enumerate(t_states):
            out.append((bag_ns(t), 3, IMU, m.imu(stamps.ns(IMU, t), BASE_FRAME, force[i], gyro[i])))
    if points is not None:
        out.append((bag_ns(t0), 4, POINTS, m.pointcloud2(stamps.ns(POINTS, t0), LIDAR_FRAME, points)))
    for ns, _, topic, message in sorted(out, key=lambda e: (e[0], e[1])):
        bag.write(topic, ns, message)


class _Stamps:
    """Header stamps as the log's drivers give them: exact, or jittered, offset (the lidar's clock) or frozen."""

    def __init__(self, s: SynthSettings, rng: np.random.Generator) -> None:
        self.habits = s.habits
        self.rng = rng

    def ns(self, topic: str, t: float) -> int:
        h = self.habits
        if topic == h.frozen_stamps:
            return bag_ns(0.0)
        if topic == POINTS:
            t += h.lidar_clock_offset
        if h.stamp_jitter and topic in (POINTS, CMD_VEL, IMU):
            t += float(self.rng.normal(0.0, h.stamp_jitter))
        return bag_ns(t)


class StateWindow:
    """The last few tenths of a second of the simulator's record, with wheel angles integrated from the
    start, for sampling poses, twists and wheel states at any time inside it."""

    def __init__(self, first: SimRecord) -> None:
        self.t = first.t[-1:].copy()
        self.pose = first.pose_se3[-1:].copy()
        self.wheel = first.wheel_actual[-1:].copy()
        self.wheel_cmd = first.wheel_cmd[-1:].copy()
        self.angle = np.zeros((1, 4))

    def extend(self, chunk: SimRecord) -> None:
        """Append a chunk whose first sample is the window's last one."""
        new = chunk.t > self.t[-1] + 1e-12
        t, wheel = chunk.t[new], chunk.wheel_actual[new]
        dt = np.diff(np.concatenate([self.t[-1:], t]))
        mean_speed = 0.5 * (np.concatenate([self.wheel[-1:], wheel[:-1]]) + wheel)
        angle = self.angle[-1] + np.cumsum(mean_speed * dt[:, None], axis=0)
        self.t = np.concatenate([self.t, t])
        self.pose = np.concatenate([self.pose, chunk.pose_se3[new]])
        self.wheel = np.concatenate([self.wheel, wheel])
        self.wheel_cmd = np.concatenate([self.wheel_cmd, chunk.wheel_cmd[new]])
        self.angle = np.concatenate([self.angle, angle])

    def forget_before(self, t: float) -> None:
        keep = self.t >= t - 1e-9
        keep[-1] = True
        self.t, self.pose, self.wheel, self.wheel_cmd, self.angle = (
            a[keep] for a in (self.t, self.pose, self.wheel, self.wheel_cmd, self.angle)
        )

    def pose_at(self, t: FloatArray) -> FloatArray:
        return se3_interpolate(self.t, self.pose, t)

    def acceleration_at(self, t: FloatArray, h: float = 0.02) -> FloatArray:
        """World-frame accelerations (n, 3) of base_link by central second differences."""
        before, now, after = (self.pose_at(t + d)[:, :3, 3] for d in (-h, 0.0, h))
        return (after - 2.0 * now + before) / (h * h)

    def pose_twist_at(self, t: FloatArray, h: float = 0.01) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Poses (n, 4, 4) and body-frame linear and angular velocities (n, 3) by central differences."""
        before, now, after = (self.pose_at(t + d) for d in (-h, 0.0, h))
        span = 2.0 * h
        world_velocity = (after[:, :3, 3] - before[:, :3, 3]) / span
        linear = np.einsum("nji,nj->ni", now[:, :3, :3], world_velocity)
        turn = np.einsum("nji,njk->nik", before[:, :3, :3], after[:, :3, :3])
        angular = Rotation.from_matrix(turn).as_rotvec() / span
        return now, linear, angular

    def wheels_at(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Wheel angles (rad), actual and commanded speeds (rad/s), each (n, 4), at times ``t``."""

        def sample(values: FloatArray) -> FloatArray:
            return np.stack([np.interp(t, self.t, values[:, i]) for i in range(4)], axis=-1)

        return sample(self.angle), sample(self.wheel), sample(self.wheel_cmd)

    def path_length(self, t0: float, t1: float) -> float:
        inside = (self.t >= t0 - 1e-9) & (self.t <= t1 + 1e-9)
        xy = self.pose[inside, :2, 3]
        return float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
