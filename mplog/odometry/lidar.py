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
from mplog.geometry import FloatArray, se2_relative, se2_to_se3
from mplog.io.pointcloud import Scan
from mplog.odometry.ground import Ground, GroundMap
from mplog.timeseries import Trajectory

MAX_SCAN_SPAN = 1.0
"""Seconds; per-point times spanning longer than this are not a single sweep and are not trusted."""
MIN_POINTS = 100
"""Fewer finite points than this in range and a scan cannot be registered; it is skipped and counted."""


@dataclass(frozen=True)
class OdometryConfig:
    voxel_size: float = 0.5
    """Metres. 0.5 m gave 2.4 cm ATE in a 10 m room with a VLP-16 at about 7 ms a scan."""
    max_range: float = 100.0
    min_range: float = 0.5
    """Metres; returns closer than this (the robot's own body) are ignored."""
    deskew: bool = True
    """Deskew scans that carry usable per-point times."""
    ground_clearance: float | None = 0.1
    """Metres; returns lower than this above the ground are left out of registration (None keeps them): above
    the ground under the robot (in base_link) and, with ``follow_ground``, above the ground mapped so far (a
    ramp's foot seen from the floor, the floor seen from a ramp).

    A lidar's rings draw the same circles on a flat floor wherever the robot is, so floor returns
    pull point-to-point ICP towards standing still: driving straight across the simulated lab, KISS-ICP
    (voxel 0.5 m) reported 37 % to 97 % of the distance with them, 100 % to 103 % without them (tests'
    ray-cast scans, five starts). Walls and objects constrain x, y and yaw."""
    follow_ground: bool = True
    """After each scan, put the base on the ground (``mplog.odometry.ground.GroundMap``): tilt and lift it so
    that the scan's ground lies on the ground mapped so far, keeping x, y and heading; the next scan starts
    from there. KISS-ICP cannot pin down tilt and height with the floor left out (without this they drift by
    4 degrees and 0.8 m over 200 s in the simulated lab, and leak into x and y through the lever arm of the
    sensor's mount); pressing the base flat instead would be wrong on a ramp."""
    threads: int = 0
    """KISS-ICP's registration threads; 0 uses every core (its default). 1 makes registration repeatable bit
    for bit: with more, its parallel sums come out in varying order and the poses differ in the last bits
    (3e-15 m between two extractions of one 20 s log), which closed-loop runs with a library learned from them
    can amplify into different runs. One thread took 1.6 s against 1.0 s on that log, and 18.1 s against 11.4 s
    on the experiments' 200 s lab log (2000 scans, two cores; two all-core runs differed by up to 6e-15 m and
    1.4e-14 rad in 1937 of the 2000 base poses, two single-thread ones not at all). The sums are in
    KISS-ICP's C++ (a TBB parallel reduction), so there is no cheaper way to repeat them than one thread
    (``mplog extract --threads 1``). KISS-ICP fixes the count for the whole process at its first registration
    (a static ``tbb::global_control``), so this takes effect only in the first ``LidarOdometry`` a process
    makes."""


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
    ground_followed: int = 0
    """Scans whose level ground was found and the base put on it (``OdometryConfig.follow_ground``)."""
    ground_seconds: float = 0.0
    """Time spent finding the level ground and following it."""
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class RegisteredScan:
    t: float
    """The instant ``pose`` refers to, seconds."""
    pose: FloatArray
    """4 x 4 sensor pose in the odometry frame (the sensor's frame at the first scan)."""
    deskewed: bool


def kiss_config(config: OdometryConfig):  # -> kiss_icp.config.KISSConfig (imported lazily: it is heavy)
    from kiss_icp.config import KISSConfig

    kiss = KISSConfig()
    kiss.mapping.voxel_size = config.voxel_size
    kiss.data.max_range = config.max_range
    kiss.data.min_range = config.min_range
    kiss.data.deskew = config.deskew
    kiss.registration.max_num_threads = config.threads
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


def _in_range(points: FloatArray, lo: float, hi: float) -> int:
    """How many points lie between ``lo`` and ``hi`` metres from the sensor (counted only when it may matter)."""
    if len(points) >= 10 * MIN_POINTS:
        return len(points)  # KISS-ICP drops the out-of-range ones itself; there are plenty either way
    r2 = np.einsum("ij,ij->i", points, points)
    return int(np.count_nonzero((r2 > lo * lo) & (r2 < hi * hi)))


def _rigid_scan_time(scan: Scan, reason: str) -> float:
    """The instant a scan registered without deskewing stands for: mid-sweep where its times span one."""
    if reason in ("off", "equal_times"):
        return scan.start + 0.5 * float(scan.times.max()) if scan.times is not None else scan.start
    return scan.stamp


class LidarOdometry:
    """Registers scans one at a time; keeps nothing but KISS-ICP's local map.

    With ``prior`` (the wheel odometry's base trajectory, and ``base_t_sensor``), KISS-ICP's prediction of each
    scan (and the motion it deskews with) is the odometry's motion since the last scan instead of the last
    motion repeated."""

    def __init__(
        self,
        config: OdometryConfig | None = None,
        prior: Trajectory | None = None,
        base_t_sensor: FloatArray | None = None,
    ) -> None:
        from kiss_icp.kiss_icp import KissICP

        self.config = config or OdometryConfig()
        self.prior = prior
        self._b = np.eye(4) if base_t_sensor is None else np.asarray(base_t_sensor, dtype=float)
        self._last_t: float | None = None
        self._kiss = KissICP(kiss_config(self.config))
        self.stats = OdometryStats()
        self._no_times = np.zeros(0)
        self._used_delta = np.eye(4)
        self._used_times: FloatArray | None = None
        self._ground_map: GroundMap | None = None

    def register(self, scan: Scan, ground: Ground | None = None) -> RegisteredScan | None:
        """The sensor pose after ``scan``, or None if the scan has too few points to register.

        With ``ground`` and a ``ground_clearance``, ground returns are left out, and with ``follow_ground`` the
        base is put on the ground (see ``OdometryConfig``).
        """
        points, times, reason = scan.points, *normalised_times(scan, self.config.deskew)
        self._predict(scan.end if times is not None else _rigid_scan_time(scan, reason))
        in_base = None
        if ground is not None and len(scan):
            in_base = ground.in_base(points)
            if self.config.ground_clearance is not None:
                keep = in_base[:, 2] - ground.floor_z > self.config.ground_clearance
                if self.config.follow_ground:
                    # Above the mapped ground too, seen from KISS-ICP's prediction of this scan's pose.
                    b = ground.base_t_sensor
                    predicted = np.asarray(self._kiss.last_pose, dtype=float) @ np.asarray(self._kiss.last_delta)
                    if self._ground_map is not None:
                        above = self._ground_map.heights_above(b @ predicted @ np.linalg.inv(b), in_base)
                        keep &= ~(above <= self.config.ground_clearance)
                points = points[keep]
                times = None if times is None else times[keep]
        if _in_range(points, self.config.min_range, self.config.max_range) < MIN_POINTS:
            self.stats.too_few_points += 1
            return None
        if reason and reason != "off":
            setattr(self.stats, reason, getattr(self.stats, reason) + 1)
        self._used_delta = np.array(self._kiss.last_delta)
        self._used_times = times
        previous = np.array(self._kiss.last_pose, dtype=float)
        start = time.perf_counter()
        self._kiss.register_frame(points, self._no_times if times is None else times)
        self.stats.register_seconds += time.perf_counter() - start
        self.stats.scans += 1
        pose = np.array(self._kiss.last_pose, dtype=float)
        if not np.all(np.isfinite(pose)):
            raise BagError(f"lidar odometry diverged at the scan of {scan.stamp:.3f} s (non-finite pose)")
        if self.config.follow_ground and ground is not None and in_base is not None:
            pose = self._follow(ground, in_base, pose, previous)
        if times is not None:
            self.stats.deskewed += 1
        t = scan.end if times is not None else _rigid_scan_time(scan, reason)
        self._last_t = t
        return RegisteredScan(t, pose, times is not None)

    def _predict(self, t: float) -> None:
        """Set KISS-ICP's prediction to the wheel odometry's motion since the last scan, where it covers it."""
        prior, last = self.prior, self._last_t
        if prior is None or last is None or not (prior.t[0] <= last and t <= prior.t[-1]):
            return
        a, b = prior.interpolate(np.array([last, t]))
        self._kiss.last_delta = np.linalg.inv(self._b) @ se2_to_se3(se2_relative(a, b)) @ self._b

    def _follow(self, ground: Ground, in_base: FloatArray, pose: FloatArray, previous: FloatArray) -> FloatArray:
        """The registered sensor pose with the base put on the ground; KISS-ICP continues from it.

        The base moves in its own plane (a ground robot does not move along its up axis), so KISS-ICP's motion
        since ``previous`` is taken without that part (its height is what it pins down worst); then the base is
        tilted and lifted so that the scan's ground (points ``in_base``) lies on the ground mapped so far, and
        the scan's ground is added to the map.
        """
        start = time.perf_counter()
        b, b_inv = ground.base_t_sensor, np.linalg.inv(ground.base_t_sensor)
        before = b @ previous @ b_inv
        motion = np.linalg.inv(before) @ (b @ pose @ b_inv)
        motion[2, 3] = 0.0
        base = before @ motion
        if self._ground_map is None:
            self._ground_map = GroundMap(top=b[2, 3])
        base, fitted = self._ground_map.follow(base, in_base)
        self.stats.ground_followed += fitted
        pose = b_inv @ base @ b
        self._kiss.last_pose = pose
        self._kiss.last_delta = np.linalg.inv(previous) @ pose
        self.stats.ground_seconds += time.perf_counter() - start
        return pose

    def deskewed(self, scan: Scan) -> FloatArray:
        """All of the last registered scan's points in the sensor frame at its pose time, for the map.

        The motion KISS-ICP deskewed the scan with, to first order in the plane (rotation about the
        sensor's z and translation in x, y, spread linearly over the sweep): a map of 5 cm cells needs no
        more, and it costs a fifth of KISS-ICP's own deskewing.
        """
        times, _ = normalised_times(scan, self.config.deskew)
        if self._used_times is None or times is None:
            return scan.points
        back = times - 1.0  # the pose refers to the sweep's end
        delta = self._used_delta
        angle = back * np.arctan2(delta[1, 0], delta[0, 0])
        c, s = np.cos(angle), np.sin(angle)
        p = scan.points
        out = np.empty_like(p)
        out[:, 0] = c * p[:, 0] - s * p[:, 1] + back * delta[0, 3]
        out[:, 1] = s * p[:, 0] + c * p[:, 1] + back * delta[1, 3]
        out[:, 2] = p[:, 2] + back * delta[2, 3]
        return out
