"""Which topics of a bag hold the scans, the commands, the wheel odometry, the transforms and the ground truth.

Topics are found by type; where several could serve, the usual names win (``/velodyne_points``,
``/cmd_vel``...), then the busiest topic, then the first name in order, and the choice says what else
was there and which option picks another. A topic the user names must exist and have a usable type.

A lidar is taken as a ROS user would take it: its scans in the sensor's own frame. A point cloud already
in a fixed frame (``odom``, ``map``: a Neato's ``/projected_stable_scan``) has the robot's motion taken out,
so lidar odometry on it would see a robot standing still; such a cloud is never the lidar.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass, replace

from mplog.errors import BagError
from mplog.io.bag import Bag, TopicInfo
from mplog.io.messages import (
    COMMAND_TYPES,
    LASER_SCAN,
    ODOMETRY,
    POINTCLOUD2,
    POSE_TYPES,
    SCAN_TYPES,
    SCAN_TYPES_3D,
    TF_TYPES,
    TWIST,
    TWIST_STAMPED,
)

SCAN_NAMES = ("/velodyne_points", "/points", "/points_raw", "/lidar/points", "/velodyne_packets", "/scan", "/base_scan")
MUX_OUTPUTS = ("/cmd_vel_mux/output", "/twist_mux/cmd_vel", "/cmd_vel_out", "/mobile_base/commands/velocity")
"""The output topics of yocs_cmd_vel_mux, twist_mux and the TurtleBot's mux: what reaches the base."""
CONTROLLER_INPUT = "_velocity_controller/cmd_vel"
"""The ending of a ros_control diff-drive controller's input (``/jackal_velocity_controller/cmd_vel``)."""
COMMAND_NAMES = (*MUX_OUTPUTS, "/cmd_vel")
GROUND_TRUTH_NAMES = ("/ground_truth", "/ground_truth/odom", "/base_pose_ground_truth", "/gt")
ODOMETRY_NAMES = ("/odom", "/wheel_odom", "/odometry/wheel", "/mobile_base/odom", "/wheel/odometry")
"""Wheel odometry's usual topics (``/odom`` of a TurtleBot, a Neato, a Kobuki), before any other Odometry."""
CONTROLLER_ODOMETRY = "_velocity_controller/odom"
"""The ending of a ros_control diff-drive controller's odometry (``/husky_velocity_controller/odom``)."""
FUSED_ODOMETRY_NAMES = ("/odometry/filtered", "/odom/filtered", "/odom_combined")
"""robot_localization's and robot_pose_ekf's outputs: wheel odometry fused with an IMU, taken only after the rest."""
TF_STATIC = "/tf_static"
TF = "/tf"
FIXED_FRAMES = ("odom", "map", "world", "earth", "odom_combined")
"""Frames that do not move with the robot (REP-105): a cloud stamped in one has had the motion taken out."""


@dataclass(frozen=True)
class TopicChoice:
    topic: TopicInfo
    others: tuple[str, ...] = ()
    """Other topics that could have served."""
    option: str = ""
    """The option that picks another topic."""
    reason: str = ""
    """Why this topic, where several could serve."""
    by_motion: bool = False
    """No name tells which of several command topics drove the robot: the one whose commands best explain
    the motion is to be taken (``extraction`` decides once the trajectory is known)."""

    def note(self, role: str) -> str:
        """A one-line account of the choice, naming the alternatives."""
        text = f"{role}: {self.topic.name} ({self.topic.msgtype}, {self.topic.count} messages)"
        if self.reason:
            text += f", {self.reason}"
        if self.others:
            text += f"; also possible: {', '.join(self.others)} (choose with {self.option})"
        return text


def _rank(topic: TopicInfo, names: Sequence[str], types: Sequence[str]) -> tuple[int, int, int, str]:
    """Sort key: a usual name first (in its order), then type order, then more messages, then by name."""
    name_rank = names.index(topic.name) if topic.name in names else len(names)
    return name_rank, types.index(topic.msgtype), -topic.count, topic.name


def _named(bag: Bag, name: str, types: Sequence[str], option: str, role: str) -> TopicInfo:
    if name not in bag.topics:
        usable = [t.name for t in bag.topics_of_type(types)]
        hint = f"topics that could serve: {', '.join(usable)}" if usable else "the bag has no topic of such a type"
        raise BagError(f"{option} {name}: no such topic in {bag.path}; {hint}")
    topic = bag.topics[name]
    if topic.msgtype not in types:
        usable = [t.name for t in bag.topics_of_type(types)]
        hint = f"; topics that could serve: {', '.join(usable)}" if usable else ""
        raise BagError(f"{option} {name} is a {topic.msgtype} topic; {role} must be {' or '.join(types)}{hint}")
    if topic.count == 0:
        raise BagError(f"{option} {name} has no messages in {bag.path}")
    return topic


def _choose(
    bag: Bag,
    requested: str | None,
    types: Sequence[str],
    names: Sequence[str],
    option: str,
    role: str,
    exclude: Collection[str] = (),
) -> TopicChoice | None:
    if requested:
        return TopicChoice(_named(bag, requested, types, option, role))
    usable = (t for t in bag.topics_of_type(types) if t.count > 0 and t.name not in exclude)
    candidates = sorted(usable, key=lambda t: _rank(t, names, types))
    if not candidates:
        return None
    return TopicChoice(candidates[0], tuple(t.name for t in candidates[1:]), option)


def is_fixed_frame(frame_id: str) -> bool:
    """Whether a frame stays put while the robot moves (``odom``, ``map``, a namespaced ``robot1/odom``)."""
    name = frame_id.strip("/").rsplit("/", 1)[-1]
    return name in FIXED_FRAMES


def first_frame(bag: Bag, topic: str) -> str | None:
    """The header frame of a topic's first message (None where it cannot be read)."""
    if not bag.topics[topic].readable:
        return None
    for _, _, msg in bag.messages([topic]):
        header = getattr(msg, "header", None)
        return None if header is None else str(header.frame_id)
    return None


def _fixed_frame_clouds(bag: Bag) -> dict[str, str]:
    """PointCloud2 topics whose points are in a fixed frame, with that frame."""
    out = {}
    for topic in bag.topics_of_type((POINTCLOUD2,)):
        frame = first_frame(bag, topic.name) if topic.count else None
        if frame is not None and is_fixed_frame(frame):
            out[topic.name] = frame
    return out


def choose_scan_topic(bag: Bag, requested: str | None = None) -> TopicChoice | None:
    """The lidar topic (PointCloud2 preferred over raw Velodyne packets, and a 3D lidar's topic whatever its
    name over a planar LaserScan), or None if the bag has none. Clouds in a fixed frame are left out (and
    refused when named): the choice's reason says they were."""
    fixed = _fixed_frame_clouds(bag)
    if requested:
        if requested in fixed:
            raise BagError(
                f"--scan-topic {requested}: its points are in the fixed frame {fixed[requested]!r}, with the robot's "
                "motion already taken out, so lidar odometry cannot run on it; name the lidar's own topic"
            )
        return _choose(bag, requested, SCAN_TYPES, SCAN_NAMES, "--scan-topic", "scans")
    choice = _choose(bag, None, SCAN_TYPES_3D, SCAN_NAMES, "--scan-topic", "scans", exclude=fixed)
    planar = _choose(bag, None, (LASER_SCAN,), SCAN_NAMES, "--scan-topic", "scans")
    if choice is None or planar is None:
        choice = choice or planar
    else:
        choice = replace(choice, others=(*choice.others, planar.topic.name, *planar.others))
    if choice is not None and fixed:
        left_out = ", ".join(f"{name} (in {frame})" for name, frame in sorted(fixed.items()))
        reason = f"in the sensor's frame; left out: {left_out}, already in a fixed frame"
        choice = replace(choice, reason=f"{choice.reason}; {reason}" if choice.reason else reason)
    return choice


def choose_odometry_topic(bag: Bag, requested: str | None = None) -> TopicChoice | None:
    """The wheel odometry (nav_msgs/Odometry): the usual names, then a base controller's, then the busiest, a
    filtered (IMU-fused) one last; never a ground-truth topic. None where the bag has none."""
    if requested:
        return _choose(bag, requested, (ODOMETRY,), (), "--odom-topic", "wheel odometry")
    candidates = [t for t in bag.topics_of_type((ODOMETRY,)) if t.count > 1 and t.name not in GROUND_TRUTH_NAMES]
    if not candidates:
        return None

    def rank(topic: TopicInfo) -> tuple[int, int, str]:
        if topic.name in ODOMETRY_NAMES:
            return ODOMETRY_NAMES.index(topic.name), -topic.count, topic.name
        if topic.name.endswith(CONTROLLER_ODOMETRY):
            return len(ODOMETRY_NAMES), -topic.count, topic.name
        return len(ODOMETRY_NAMES) + 1 + (topic.name in FUSED_ODOMETRY_NAMES), -topic.count, topic.name

    ranked = sorted(candidates, key=rank)
    return TopicChoice(ranked[0], tuple(t.name for t in ranked[1:]), "--odom-topic")


def choose_command_topic(bag: Bag, requested: str | None = None) -> TopicChoice | None:
    """The velocity command topic that drove the robot. Only a named topic may be an Odometry (its twist
    standing in). Of several (a twist_mux's teleop, navigation and safety inputs and its output), the
    mux output wins, then a base controller's input, then ``/cmd_vel`` (where a mux's output or the
    controller's input usually is); where no name tells, the choice is left to the motion (``by_motion``)."""
    if requested:
        return _choose(bag, requested, COMMAND_TYPES, COMMAND_NAMES, "--cmd-topic", "commands")
    choice = _choose(bag, None, (TWIST, TWIST_STAMPED), COMMAND_NAMES, "--cmd-topic", "commands")
    if choice is None or not choice.others:
        return choice
    name = choice.topic.name
    if name in MUX_OUTPUTS:
        return replace(choice, reason="the velocity multiplexer's output, what reaches the base")
    controller = [t for t in (choice.topic.name, *choice.others) if t.endswith(CONTROLLER_INPUT)]
    if controller:
        topic = bag.topics[controller[0]]
        others = tuple(t for t in (name, *choice.others) if t != topic.name)
        return TopicChoice(topic, others, "--cmd-topic", "the base controller's input, what reaches the wheels")
    if name == "/cmd_vel":
        return replace(choice, reason="the usual topic of a mux's output and a base controller's input")
    return replace(choice, reason="the one whose commands best explain the motion", by_motion=True)


def choose_pose_topic(bag: Bag, requested: str) -> TopicChoice:
    """A localization topic the user names with ``--pose-topic``."""
    choice = _choose(bag, requested, POSE_TYPES, (), "--pose-topic", "poses")
    assert choice is not None
    return choice


def choose_ground_truth_topic(bag: Bag, requested: str | None = None) -> TopicChoice:
    """The ground-truth Odometry (``/ground_truth`` and the like)."""
    choice = _choose(bag, requested, (ODOMETRY,), GROUND_TRUTH_NAMES, "--gt-topic", "ground truth")
    if choice is None or (requested is None and choice.topic.name not in GROUND_TRUTH_NAMES):
        odoms = [t.name for t in bag.topics_of_type((ODOMETRY,))]
        hint = f"name one of {', '.join(odoms)} with --gt-topic" if odoms else "the bag has no nav_msgs/Odometry topic"
        raise BagError(f"{bag.path}: no ground-truth topic found ({', '.join(GROUND_TRUTH_NAMES)}); {hint}")
    return choice


def tf_topics(bag: Bag) -> list[TopicInfo]:
    """``/tf_static`` and ``/tf`` where the bag has them with a tf type (a ROS 1 robot publishes its mounting on
    ``/tf``), the static one first."""
    found = [bag.topics.get(name) for name in (TF_STATIC, TF)]
    return [t for t in found if t is not None and t.msgtype in TF_TYPES and t.count > 0 and t.readable]
