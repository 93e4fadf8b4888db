"""Lidar odometry with KISS-ICP, guarded against the inputs that crash it.

KISS-ICP deskews a scan by spreading the last relative motion over the per-point times, normalised
to [0, 1] from the scan's earliest to its latest point (its own C++ preprocessor and dataset loaders
do exactly this; we normalise here so the guard and the normalisation are one step). Where every
point of a scan shares one time that normalisation divides by zero and Sophus aborts the whole
process, so such scans, scans without a time field and scans whose times span implausibly long are
registered without deskewing, and counted. The pose KISS-ICP returns is the sensor's at the latest
point of the scan when it deskews; a scan registered rigidly stands for its mid-sweep instant where its
point times tell it, else for its stamp (``RegisteredScan.t``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from mplog.errors import BagError
from mplog.geometry import FloatArray
from mplog.io.pointcloud import Scan

MAX_SCAN_SPAN = 1.0
"""Seconds; per-point times spanning longer than this are not a single sweep and are not trusted."""
MIN_POINTS = 100
"""Fewer finite points than this in range and a scan cannot be registered; it is skipped and counted."""


@dataclass(frozen=True)
class OdometryConfig:
    voxel_size: float = 0.5
    """Metres. 0.5 m gave 2.4 cm ATE in a 10 m room with a VLP-16 at about 7 ms a scan (DESIGN.md)."""
    max_range: float = 100.0
    min_range: float = 0.5
    """Metres; returns closer than this (the robot's own body) are ignored."""
    deskew: bool = True
    """Deskew scans that carry usable per-point times."""


@dataclass
class OdometryStats:
    scans: int = 0
    deskewed: int = 0
    no_time_field: int = 0
    equal_times: int = 0
    implausible_times: int = 0
    too_few_points: int = 0
    register_seconds: float = 0.0
    """Time spent inside KISS-ICP's ``register_frame``."""
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class RegisteredScan:
    t: float
    """The instant ``pose`` refers to, seconds."""
    pose: FloatArray
    """4 x 4 sensor pose in the odometry frame (the sensor's frame at the first scan)."""
    frame: FloatArray
    """(N, 3) the deskewed, range-filtered points in the sensor frame at ``t``."""
    deskewed: bool


def kiss_config(config: OdometryConfig):  # -> kiss_icp.config.KISSConfig (imported lazily: it is heavy)
    from kiss_icp.config import KISSConfig

    kiss = KISSConfig()
    kiss.mapping.voxel_size = config.voxel_size
    kiss.data.max_range = config.max_range
    kiss.data.min_range = config.min_range
    kiss.data.deskew = config.deskew
    return kiss


def normalised_times(scan: Scan, deskew: bool) -> tuple[FloatArray | None, str]:
    """Per-point times scaled to [0, 1] for KISS-ICP, or None with the reason they cannot be used."""
    if scan.times is None:
        return None, "no_time_field"
    span = float(scan.times.max() - scan.times.min()) if scan.times.size else 0.0
    if not span > 0.0:
        return None, "equal_times"
    if span > MAX_SCAN_SPAN:
        return None, "implausible_times"
    if not deskew:
        return None, "off"
    return (scan.times - scan.times.min()) / span, ""


def _rigid_scan_time(scan: Scan, reason: str) -> float:
    """The instant a scan registered without deskewing stands for: mid-sweep where its times span one."""
    if reason in ("off", "equal_times"):
        return scan.start + 0.5 * float(scan.times.max()) if scan.times is not None else scan.start
    return scan.stamp


class LidarOdometry:
    """Registers scans one at a time; keeps nothing but KISS-ICP's local map."""

    def __init__(self, config: OdometryConfig | None = None) -> None:
        from kiss_icp.kiss_icp import KissICP

        self.config = config or OdometryConfig()
        self._kiss = KissICP(kiss_config(self.config))
        self.stats = OdometryStats()
        self._no_times = np.zeros(0)

    def register(self, scan: Scan) -> RegisteredScan | None:
        """The sensor pose after ``scan``, or None if the scan has too few points to register."""
        in_range = np.linalg.norm(scan.points, axis=1) if len(scan) else np.zeros(0)
        usable = int(np.count_nonzero((in_range > self.config.min_range) & (in_range < self.config.max_range)))
        if usable < MIN_POINTS:
            self.stats.too_few_points += 1
            return None
        times, reason = normalised_times(scan, self.config.deskew)
        if reason and reason != "off":
            setattr(self.stats, reason, getattr(self.stats, reason) + 1)
        start = time.perf_counter()
        frame, _ = self._kiss.register_frame(scan.points, self._no_times if times is None else times)
        self.stats.register_seconds += time.perf_counter() - start
        self.stats.scans += 1
        pose = np.array(self._kiss.last_pose, dtype=float)
        if not np.all(np.isfinite(pose)):
            raise BagError(f"lidar odometry diverged at the scan of {scan.stamp:.3f} s (non-finite pose)")
        if times is not None:
            self.stats.deskewed += 1
        t = scan.end if times is not None else _rigid_scan_time(scan, reason)
        return RegisteredScan(t, pose, np.asarray(frame), times is not None)
