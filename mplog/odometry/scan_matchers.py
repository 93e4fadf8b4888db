"""Planar scan matchers from three libraries behind one interface, for ``mplog.odometry.planar``.

Each matcher keeps its own model of the recent surroundings and places a new planar scan (sensor-frame points,
z = 0) in the odometry frame, starting from a guess (x, y, yaw of the sensor):

- ``kiss-icp``: KISS-ICP's own voxel-hash local map, adaptive threshold and robust point-to-point
  registration (its library parts, so the planar pipeline can set the prior and constrain the step before
  the map is updated, as Kinematic-ICP does with the same parts);
- ``karto``: OpenKarto's correlative scan matcher (``karto-scanmatcher``, the matcher of slam_karto and
  slam_toolbox): an exhaustive search of a window around the guess on a smeared grid of the last scans,
  then refined; it needs equally spaced beams, so it takes the scan as a range image;
- ``small-gicp``: small_gicp's point-to-point ICP against the last scans' points.

Which one serves by default is decided by ``mplog bench real`` (see ``mplog.odometry.planar``).
"""

from __future__ import annotations

from collections import deque
from typing import Any, Protocol

import numpy as np

from mplog.geometry import FloatArray, se2_to_se3, se2_transform_points, se3_to_se2
from mplog.io.pointcloud import Beams

MATCHERS = ("kiss-icp", "karto", "small-gicp")
KARTO_SEARCH = 0.3
"""Metres either side of the guess that Karto searches (slam_toolbox's ``correlation_search_space_dimension``
is 0.5 m across; 0.3 m is the library's default): a step of a robot between two scans at 5 Hz."""
RECENT_SCANS = 10
"""Scans Karto and small_gicp match against (slam_toolbox's ``scan_buffer_size``)."""


class ScanMatcher(Protocol):
    name: str

    def match(self, points: FloatArray, beams: Beams | None, guess: FloatArray) -> FloatArray:
        """The sensor pose (x, y, yaw) that lays ``points`` (N, 3, sensor frame) on the model, from ``guess``."""
        ...

    def add(self, points: FloatArray, beams: Beams | None, pose: FloatArray) -> None:
        """Put a scan into the model at the sensor pose (x, y, yaw) finally chosen for it."""
        ...


class KissMatcher:
    name = "kiss-icp"

    def __init__(self, voxel_size: float, max_range: float, min_range: float) -> None:
        from kiss_icp.config import KISSConfig
        from kiss_icp.kiss_icp import KissICP
        from kiss_icp.voxelization import voxel_down_sample

        config = KISSConfig()
        config.mapping.voxel_size = voxel_size
        config.data.max_range, config.data.min_range = max_range, min_range
        config.registration.max_num_threads = 1  # a few hundred points: threads cost more than they give
        self._kiss = KissICP(config)
        self._voxel = voxel_size
        self._down = voxel_down_sample

    def match(self, points: FloatArray, beams: Beams | None, guess: FloatArray) -> FloatArray:
        kiss = self._kiss
        source = self._down(self._down(points, 0.5 * self._voxel), 1.5 * self._voxel)
        sigma = kiss.adaptive_threshold.get_threshold()
        initial = se2_to_se3(guess)
        found = kiss.registration.align_points_to_map(
            points=source,
            voxel_map=kiss.local_map,
            initial_guess=initial,
            max_correspondance_distance=3.0 * sigma,
            kernel=sigma,
        )
        pose = se3_to_se2(np.asarray(found))
        kiss.adaptive_threshold.update_model_deviation(np.linalg.inv(initial) @ se2_to_se3(pose))
        return pose

    def add(self, points: FloatArray, beams: Beams | None, pose: FloatArray) -> None:
        self._kiss.local_map.update(self._down(points, 0.5 * self._voxel), se2_to_se3(pose))


class KartoMatcher:
    name = "karto"

    def __init__(self, max_range: float, min_range: float) -> None:
        import karto_scanmatcher as karto

        self._karto = karto
        config = karto.ScanMatcherConfig()
        config.search_size = KARTO_SEARCH
        config.range_threshold = max_range
        self._matcher = karto.Wrapper(config)
        self._range = (min_range, max_range)
        self._layout: tuple[Beams, Any] | None = None
        self._recent: deque[Any] = deque(maxlen=RECENT_SCANS)
        self._count = 0

    def _scan(self, points: FloatArray, beams: Beams | None, pose: FloatArray) -> Any:
        """A Karto scan at ``pose``: the points binned back into their beams, increasing in angle."""
        if beams is None:
            raise ValueError("the karto matcher needs a LaserScan's beam layout")
        karto = self._karto
        step = abs(beams.angle_increment)
        lowest = (
            beams.angle_min
            if beams.angle_increment > 0
            else beams.angle_min + beams.angle_increment * (beams.count - 1)
        )
        if self._layout is None or self._layout[0] != beams:
            far = min(beams.range_max, self._range[1])
            config = karto.LaserScanConfig(
                lowest, lowest + step * (beams.count - 1), step, self._range[0], far, far, "lidar"
            )
            self._layout = (beams, config)
        ranges = np.full(beams.count, np.inf)
        angle = np.arctan2(points[:, 1], points[:, 0])
        index = np.rint(np.mod(angle - lowest, 2.0 * np.pi) / step).astype(int) % beams.count
        np.minimum.at(ranges, index, np.hypot(points[:, 0], points[:, 1]))
        at = karto.Pose2(*(float(v) for v in pose))
        self._count += 1
        return karto.LocalizedRangeScan(self._layout[1], ranges.tolist(), at, at, self._count, 0.0)

    def match(self, points: FloatArray, beams: Beams | None, guess: FloatArray) -> FloatArray:
        if not self._recent:
            return np.asarray(guess, dtype=float)
        found = self._matcher.match_scan(self._scan(points, beams, guess), list(self._recent), True, True)
        return np.array([found.best_pose.x, found.best_pose.y, found.best_pose.yaw])

    def add(self, points: FloatArray, beams: Beams | None, pose: FloatArray) -> None:
        self._recent.append(self._scan(points, beams, pose))


class SmallGicpMatcher:
    name = "small-gicp"

    def __init__(self, voxel_size: float, max_distance: float = 0.3) -> None:
        import small_gicp

        self._align = small_gicp.align
        self._voxel, self._max_distance = voxel_size, max_distance
        self._recent: deque[FloatArray] = deque(maxlen=RECENT_SCANS)

    def match(self, points: FloatArray, beams: Beams | None, guess: FloatArray) -> FloatArray:
        if not self._recent:
            return np.asarray(guess, dtype=float)
        found = self._align(
            np.concatenate(self._recent),
            np.asarray(points, dtype=float),
            se2_to_se3(guess),
            registration_type="ICP",
            downsampling_resolution=self._voxel,
            max_correspondence_distance=self._max_distance,
            num_threads=1,
            max_iterations=30,
        )
        return se3_to_se2(np.asarray(found.T_target_source))

    def add(self, points: FloatArray, beams: Beams | None, pose: FloatArray) -> None:
        world = se2_transform_points(pose, points[:, :2])
        self._recent.append(np.c_[world, np.zeros(len(world))])


def make_matcher(name: str, voxel_size: float, max_range: float, min_range: float) -> ScanMatcher:
    if name == "kiss-icp":
        return KissMatcher(voxel_size, max_range, min_range)
    if name == "karto":
        return KartoMatcher(max_range, min_range)
    if name == "small-gicp":
        return SmallGicpMatcher(voxel_size)
    raise ValueError(f"unknown planar matcher {name!r}: use one of {', '.join(MATCHERS)}")
