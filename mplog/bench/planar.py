"""A planar-lidar log from a synthesized 3D one, and how lidar odometry on it compares (``mplog bench planar``).

``planar_from_vlp16`` keeps one laser of the simulated VLP-16, the one at +1 degree (the nearest to
level), and writes its returns as a ``sensor_msgs/LaserScan`` on ``/scan`` (one beam per firing column,
clockwise as the head spins, timed by ``time_increment``): a 360-degree planar lidar at the VLP-16's
mount, 0.4 m up, that sees walls, boxes and posts taller than that. Every other topic is copied byte for
byte. ``planar_bench`` extracts both logs the same way (KISS-ICP on one thread) and measures each
against the simulator's ground truth: the trajectory's ATE and the motion primitives' path error.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mplog.bench.record import Measured
from mplog.geometry import se2_relative
from mplog.io.bag import open_bag
from mplog.io.bag_writer import BagWriter
from mplog.io.series import read_poses
from mplog.io.topics import choose_ground_truth_topic
from mplog.sim.lidar import LASER_ELEVATIONS_DEG, RING_OF_LASER
from mplog.sim.synth import POINTS, TF_STATIC, TRUTH
from mplog.timeseries import Trajectory

SCAN_TOPIC = "/scan"
LEVEL_RING = int(RING_OF_LASER[int(np.argmin(np.abs(LASER_ELEVATIONS_DEG - 1.0)))])
"""The ring of the VLP-16's +1 degree laser."""


def _laser_scan(cloud: Any, columns: int, period: float) -> tuple[np.ndarray, float]:
    """Ranges (columns,) of the level ring's returns by firing column, and the column period."""
    names = [f.name for f in cloud.fields]
    offsets = {f.name: f.offset for f in cloud.fields}
    dtype = np.dtype(
        {
            "names": ["x", "y", "z", "ring", "time"],
            "formats": ["<f4", "<f4", "<f4", "<u2", "<f4"],
            "offsets": [offsets[n] for n in ("x", "y", "z", "ring", "time")],
            "itemsize": cloud.point_step,
        }
    )
    assert {"x", "y", "z", "ring", "time"} <= set(names)
    points = np.asarray(cloud.data, dtype=np.uint8)[: cloud.width * cloud.point_step].view(dtype)
    level = points[points["ring"] == LEVEL_RING]
    column_period = period / columns
    col = np.clip(np.rint(level["time"] / column_period).astype(int), 0, columns - 1)
    ranges = np.full(columns, np.inf)
    ranges[col] = np.hypot(level["x"], level["y"])
    return ranges, column_period


def planar_from_vlp16(source: Path, target: Path, azimuth_step_deg: float) -> Path:
    """``source`` (a synthesized MCAP bag) with its VLP-16 clouds replaced by planar ``/scan`` messages."""
    columns = int(np.ceil(360.0 / azimuth_step_deg - 1e-9))
    period = 0.1
    with open_bag(source) as bag, BagWriter(target) as out:
        for name, info in bag.topics.items():
            if name != POINTS:
                out.add_topic(name, info.msgtype, latched=name in (TF_STATIC, TRUTH))
        out.add_topic(SCAN_TOPIC, "sensor_msgs/msg/LaserScan")
        for topic, t_ns, raw in bag.raw_messages(list(bag.topics)):
            if topic != POINTS:
                out.write_raw(topic, t_ns, raw)
                continue
            cloud = bag.deserialize(POINTS, raw)
            ranges, column_period = _laser_scan(cloud, columns, period)
            scan = out.messages.laser_scan(
                t_ns,
                cloud.header.frame_id,
                ranges,
                angle_min=0.0,
                angle_increment=-2.0 * np.pi / columns,
                time_increment=column_period,
                scan_time=period,
                range_limits=(0.4, 100.0),
            )
            out.write(SCAN_TOPIC, t_ns, scan)
    return target


@dataclass(frozen=True)
class LidarResult:
    lidar: str
    scans: int
    ate_rmse: float
    """Metres, after SE(2) alignment with the truth."""
    yaw_rmse_deg: float
    primitives: int
    mp_error_median: float
    """Metres: per primitive, the largest distance between its path and the truth's over the same window."""
    mp_error_p95: float
    register_ms: float
    """Milliseconds of KISS-ICP registration per scan (CPU-bound; load distorts it)."""

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def _truth(bag_path: Path) -> Trajectory:
    from mplog.geometry import se3_to_se2

    with open_bag(bag_path) as bag:
        t, poses = read_poses(bag, choose_ground_truth_topic(bag).topic)
    return Trajectory(t, se3_to_se2(poses))


def measure(bag_path: Path, lidar: str) -> LidarResult:
    """Extract ``bag_path`` (one KISS-ICP thread) and measure it against its ground truth."""
    from mplog.extraction import ExtractOptions, extract
    from mplog.odometry.accuracy import trajectory_error
    from mplog.odometry.lidar import OdometryConfig

    result = extract(bag_path, ExtractOptions(odometry=OdometryConfig(threads=1)))
    truth = _truth(bag_path)
    error = trajectory_error(result.trajectory, truth)
    mp = []
    for p in result.primitives or []:
        start = truth.interpolate(np.array([p.start_time]))[0]
        rel = np.array([se2_relative(start, r) for r in truth.interpolate(p.start_time + np.cumsum(p.dt))])
        mp.append(float(np.max(np.hypot(*(rel[:, :2] - p.path[:, :2]).T))))
    s = result.summary["scans"]
    return LidarResult(
        lidar=lidar,
        scans=int(s["registered"]),
        ate_rmse=error.ate_rmse,
        yaw_rmse_deg=float(np.degrees(error.yaw_rmse)),
        primitives=len(mp),
        mp_error_median=float(np.median(mp)) if mp else float("nan"),
        mp_error_p95=float(np.percentile(mp, 95)) if mp else float("nan"),
        register_ms=1000.0 * float(s["register_seconds"]) / max(int(s["registered"]), 1),
    )


def planar_bench(world: str, duration: float, azimuth_step: float, seed: int) -> Measured:
    """``mplog bench planar``: one synthesized drive in ``world`` (a built-in name or a world file), extracted from
    its VLP-16 and from its planar lidar (``planar_from_vlp16``), both against the ground truth."""
    from mplog.robot import Robot
    from mplog.sim.lidar import Vlp16
    from mplog.sim.synth import SynthSettings, synthesize
    from mplog.world import World

    settings = SynthSettings(
        world=World.load(world),
        robot=Robot.load("jackal"),
        duration=duration,
        seed=seed,
        lidar=Vlp16(azimuth_step_deg=azimuth_step),
    )
    with tempfile.TemporaryDirectory(prefix="mplog-bench-planar-") as folder:
        vlp = synthesize(settings, Path(folder) / "vlp16.mcap").output
        planar = planar_from_vlp16(vlp, Path(folder) / "planar.mcap", azimuth_step)
        results = [measure(vlp, "VLP-16 (3D)"), measure(planar, "planar (LaserScan)")]
    lines = [
        f"{r.lidar}: {r.scans} scans, ATE {100 * r.ate_rmse:.1f} cm, yaw {r.yaw_rmse_deg:.2f} deg; "
        f"{r.primitives} primitives, path error median {100 * r.mp_error_median:.1f} cm, "
        f"95th percentile {100 * r.mp_error_p95:.1f} cm; {r.register_ms:.1f} ms a scan (CPU-bound, load distorts)"
        for r in results
    ]
    doc = {"world": world, "duration": duration, "azimuth_step": azimuth_step, "seed": seed}
    return Measured("planar", 1, lines, {**doc, "results": [r.to_dict() for r in results]})


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench planar``: ATE and primitive path error of each lidar."""
    return (
        "; ".join(
            f"{r['lidar']}: ATE {100 * r['ate_rmse']:.1f} cm, path error median {100 * r['mp_error_median']:.1f} cm"
            for r in doc["results"]
        )
        + f" ({doc['world']}, {doc['duration']:g} s)"
    )
