"""Which topics of a bag hold the scans, the commands, the static transforms and the ground truth.

Topics are found by type; where several could serve, the usual names win (``/velodyne_points``,
``/cmd_vel``...), then the busiest topic, then the first name in order, and the choice says what else
was there and which option picks another. A topic the user names must exist and have a usable type.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from mplog.errors import BagError
from mplog.io.bag import Bag, TopicInfo
from mplog.io.messages import (
    COMMAND_TYPES,
    LASER_SCAN,
    ODOMETRY,
    POSE_TYPES,
    SCAN_TYPES,
    SCAN_TYPES_3D,
    TF_MESSAGE,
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
TF_STATIC = "/tf_static"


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
    bag: Bag, requested: str | None, types: Sequence[str], names: Sequence[str], option: str, role: str
) -> TopicChoice | None:
    if requested:
        return TopicChoice(_named(bag, requested, types, option, role))
    candidates = sorted((t for t in bag.topics_of_type(types) if t.count > 0), key=lambda t: _rank(t, names, types))
    if not candidates:
        return None
    return TopicChoice(candidates[0], tuple(t.name for t in candidates[1:]), option)


def choose_scan_topic(bag: Bag, requested: str | None = None) -> TopicChoice | None:
    """The lidar topic (PointCloud2 preferred over raw Velodyne packets, and a 3D lidar's topic whatever its
    name over a planar LaserScan), or None if the bag has none."""
    if requested:
        return _choose(bag, requested, SCAN_TYPES, SCAN_NAMES, "--scan-topic", "scans")
    choice = _choose(bag, None, SCAN_TYPES_3D, SCAN_NAMES, "--scan-topic", "scans")
    planar = _choose(bag, None, (LASER_SCAN,), SCAN_NAMES, "--scan-topic", "scans")
    if choice is None or planar is None:
        return choice or planar
    return replace(choice, others=(*choice.others, planar.topic.name, *planar.others))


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


def tf_static_topic(bag: Bag) -> TopicInfo | None:
    """``/tf_static`` if the bag has it with the right type."""
    topic = bag.topics.get(TF_STATIC)
    return topic if topic is not None and topic.msgtype == TF_MESSAGE and topic.count > 0 else None
