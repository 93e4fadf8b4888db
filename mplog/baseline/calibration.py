"""The effective track width of a skid steer, measured once on the healthy robot.

A skid steer turns less than its wheel speeds say a differential drive would, because its wheels scrub
sideways; real controllers make up for it with a wheel separation multiplier (Jackal's
diff_drive_controller uses 1.5) in both directions: twist to wheel speeds, and wheel speeds to odometry.
The multiplier is measured here the way one measures it on a real robot: drive the healthy robot on the
floor through a set of turns, and compare the yaw rate its wheel commands stand for on the nominal track
with the yaw rate it really achieved (the simulator's ground truth). The least-squares ratio is the
``track_scale``; the effective track is ``track_scale * robot.track_width``.

Each turn is timed over a whole ``SWEEP`` of heading (half a turn) after it settles, not over a fixed time,
so that a floor with a preferred direction would be averaged over it; the simulator's tyre model has none
(``mplog.sim.tyre``), and the healthy Jackal turning on the spot makes 0.673 of the nominal yaw rate at
every heading (measured).

Where it is stored and why: a calibration is a measurement of one robot on one floor, not part of the
robot's description (which holds what its URDF and spec sheet say), so it is a file of its own, versioned
JSON ``mplog.calibration``. ``mplog calibrate`` writes one; the Jackal's ships in
``data/calibration/jackal.json`` and is what the baseline uses unless it is given another.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mplog.errors import ConfigError, InputError
from mplog.geometry import wrap_angle
from mplog.io.jsonfile import read_document, write_document
from mplog.resources import data_dir
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.sim.record import SimRecord

CALIBRATION_FORMAT_VERSION = 1
SPEEDS = (0.0, 0.5, 1.0)
"""m/s: forward speeds of the calibration turns (0 turns on the spot)."""
TURN_RATES = (0.5, 1.0, 2.0)
"""rad/s: commanded yaw rates of the calibration turns, each driven both ways."""
SETTLE = 1.0
"""Seconds at the start of each turn left out of the fit, so it measures the steady turn."""
SWEEP = math.pi
"""Radians of heading each turn is timed over after it settled (a whole number of quarter turns)."""
MAX_TURN_TIME = 60.0
"""Seconds a calibration turn may take before the robot is deemed not to turn."""


@dataclass(frozen=True)
class TurnSample:
    """One calibration turn: the twist set point, and the steady yaw rates (rad/s) it gave."""

    v: float
    w: float
    commanded_yaw_rate: float
    """What the controller's wheel commands stand for on the nominal track."""
    encoder_yaw_rate: float
    """What the wheels' measured speeds stand for on the nominal track."""
    achieved_yaw_rate: float
    """What the robot really did (ground truth)."""


@dataclass(frozen=True)
class TrackCalibration:
    """The measured track scale of one robot on one floor."""

    robot: str
    track_scale: float
    """Effective track over the nominal one, fitted on the commanded yaw rates."""
    encoder_track_scale: float
    """The same fit on the encoders' yaw rates (what odometry sees); close to ``track_scale`` when healthy."""
    friction: float
    """Ground-wheel friction of the floor it was measured on."""
    robot_description: dict[str, Any] = field(default_factory=dict)
    """The description (``Robot.to_dict``) of the robot it was measured on."""
    samples: tuple[TurnSample, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.track_scale) and self.track_scale > 0):
            raise ConfigError(f"calibration for '{self.robot}': track scale must be positive, got {self.track_scale}")

    def fits(self, robot: Robot) -> bool:
        """Whether this calibration was measured on a robot of exactly this description."""
        return self.robot_description == robot.to_dict()

    def effective_track(self, robot: Robot) -> float:
        """Metres: the track width a differential-drive model of this robot should use."""
        return self.track_scale * robot.track_width

    def describe(self) -> str:
        return (
            f"track scale {self.track_scale:.3f} (encoders {self.encoder_track_scale:.3f}) for '{self.robot}' "
            f"at friction {self.friction:g}, from {len(self.samples)} turns"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "robot": self.robot,
            "track_scale": self.track_scale,
            "encoder_track_scale": self.encoder_track_scale,
            "friction": self.friction,
            "robot_description": self.robot_description,
            "samples": [vars(s) for s in self.samples],
        }

    def save(self, path: str | Path) -> Path:
        return write_document(path, "calibration", CALIBRATION_FORMAT_VERSION, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> TrackCalibration:
        doc = read_document(path, "calibration", CALIBRATION_FORMAT_VERSION)
        try:
            return cls(
                robot=str(doc["robot"]),
                track_scale=float(doc["track_scale"]),
                encoder_track_scale=float(doc["encoder_track_scale"]),
                friction=float(doc["friction"]),
                robot_description=dict(doc.get("robot_description") or {}),
                samples=tuple(TurnSample(**{k: float(v) for k, v in s.items()}) for s in doc.get("samples", [])),
                source=str(path),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{path}: malformed mplog.calibration file ({exc})") from None


def fit_track_scale(model_yaw_rates: ArrayLike, achieved_yaw_rates: ArrayLike) -> float:
    """The scale ``s`` that best explains ``achieved = model / s`` in least squares (model: the yaw rate on
    the nominal track)."""
    model = np.asarray(model_yaw_rates, dtype=float).reshape(-1)
    achieved = np.asarray(achieved_yaw_rates, dtype=float).reshape(-1)
    if model.shape != achieved.shape or model.size == 0:
        raise InputError("track calibration needs as many achieved yaw rates as model ones, and at least one")
    turned = float(model @ achieved)
    if not (np.all(np.isfinite(model)) and np.all(np.isfinite(achieved)) and turned > 0):
        raise InputError("track calibration: the robot did not turn the way it was commanded; cannot fit a scale")
    return float(model @ model) / turned


def calibrate_track(
    robot: Robot,
    faults: Faults | None = None,
    speeds: Sequence[float] = SPEEDS,
    turn_rates: Sequence[float] = TURN_RATES,
    settle: float = SETTLE,
    sweep: float = SWEEP,
    on_progress: Callable[[int], None] | None = None,
) -> TrackCalibration:
    """Drive ``robot`` in DART on a bare floor through every speed x (+-) turn rate and fit the track scale.

    ``faults`` defaults to a healthy robot, which is what a calibration is for.
    """
    from mplog.sim.dart_robot import SkidSteerSim

    if not (settle >= 0 and sweep > 0):
        raise InputError(f"calibration turns need settle >= 0 s and a positive sweep, got {settle} and {sweep}")
    faults = faults or Faults()
    sim = SkidSteerSim(robot, None, faults)
    samples = []
    for v in speeds:
        for w in (sign * rate for rate in turn_rates for sign in (1.0, -1.0)):
            sim.reset((0.0, 0.0, 0.0))
            if settle > 0:
                sim.step(float(v), float(w), settle)
            start, turned = sim.time, 0.0
            while abs(turned) < sweep:
                if sim.time - start > MAX_TURN_TIME:
                    raise InputError(
                        f"calibration: at v={v:g} m/s, w={w:g} rad/s the robot turned {abs(turned):.2f} of "
                        f"{sweep:.2f} rad in {MAX_TURN_TIME:g} s; it does not turn as commanded"
                    )
                chunk = sim.step(float(v), float(w), 0.5)
                turned += float(np.sum(wrap_angle(np.diff(chunk.poses[:, 2]))))
            samples.append(_turn_sample(robot, sim.record, float(v), float(w), start, sweep))
            if on_progress is not None:
                on_progress(1)
    achieved = [s.achieved_yaw_rate for s in samples]
    return TrackCalibration(
        robot=robot.name,
        track_scale=fit_track_scale([s.commanded_yaw_rate for s in samples], achieved),
        encoder_track_scale=fit_track_scale([s.encoder_yaw_rate for s in samples], achieved),
        friction=faults.friction,
        robot_description=robot.to_dict(),
        samples=tuple(samples),
    )


def builtin_calibration(robot: Robot) -> TrackCalibration | None:
    """The calibration shipped for a built-in robot, if there is one measured on exactly this description."""
    path = data_dir() / "calibration" / f"{robot.name}.json"
    if not path.is_file():
        return None
    calibration = TrackCalibration.load(path)
    return calibration if calibration.fits(robot) else None


def default_calibration(robot: Robot) -> TrackCalibration:
    """The shipped calibration of this exact robot, or a fresh one measured now on the healthy robot."""
    return builtin_calibration(robot) or calibrate_track(robot)


def _turn_sample(robot: Robot, record: SimRecord, v: float, w: float, start: float, sweep: float) -> TurnSample:
    """The rates of one turn from ``start`` to the moment its heading had changed by ``sweep``."""
    after = record.t >= start
    t = record.t[after]
    turned = np.abs(np.unwrap(record.poses[after, 2]) - record.poses[after, 2][0])
    k = int(np.argmax(turned >= sweep))
    # The moment the sweep was completed, between samples k - 1 and k.
    end = t[k - 1] + (sweep - turned[k - 1]) / (turned[k] - turned[k - 1]) * (t[k] - t[k - 1])
    during = slice(0, k + 1)
    return TurnSample(
        v=v,
        w=w,
        commanded_yaw_rate=_nominal_yaw_rate(robot, record.wheel_cmd[after][during]),
        encoder_yaw_rate=_nominal_yaw_rate(robot, record.wheel_actual[after][during]),
        achieved_yaw_rate=float(np.sign(w) * sweep / (end - t[0])),
    )


def _nominal_yaw_rate(robot: Robot, wheel_speeds: np.ndarray) -> float:
    """Mean yaw rate (rad/s) that wheel speeds (N, 4; fl fr rl rr) stand for on the nominal track."""
    left = 0.5 * (wheel_speeds[:, 0] + wheel_speeds[:, 2])
    right = 0.5 * (wheel_speeds[:, 1] + wheel_speeds[:, 3])
    return float(np.mean(robot.wheel_speeds_to_twist(left, right)[:, 1]))
