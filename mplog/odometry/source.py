"""Where an extracted trajectory comes from, and what the lidar and the wheel odometry say about each other.

``--localization`` names the source: ``kiss-icp`` (the lidar alone), ``wheel-odometry`` (the bag's
nav_msgs/Odometry as it is), ``fused`` (the lidar, with the wheel odometry as its motion prior and for
deskewing) or ``auto``: fused for a planar lidar where the bag has wheel odometry (sparse, slow 2D scans hold
on their own only in rich rooms), the lidar alone for a 3D lidar (it holds on its own, and the odometry would
only bias it) or a planar one without odometry, the wheel odometry where there is no lidar.

Where both exist, the two trajectories are compared (``Agreement``): path length and turning as ratios to the
odometry's and the ATE after SE(2) alignment. Which one to believe where they part: a 360-degree lidar in a
room measures rotation directly, while wheels slip in turns, so on turning the lidar is believed; a lidar
whose path is far off the odometry's (half again or less than two thirds) is more likely lost than the wheels,
and a trajectory that moves sideways, which a wheeled base cannot, means the lidar's axes were taken wrongly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from mplog.defaults import EXTRACT_LOCALIZATIONS
from mplog.errors import BagError, InputError
from mplog.odometry.accuracy import trajectory_error
from mplog.timeseries import Commands, Trajectory

LOST = (2.0 / 3.0, 1.5)
"""Path-length ratios (lidar to odometry) outside which the lidar is taken to be lost."""
SIDEWAYS = 0.5
"""Share of the motion across the heading above which the lidar's axes are taken to be wrong."""


@dataclass(frozen=True)
class SourceChoice:
    source: str
    """``kiss-icp``, ``wheel-odometry``, ``fused``, or ``given`` (a ``--pose-topic``)."""
    requested: str
    reason: str

    def to_dict(self) -> dict[str, str]:
        return {"chosen": self.source, "requested": self.requested, "because": self.reason}


def choose_source(
    requested: str, lidar: str | None, planar: bool, odometry: str | None, pose_topic: str | None
) -> SourceChoice:
    """The trajectory's source for ``--localization requested``, given the lidar and odometry topics found."""
    if requested not in EXTRACT_LOCALIZATIONS:
        raise InputError(f"--localization must be one of {', '.join(EXTRACT_LOCALIZATIONS)}, got '{requested}'")
    if pose_topic is not None:
        if requested != "auto":
            raise InputError(f"give --pose-topic or --localization {requested}, not both")
        return SourceChoice("given", requested, f"the localization named with --pose-topic ({pose_topic})")
    needs = {"kiss-icp": ("lidar",), "wheel-odometry": ("odometry",), "fused": ("lidar", "odometry")}
    found = {"lidar": lidar, "odometry": odometry}
    words = {"lidar": "a lidar topic", "odometry": "a nav_msgs/Odometry topic"}
    if requested != "auto":
        missing = [words[what] for what in needs[requested] if found[what] is None]
        if missing:
            raise BagError(f"--localization {requested} needs {' and '.join(missing)}, which the bag does not have")
        return SourceChoice(requested, requested, "as asked (--localization)")
    if lidar is not None and odometry is not None and planar:
        return SourceChoice(
            "fused", requested, f"a planar lidar ({lidar}) with wheel odometry ({odometry}) as its motion prior"
        )
    if lidar is not None:
        why = "a 3D lidar holds on its own" if not planar else "no wheel odometry to fuse"
        return SourceChoice("kiss-icp", requested, f"the lidar alone ({lidar}): {why}")
    if odometry is not None:
        return SourceChoice("wheel-odometry", requested, f"no lidar: the wheel odometry ({odometry}) as it is")
    raise BagError("no lidar and no wheel odometry: nothing to take a trajectory from; name one with --pose-topic")


def turning(trajectory: Trajectory) -> float:
    """Radians turned, either way, along a trajectory."""
    return float(np.sum(np.abs(np.diff(np.unwrap(trajectory.poses[:, 2])))))


@dataclass(frozen=True)
class Agreement:
    """A lidar trajectory against the wheel odometry over the time both cover."""

    path_ratio: float
    turning_ratio: float
    ate_m: float
    odometry_path_m: float
    odometry_turning_rad: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "path_length_ratio": self.path_ratio,
            "turning_ratio": self.turning_ratio,
            "ate_m": self.ate_m,
            "odometry_path_length_m": self.odometry_path_m,
            "odometry_turning_deg": float(np.degrees(self.odometry_turning_rad)),
        }

    def note(self, source: str) -> str:
        """Which trajectory to believe, in one sentence."""
        text = (
            f"the {'fused' if source == 'fused' else 'lidar'} trajectory against the wheel odometry: path "
            f"{self.path_ratio:.2f} and turning {self.turning_ratio:.2f} times the odometry's, ATE "
            f"{100 * self.ate_m:.1f} cm"
        )
        if not LOST[0] <= self.path_ratio <= LOST[1]:
            return text + (
                "; so far apart that the lidar is more likely lost than the wheels wrong: check the map, or take "
                "--localization wheel-odometry"
            )
        if abs(self.turning_ratio - 1.0) > 0.03:
            return text + (
                "; on turning the lidar is believed (it sees the room turn; wheels slip in turns and a track width "
                "is rarely exact)"
            )
        return text + "; they agree"


def agreement(lidar: Trajectory, odometry: Trajectory) -> Agreement | None:
    """The comparison over the shared time span (None where they share under two poses or the odometry is still)."""
    lo, hi = max(lidar.t[0], odometry.t[0]), min(lidar.t[-1], odometry.t[-1])
    if hi <= lo:
        return None
    own, ref = lidar.slice(lo, hi), odometry.slice(lo, hi)
    if len(own) < 2 or len(ref) < 2:
        return None
    length, turned = ref.path_length(), turning(ref)
    if length < 1e-3 and turned < 1e-3:
        return None
    return Agreement(
        own.path_length() / max(length, 1e-9),
        turning(own) / max(turned, 1e-9),
        trajectory_error(own, ref).ate_rmse,
        length,
        turned,
    )


def sideways_share(trajectory: Trajectory) -> float:
    """The share of a trajectory's travel across its heading (0 for a wheeled base driving as it should)."""
    step = np.diff(trajectory.poses[:, :2], axis=0)
    heading = trajectory.poses[:-1, 2]
    across = np.abs(-step[:, 0] * np.sin(heading) + step[:, 1] * np.cos(heading))
    total = float(np.sum(np.hypot(step[:, 0], step[:, 1])))
    return float(np.sum(across)) / total if total > 0.05 else 0.0


def backwards_share(trajectory: Trajectory, commands: Commands | None) -> float | None:
    """Of the travel made while the commands said forward or reverse, the share made the other way
    (near 1 for a lidar mounted backwards and taken to face forward); None without such commands."""
    if commands is None or len(commands) == 0 or len(trajectory) < 3:
        return None
    step = np.diff(trajectory.poses[:, :2], axis=0)
    heading = trajectory.poses[:-1, 2]
    along = step[:, 0] * np.cos(heading) + step[:, 1] * np.sin(heading)
    commanded = commands.at(0.5 * (trajectory.t[1:] + trajectory.t[:-1]))[:, 0]
    driven = np.abs(commanded) > 0.02
    total = float(np.sum(np.abs(along[driven])))
    if total < 0.05:
        return None
    return float(np.sum(np.abs(along[driven & (np.sign(along) != np.sign(commanded))]))) / total


def mounting_notes(trajectory: Trajectory, commands: Commands | None, assumed: str) -> list[str]:
    """What the motion says about a mounting that was assumed, not read (``assumed`` names the assumption)."""
    notes = []
    share = sideways_share(trajectory)
    if share > SIDEWAYS:
        notes.append(
            f"the trajectory moves sideways ({100 * share:.0f}% of its travel across its heading), which a wheeled "
            f"base cannot: the {assumed} is likely wrong (a lidar turned by 90 degrees?); give --extrinsic"
        )
    back = backwards_share(trajectory, commands)
    if back is not None and back > 0.5:
        notes.append(
            f"the robot moves against its commands ({100 * back:.0f}% of its commanded travel the other way): the "
            f"{assumed} is likely wrong (a lidar mounted backwards, yaw 180 degrees?); give --extrinsic"
        )
    if not notes:
        notes.append(f"the motion agrees with the {assumed}: it drives along its heading")
    return notes
