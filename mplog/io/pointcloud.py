"""Lidar scans out of ``sensor_msgs/PointCloud2``, raw ``velodyne_msgs/VelodyneScan`` and planar
``sensor_msgs/LaserScan`` messages.

A ``Scan`` holds finite points in the sensor frame and, where the cloud has them, per-point times in
seconds since the scan's first point. Drivers spell per-point time in several ways; all of these are
read (integer fields are nanoseconds, float fields seconds; values above a million seconds are taken
as absolute times, smaller ones as offsets from the header stamp):

- ``time`` (velodyne, float32 s), ``t`` (ouster, uint32 ns), ``timestamp``/``timestamps``/``time_stamp``
  (hesai, robosense, nebula), ``offset_time`` (livox, uint32 ns), and ``time_sec`` + ``time_nsec``.

Non-finite points (NaN or infinite coordinates or times) are dropped and counted in ``Scan.dropped``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from mplog.errors import BagError
from mplog.geometry import FloatArray
from mplog.io.messages import LASER_SCAN, VELODYNE_SCAN, stamp_seconds

TIME_FIELDS = ("time", "t", "timestamp", "timestamps", "time_stamp", "offset_time")
_ABSOLUTE_AFTER = 1e6
"""Per-point times larger than this (seconds, about 11.6 days) are absolute, smaller ones offsets."""

# sensor_msgs/PointField datatype codes
_DTYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


@dataclass(frozen=True)
class Beams:
    """A planar scan's beam layout (``sensor_msgs/LaserScan``): what a range-image scan matcher needs."""

    angle_min: float
    angle_increment: float
    """Radians; negative for a lidar that sweeps clockwise."""
    count: int
    range_max: float


@dataclass(frozen=True)
class Scan:
    stamp: float
    """The scan's reference time (its header stamp, or receive time), seconds."""
    start: float
    """Time of the scan's earliest point; ``stamp`` where the cloud has no per-point times."""
    points: FloatArray
    """(N, 3) finite points in the sensor frame."""
    times: FloatArray | None
    """(N,) seconds since ``start``, or None where the cloud has no per-point time field."""
    frame_id: str
    dropped: int = 0
    """Points dropped because a coordinate or the time was NaN or infinite."""
    beams: Beams | None = None
    """The beam layout of a planar scan (None for a point cloud)."""

    @property
    def end(self) -> float:
        """Time of the latest point (KISS-ICP's pose refers to this instant when it deskews)."""
        if self.times is None or self.times.size == 0:
            return self.start
        return self.start + float(self.times.max())

    def __len__(self) -> int:
        return int(self.points.shape[0])


def _structured(msg: Any) -> np.ndarray:
    """The cloud's points as a flat structured array (one record per point, padding skipped)."""
    endian = ">" if msg.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for f in msg.fields:
        if f.datatype not in _DTYPES:
            raise BagError(f"PointCloud2 field {f.name!r} has unknown datatype {f.datatype}")
        names.append(f.name)
        base = endian + _DTYPES[f.datatype]
        formats.append(base if f.count <= 1 else (base, (f.count,)))
        offsets.append(f.offset)
    dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": msg.point_step})
    width, height, step = int(msg.width), int(msg.height), int(msg.point_step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if width * height == 0:
        return np.zeros(0, dtype=dtype)
    row_bytes = width * step
    if int(msg.row_step) != row_bytes and height > 1:
        data = np.ascontiguousarray(data[: height * int(msg.row_step)].reshape(height, -1)[:, :row_bytes])
    if data.size < width * height * step:
        raise BagError(f"PointCloud2 holds {data.size} bytes, fewer than its {width} x {height} points need")
    return data[: width * height * step].view(dtype)


def _point_times(cloud: np.ndarray) -> tuple[np.ndarray, bool] | None:
    """Per-point times in seconds (float64) and whether they are absolute, or None if the cloud has none."""
    names = cloud.dtype.names or ()
    if "time_sec" in names and "time_nsec" in names:
        ns = cloud["time_sec"].astype(np.int64) * 1_000_000_000 + cloud["time_nsec"].astype(np.int64)
        return _from_ns(ns)
    for name in TIME_FIELDS:
        if name in names and cloud.dtype[name].shape == ():
            values = cloud[name]
            if values.dtype.kind in "iu":
                return _from_ns(values.astype(np.int64))
            values = values.astype(np.float64)
            finite = values[np.isfinite(values)]
            absolute = bool(finite.size and np.abs(finite).max() > _ABSOLUTE_AFTER)
            if absolute and cloud.dtype[name].itemsize < 8:
                return None  # float32 cannot hold an absolute time to the precision deskewing needs
            return values, absolute
    return None


def _from_ns(ns: np.ndarray) -> tuple[np.ndarray, bool]:
    """Nanosecond integers as seconds; absolute times are made relative to their minimum first (precision)."""
    if ns.size and np.abs(ns).max() > _ABSOLUTE_AFTER * 1e9:
        first = int(ns.min())
        return (ns - first).astype(np.float64) * 1e-9 + first * 1e-9, True
    return ns.astype(np.float64) * 1e-9, False


def _scan(
    xyz: np.ndarray, times: np.ndarray | None, absolute: bool, header: float, stamp: float, frame_id: str
) -> Scan:
    """A ``Scan`` from raw coordinates and per-point times (absolute, or offsets from the header stamp)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    dropped = 0
    # One sum tells whether anything is NaN or infinite (they propagate); only then find which points.
    if not (np.isfinite(xyz.sum()) and (times is None or np.isfinite(times.sum()))):
        finite = np.all(np.isfinite(xyz), axis=1)
        if times is not None:
            finite &= np.isfinite(times)
        dropped = int(finite.size - np.count_nonzero(finite))
    if dropped:
        xyz = xyz[finite]
        times = None if times is None else times[finite]
    if times is None or times.size == 0:
        return Scan(stamp, stamp, np.ascontiguousarray(xyz), None if times is None else times, frame_id, dropped)
    first = float(times.min())
    offset = first - (header if header > 0 else stamp) if absolute else first
    return Scan(stamp, stamp + offset, np.ascontiguousarray(xyz), times - first, frame_id, dropped)


def _xyz(cloud: np.ndarray) -> np.ndarray:
    """x, y, z as (N, 3) float64; one strided copy where they are adjacent fields of one type (the usual)."""
    fields = cloud.dtype.fields
    assert fields is not None
    (tx, ox), (ty, oy), (tz, oz) = (fields[n][:2] for n in ("x", "y", "z"))
    if tx == ty == tz and oy == ox + tx.itemsize and oz == oy + tx.itemsize and cloud.size:
        raw = np.ndarray(
            (cloud.size, 3), dtype=tx, buffer=cloud, offset=ox, strides=(cloud.dtype.itemsize, tx.itemsize)
        )
        return raw.astype(np.float64)
    return np.stack([cloud["x"], cloud["y"], cloud["z"]], axis=-1).astype(np.float64)


def decode_pointcloud2(msg: Any, stamp: float) -> Scan:
    """A ``Scan`` from a ``sensor_msgs/PointCloud2``; ``stamp`` is the time the caller files it under."""
    cloud = _structured(msg)
    names = cloud.dtype.names or ()
    if not {"x", "y", "z"} <= set(names):
        raise BagError(f"PointCloud2 has fields {', '.join(names)}; x, y and z are needed")
    xyz = _xyz(cloud)
    timing = _point_times(cloud)
    times, absolute = (None, False) if timing is None else timing
    return _scan(xyz, times, absolute, stamp_seconds(msg.header.stamp), stamp, msg.header.frame_id)


class VelodyneDecoder:
    """Raw VLP-16/32/64/128 packets to points with ``velodyne-decoder`` (the model is detected from the packets).

    One decoder per topic: it keeps the packet stream's state between scans.
    """

    def __init__(self) -> None:
        import velodyne_decoder as vd

        self._vd = vd
        self._decoder = vd.ScanDecoder(vd.Config())

    def decode(self, msg: Any, stamp: float) -> Scan:
        """A ``Scan`` from a ``velodyne_msgs/VelodyneScan``; ``stamp`` as in ``decode_pointcloud2``."""
        vd = self._vd
        if not msg.packets:
            return _scan(np.zeros((0, 3)), None, False, 0.0, stamp, msg.header.frame_id)
        packets = vd.PacketVector([vd.VelodynePacket(stamp_seconds(p.stamp), p.data) for p in msg.packets])
        try:
            pair, points = self._decoder.decode(packets)
        except (RuntimeError, ValueError) as exc:
            raise BagError(f"cannot decode Velodyne packets ({exc})") from None
        points = np.asarray(points)
        # Point times are offsets from the decoder's stamp (the last packet's); make them absolute.
        times = points[:, vd.PointField.time].astype(np.float64) + float(pair.host)
        xyz = points[:, : vd.PointField.z + 1]
        return _scan(xyz, times, True, stamp_seconds(msg.header.stamp), stamp, msg.header.frame_id)


def decode_laserscan(msg: Any, stamp: float) -> Scan:
    """A ``Scan`` from a planar ``sensor_msgs/LaserScan``: one point (z = 0 in the sensor frame) per beam
    whose range lies within ``[range_min, range_max]``, timed by ``time_increment`` from the header stamp,
    which is the first beam's time; a scan without ``time_increment`` has no per-point times."""
    ranges = np.asarray(msg.ranges, dtype=np.float64)
    angles = float(msg.angle_min) + float(msg.angle_increment) * np.arange(ranges.size)
    valid = np.isfinite(ranges) & (ranges >= float(msg.range_min)) & (ranges <= float(msg.range_max))
    r, a = ranges[valid], angles[valid]
    xyz = np.stack([r * np.cos(a), r * np.sin(a), np.zeros_like(r)], axis=-1)
    increment = float(msg.time_increment)
    times = np.flatnonzero(valid) * increment if increment > 0 and np.isfinite(increment) else None
    scan = _scan(xyz, times, False, stamp_seconds(msg.header.stamp), stamp, msg.header.frame_id)
    beams = Beams(float(msg.angle_min), float(msg.angle_increment), int(ranges.size), float(msg.range_max))
    return replace(scan, beams=beams)


def scan_decoder(msgtype: str) -> Callable[[Any, float], Scan]:
    """The decoder of a scan topic's type (a Velodyne decoder keeps state: one per topic)."""
    if msgtype == VELODYNE_SCAN:
        return VelodyneDecoder().decode
    if msgtype == LASER_SCAN:
        return decode_laserscan
    return decode_pointcloud2
