"""The bag-like log of a navigation run: a rosbag2 MCAP that ``mplog extract`` reads like any other log.

A navigator streams into it while it drives (``command``, ``states``, ``localization``, ``plan``,
``event``, ``scan``) and calls ``flush`` after each stretch it executed; messages are buffered and
written in time order, so the log never holds a run's scans in memory for longer than one stretch.

Topics (the same names and types as a synthesized log, ``mplog.sim.synth``, plus the navigator's own):

- ``/cmd_vel`` geometry_msgs/msg/Twist: every set point the navigator sent;
- ``/ground_truth`` nav_msgs/msg/Odometry, ``/joint_states`` and ``/mplog/wheel_commands``
  sensor_msgs/msg/JointState at 50 Hz: where the robot really was, what its wheels did and what its
  controller asked of them;
- ``/mplog/localization`` nav_msgs/msg/Odometry: the pose the navigator believed (zero twist);
- ``/mplog/plan`` nav_msgs/msg/Path: each plan when it was made;
- ``/mplog/events`` std_msgs/msg/String: one JSON object per event (a vote, a candidate born...);
- ``/velodyne_points`` sensor_msgs/msg/PointCloud2 only when the navigator localizes with the lidar;
- ``/tf_static`` and ``/mplog/truth`` (``mplog.truth``: world, robot, faults, seed, goal), latched.

``mplog extract RUN.mcap --pose-topic /ground_truth`` (or ``/mplog/localization``) cuts the run into
motion primitives; a log with scans can also go through KISS-ICP.
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mplog.geometry import FloatArray, se2_to_se3
from mplog.io.bag_writer import BagWriter
from mplog.io.jsonfile import dumps_document, dumps_line
from mplog.sim.record import SimRecord
from mplog.sim.synth import (
    BASE_FRAME,
    CMD_VEL,
    GROUND_TRUTH,
    JOINT_STATES,
    LIDAR_FRAME,
    MAP_FRAME,
    POINTS,
    STATE_RATE,
    TF_STATIC,
    TRUTH,
    WHEEL_COMMANDS,
    WHEEL_JOINTS,
    StateWindow,
    bag_ns,
)

LOCALIZATION = "/mplog/localization"
PLAN = "/mplog/plan"
EVENTS = "/mplog/events"


class RunLog:
    """One run's MCAP being written; use as a context manager.

    ``truth`` is the body of the ``mplog.truth`` document (world, robot, faults, seed, goal...);
    ``extrinsic`` is base_link -> velodyne (4 x 4); ``lidar`` adds the scan topic.
    """

    def __init__(self, path: str | Path, truth: dict[str, Any], extrinsic: ArrayLike, lidar: bool = False) -> None:
        self.path = Path(path)
        self.truth = truth
        self.extrinsic = np.asarray(extrinsic, dtype=float)
        self.lidar = lidar
        self._bag = BagWriter(self.path, "mcap")
        self._buffer: list[tuple[int, int, str, object]] = []
        self._states: StateWindow | None = None
        self._types: dict[str, str] = {}
        self._next_state = 0

    def __enter__(self) -> RunLog:
        bag = self._bag.__enter__()
        topics = {
            TRUTH: "std_msgs/msg/String",
            TF_STATIC: "tf2_msgs/msg/TFMessage",
            CMD_VEL: "geometry_msgs/msg/Twist",
            GROUND_TRUTH: "nav_msgs/msg/Odometry",
            JOINT_STATES: "sensor_msgs/msg/JointState",
            WHEEL_COMMANDS: "sensor_msgs/msg/JointState",
            LOCALIZATION: "nav_msgs/msg/Odometry",
            PLAN: "nav_msgs/msg/Path",
            EVENTS: "std_msgs/msg/String",
        }
        if self.lidar:
            topics[POINTS] = "sensor_msgs/msg/PointCloud2"
        # The latched topics now; the others at their first message, so a run that sends none (a replay
        # has no localization or events) leaves no empty channel in the log.
        self._types = topics
        for topic in (TRUTH, TF_STATIC):
            bag.add_topic(topic, topics[topic], latched=True)
        m, ns = bag.messages, bag_ns(0.0)
        bag.write(TRUTH, ns, m.string(dumps_document("truth", 1, self.truth)))
        bag.write(TF_STATIC, ns, m.tf_message([m.transform_stamped(ns, BASE_FRAME, LIDAR_FRAME, self.extrinsic)]))
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if exc_type is None:
            self.flush()
        self._bag.__exit__(exc_type, exc, tb)

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic so far."""
        return self._bag.counts

    # --- what a navigator reports ----------------------------------------------------------------

    def command(self, t: float, v: float, w: float) -> None:
        """A twist set point sent at simulator time ``t``."""
        self._add(t, 0, CMD_VEL, self._bag.messages.twist(float(v), float(w)))

    def states(self, chunk: SimRecord) -> None:
        """The simulator's record of a stretch (consecutive chunks share their boundary sample): ground
        truth, wheel states and wheel commands on the 50 Hz grid."""
        if self._states is None:
            self._states = StateWindow(chunk)
        else:
            self._states.extend(chunk)
        k_end = int(np.floor(chunk.t[-1] * STATE_RATE + 1e-6))
        if k_end < self._next_state:
            return
        t = np.arange(self._next_state, k_end + 1) / STATE_RATE
        self._next_state = k_end + 1
        window, m = self._states, self._bag.messages
        poses, linear, angular = window.pose_twist_at(t)
        angles, speeds, wheel_cmds = window.wheels_at(t)
        for i, ti in enumerate(t.tolist()):
            ns = bag_ns(ti)
            self._add(ti, 1, GROUND_TRUTH, m.odometry(ns, MAP_FRAME, BASE_FRAME, poses[i], linear[i], angular[i]))
            self._add(ti, 2, JOINT_STATES, m.joint_state(ns, WHEEL_JOINTS, angles[i], speeds[i]))
            self._add(ti, 3, WHEEL_COMMANDS, m.joint_state(ns, WHEEL_JOINTS, [], wheel_cmds[i]))
        window.forget_before(float(t[-1]) - 2.0 / STATE_RATE)

    def localization(self, t: float, pose: ArrayLike) -> None:
        """The pose (x, y, yaw) the navigator believed at ``t``."""
        ns = bag_ns(t)
        transform = se2_to_se3(np.asarray(pose, dtype=float))
        msg = self._bag.messages.odometry(ns, MAP_FRAME, BASE_FRAME, transform, np.zeros(3), np.zeros(3))
        self._add(t, 4, LOCALIZATION, msg)

    def plan(self, t: float, times: ArrayLike, poses: ArrayLike) -> None:
        """A plan made at ``t``: its expected poses (N, 3) at expected times (N,) on the simulator's clock."""
        stamps = [bag_ns(float(ti)) for ti in np.asarray(times, dtype=float)]
        transforms = se2_to_se3(np.asarray(poses, dtype=float).reshape(-1, 3))
        self._add(t, 5, PLAN, self._bag.messages.path(bag_ns(t), MAP_FRAME, stamps, transforms))

    def event(self, t: float, doc: dict[str, Any]) -> None:
        """Something the navigator decided at ``t`` (a JSON-ready dict)."""
        self._add(t, 6, EVENTS, self._bag.messages.string(dumps_line({"t": t, **doc})))

    def scan(self, t0: float, points: FloatArray) -> None:
        """One lidar revolution that started at ``t0`` (the structured array ``mplog.sim.lidar`` makes)."""
        if not self.lidar:
            raise ValueError("this run log was opened without the lidar topic")
        self._add(t0, 7, POINTS, self._bag.messages.pointcloud2(bag_ns(t0), LIDAR_FRAME, points))

    def flush(self) -> None:
        """Write everything reported so far, in time order; later reports must not be earlier."""
        for ns, _, topic, message in sorted(self._buffer, key=lambda e: (e[0], e[1])):
            if topic not in self._bag.topics:
                self._bag.add_topic(topic, self._types[topic])
            self._bag.write(topic, ns, message)
        self._buffer.clear()

    def _add(self, t: float, order: int, topic: str, message: object) -> None:
        self._buffer.append((bag_ns(t), order, topic, message))
