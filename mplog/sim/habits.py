"""Sensor and log habits of real robots, so that extraction is tested against what real logs do.

A synthesized log is clean unless asked: every beam returns, every scan arrives, every stamp is exact
and the commands are stamped at a steady 20 Hz on one topic. Each habit here is one ``mplog synth``
option, off by default, recorded in the log's ``/mplog/truth``:

- ``lidar_dropout``: missing returns, drawn per return with a probability that grows at low intensity
  (which already falls with grazing incidence, ``mplog.sim.lidar``) and at long range. Measured on a
  real indoor VLP-16 scan: a beam whose two neighbours in its ring returned is missing 9.8% of the time
  at their intensity 40 or more and 15.5% below 5; the range effect is not measurable indoors (a 9 m room),
  so beyond ``DROPOUT_FAR`` the probability rises linearly to 1 at the sensor's maximum range, as the
  datasheet's range falls for dark targets. The real scan's long gaps (beams blocked by the mount or with
  no target) depend on the site and are not modelled.
- ``scan_drop``: the probability that a whole scan is missing (a driver or recorder falling behind).
- ``stamp_jitter``: 1-sigma Gaussian noise (s) on the header stamps of the scans, the stamped commands and
  the IMU; the bag's receive times stay exact.
- ``lidar_clock_offset``: seconds added to every scan's header stamp (the lidar's own clock against the
  computer's), receive times exact.
- ``joystick``: commands as unstamped Twist at an irregular rate, as a joystick teleop publishes them
  (gaps of ``JOYSTICK_GAPS`` seconds, uniformly drawn); the robot acts on each command when it comes.
- ``twist_mux``: the commands through a twist_mux as on a Jackal: the teleop's ``/joy_teleop/cmd_vel``
  drives, a navigation stack's ``/cmd_vel`` is published but overridden, and the mux's output
  ``/jackal_velocity_controller/cmd_vel`` carries what drove.
- ``frozen_stamps``: a topic whose driver stamps every message with one frozen time (its first).
- ``imu``: ``/imu/data`` sensor_msgs/Imu at 50 Hz in ``base_link``: the specific force (gravity
  included) and the angular velocity with white noise and a constant bias per axis, no orientation
  (covariance -1, REP-145).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

from mplog.errors import ConfigError
from mplog.geometry import FloatArray

DROPOUT_BASE = 0.098
"""Probability that a bright return (intensity 40 or more) is missing (measured, see above)."""
DROPOUT_DARK = 0.155
"""Probability that a return of intensity 0 is missing; linear in between up to intensity ``DROPOUT_BRIGHT``."""
DROPOUT_BRIGHT = 40.0
DROPOUT_FAR = 50.0
"""Metres beyond which returns fade towards none at the sensor's maximum range."""
JOYSTICK_GAPS = (0.02, 0.15)
"""Seconds between two joystick commands, drawn uniformly on the 10 ms grid."""
IMU_GYRO_NOISE = 0.005
"""rad/s, 1-sigma white noise per gyro axis."""
IMU_GYRO_BIAS = 0.01
"""rad/s, 1-sigma of each gyro axis' constant bias (drawn once per log)."""
IMU_ACCEL_NOISE = 0.05
"""m/s^2, 1-sigma white noise per accelerometer axis."""
IMU_ACCEL_BIAS = 0.05
"""m/s^2, 1-sigma of each accelerometer axis' constant bias."""
MUX_INPUT = "/joy_teleop/cmd_vel"
MUX_OVERRIDDEN = "/cmd_vel"
MUX_OUTPUT = "/jackal_velocity_controller/cmd_vel"
MUX_OVERRIDDEN_COMMAND = (0.1, 0.3)
"""v (m/s), w (rad/s) the overridden navigation stack keeps sending (a recovery rotation), at 10 Hz."""


@dataclass(frozen=True)
class LogHabits:
    """Which habits a synthesized log has; the defaults are a clean log."""

    lidar_dropout: bool = False
    scan_drop: float = 0.0
    stamp_jitter: float = 0.0
    lidar_clock_offset: float = 0.0
    joystick: bool = False
    twist_mux: bool = False
    frozen_stamps: str | None = None
    imu: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.scan_drop) and 0.0 <= self.scan_drop < 1.0):
            raise ConfigError(f"--drop-scans {self.scan_drop:g}: give a probability from 0 up to (not including) 1")
        if not (math.isfinite(self.stamp_jitter) and 0.0 <= self.stamp_jitter <= 0.05):
            raise ConfigError(f"--stamp-jitter {self.stamp_jitter:g} s: give 0 to 0.05 s (half a scan period)")
        if not (math.isfinite(self.lidar_clock_offset) and abs(self.lidar_clock_offset) <= 10.0):
            raise ConfigError(f"--lidar-clock-offset {self.lidar_clock_offset:g} s: give -10 to 10 s")

    @property
    def is_clean(self) -> bool:
        return self == LogHabits()

    def check_topics(self, stamped_topics: tuple[str, ...]) -> None:
        """Refuse a frozen-stamps topic the log does not write with a header."""
        if self.frozen_stamps is not None and self.frozen_stamps not in stamped_topics:
            raise ConfigError(
                f"--frozen-stamps {self.frozen_stamps}: not a stamped topic of this log; give one of "
                f"{', '.join(stamped_topics)}"
            )

    def to_dict(self) -> dict[str, object]:
        d: dict[str, object] = asdict(self)
        if self.lidar_dropout:
            d["lidar_dropout_model"] = {
                "base": DROPOUT_BASE,
                "dark": DROPOUT_DARK,
                "bright_intensity": DROPOUT_BRIGHT,
                "far_range": DROPOUT_FAR,
            }
        if self.joystick:
            d["joystick_gaps"] = list(JOYSTICK_GAPS)
        if self.twist_mux:
            d["twist_mux"] = {"driving": MUX_INPUT, "overridden": MUX_OVERRIDDEN, "output": MUX_OUTPUT}
        if self.imu:
            d["imu_noise"] = {
                "gyro_noise": IMU_GYRO_NOISE,
                "gyro_bias": IMU_GYRO_BIAS,
                "accel_noise": IMU_ACCEL_NOISE,
                "accel_bias": IMU_ACCEL_BIAS,
            }
        return d


def dropout_keep(points: NDArray, max_range: float, rng: np.random.Generator) -> np.ndarray:
    """Which returns of a scan survive the dropout model (bool per point)."""
    intensity = np.asarray(points["intensity"], dtype=float)
    distance = np.sqrt(points["x"].astype(float) ** 2 + points["y"] ** 2 + points["z"] ** 2)
    dark = np.clip(1.0 - intensity / DROPOUT_BRIGHT, 0.0, 1.0)
    p = DROPOUT_BASE + (DROPOUT_DARK - DROPOUT_BASE) * dark
    far = np.clip((distance - DROPOUT_FAR) / (max_range - DROPOUT_FAR), 0.0, 1.0)
    p = p + (1.0 - p) * far
    return rng.random(len(points)) >= p


def joystick_times(t0: float, t1: float, next_time: float, rng: np.random.Generator) -> tuple[list[float], float]:
    """Joystick command times in [t0, t1) continuing from ``next_time``, and the next one after them."""
    times = []
    while next_time < t1 - 1e-9:
        times.append(next_time)
        gap = rng.integers(round(JOYSTICK_GAPS[0] * 100), round(JOYSTICK_GAPS[1] * 100) + 1) / 100.0
        next_time = round(next_time + gap, 9)
    return times, next_time


class Imu:
    """A body-mounted IMU's readings from the ground-truth motion, with white noise and constant biases."""

    def __init__(self, rng: np.random.Generator, gravity: float = 9.81) -> None:
        self.rng = rng
        self.gravity = np.array([0.0, 0.0, gravity])
        self.gyro_bias = rng.normal(0.0, IMU_GYRO_BIAS, 3)
        self.accel_bias = rng.normal(0.0, IMU_ACCEL_BIAS, 3)

    def readings(
        self, rotations: FloatArray, accelerations: FloatArray, angular: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Specific force and angular velocity (n, 3) in the body frame, from body rotations (n, 3, 3), world
        accelerations (n, 3) and body angular velocities (n, 3)."""
        n = len(rotations)
        force = np.einsum("nji,nj->ni", rotations, accelerations + self.gravity)
        force += self.accel_bias + self.rng.normal(0.0, IMU_ACCEL_NOISE, (n, 3))
        gyro = angular + self.gyro_bias + self.rng.normal(0.0, IMU_GYRO_NOISE, (n, 3))
        return force, gyro
