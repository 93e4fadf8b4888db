"""Logs for the report tests without bags: the DART robot driven by the scripted teleop, its ground truth
subsampled to a lidar odometry's rate with a lidar odometry's noise, and a kinematic plant with known
parameters for exact checks."""

from __future__ import annotations

import functools

import numpy as np

from mplog.report.inputs import LogData, WheelSpeeds
from mplog.robot import Robot
from mplog.sim.dart_robot import SkidSteerSim
from mplog.sim.faults import Faults
from mplog.sim.teleop import ScriptedTeleop
from mplog.timeseries import Commands, Trajectory
from mplog.world import World

POSE_RATE = 10.0
"""Hz, as KISS-ICP gives one pose a scan."""
POSE_NOISE = (0.01, 0.003)
"""m and rad of white noise on the poses: about what KISS-ICP's 2.4 cm ATE in the lab allows."""

FAULTS = {
    "healthy": (),
    "left_cap5": ("left_speed_cap=5",),
    "right_cap5": ("right_speed_cap=5",),
    "right_cap3.5": ("right_speed_cap=3.5",),
    "both_cap5": ("left_speed_cap=5", "right_speed_cap=5"),
    "left_radius09": ("wheel_radius_scale_fl=0.9", "wheel_radius_scale_rl=0.9"),
    "payload10": ("payload_kg=10",),
    "left_cap5_at30": ("left_speed_cap=5@30",),
    "right_radius085_at20": ("wheel_radius_scale_fr=0.85@20", "wheel_radius_scale_rr=0.85@20"),
}


def noisy_trajectory(t: np.ndarray, poses: np.ndarray, rng: np.random.Generator) -> Trajectory:
    """Poses resampled at ``POSE_RATE`` with ``POSE_NOISE`` added."""
    ts = np.arange(t[0] + 0.05, t[-1] - 0.05, 1.0 / POSE_RATE)
    yaw = np.unwrap(poses[:, 2])
    out = np.stack([np.interp(ts, t, poses[:, 0]), np.interp(ts, t, poses[:, 1]), np.interp(ts, t, yaw)], axis=-1)
    out[:, :2] += rng.normal(0.0, POSE_NOISE[0], (len(ts), 2))
    out[:, 2] += rng.normal(0.0, POSE_NOISE[1], len(ts))
    return Trajectory(ts, out)


@functools.cache
def sim_log(name: str, seed: int = 0, duration: float = 60.0) -> LogData:
    """``duration`` seconds of teleop in the lab with the faults ``FAULTS[name]``."""
    robot, world = Robot.load(), World.load("lab")
    faults = Faults.parse(list(FAULTS[name]))
    sim = SkidSteerSim(robot, world, faults)
    teleop = ScriptedTeleop(world, robot, seed=seed)
    t, v, w = [], [], []
    for k in range(round(duration * 20)):
        cmd = teleop.command(k / 20, sim.pose)
        sim.step(*cmd, 0.05)
        t.append(k / 20)
        v.append(cmd[0])
        w.append(cmd[1])
    rec = sim.record
    return LogData(
        name=f"{name} (seed {seed})",
        source=f"DART teleop {name} seed {seed}",
        trajectory=noisy_trajectory(rec.t, rec.poses, np.random.default_rng(seed + 100)),
        commands=Commands(np.array(t), np.array(v), np.array(w)),
        localization="the simulator's ground truth with added noise",
        grid=world.occupancy_grid(0.05),
        joint_states=WheelSpeeds(
            rec.t, rec.wheel_actual[:, [0, 2]].mean(axis=1), rec.wheel_actual[:, [1, 3]].mean(axis=1)
        ),
        truth={"faults": faults.to_dict()},
    )


def kinematic_log(
    robot: Robot,
    radii: tuple[float, float],
    track: float,
    caps: tuple[float, float] = (np.inf, np.inf),
    lag: float = 0.0,
    duration: float = 60.0,
    seed: int = 0,
    noise: bool = False,
) -> tuple[Trajectory, Commands]:
    """A plant that is exactly the estimator's model: commands through nominal kinematics, capped per side,
    rolled on ``radii`` over an effective ``track``, ``lag`` seconds late."""
    rng = np.random.default_rng(seed)
    n = round(duration)
    ct = np.arange(n, dtype=float)
    cv = rng.uniform(-0.4, 1.1, n)
    cw = rng.uniform(-1.5, 1.5, n)
    cv[::7] = 0.0  # some turns in place
    commands = Commands(ct, cv, cw)
    dt = 0.002
    ft = np.arange(0.0, duration, dt)
    held = commands.at(ft - lag)
    wheels = robot.twist_to_wheel_speeds(held[:, 0], held[:, 1])
    wheels = np.clip(wheels, -np.asarray(caps), np.asarray(caps)) * np.asarray(radii)
    v = 0.5 * (wheels[:, 0] + wheels[:, 1])
    w = (wheels[:, 1] - wheels[:, 0]) / track
    yaw = np.concatenate([[0.0], np.cumsum(w[:-1] * dt)])
    x = np.concatenate([[0.0], np.cumsum((v * np.cos(yaw))[:-1] * dt)])
    y = np.concatenate([[0.0], np.cumsum((v * np.sin(yaw))[:-1] * dt)])
    poses = np.stack([x, y, yaw], axis=-1)
    if noise:
        return noisy_trajectory(ft, poses, rng), commands
    ts = np.arange(0.05, duration - 0.05, 1.0 / POSE_RATE)
    keep = np.rint(ts / dt).astype(int)
    return Trajectory(ft[keep], poses[keep]), commands
