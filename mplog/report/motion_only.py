"""The report on a log without commands: what its motion alone says, and what it cannot.

Degradation is the gap between what a robot was told and what it did. A log with no command topic, or whose
only "commands" are its odometry's own measured twist, has no such gap to measure: the twist explains the
motion perfectly because it is the motion. Its report therefore judges nothing and says so in its verdict
(never "no degradation found"); it gives what the motion shows (how far, how fast, how sharply the robot
turned, the top speeds it held) and lists what it would take commands to tell.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mplog import __version__
from mplog.io.atomic import write_text
from mplog.io.jsonfile import write_document
from mplog.learned_limits import learn_limits
from mplog.report import figures
from mplog.report.document import REPORT_FORMAT_VERSION
from mplog.report.html import report_html
from mplog.report.inputs import LogData
from mplog.report.verdict import Unknown, Verdict
from mplog.robot import Robot

CANNOT_TELL = (
    ("speed_cap", "whether either side's wheels are capped below their commands"),
    ("radius_ratio", "whether the wheel radii differ (a soft tyre)"),
    ("track_scale", "whether the robot turns less than it is told (a payload, wheel scrub)"),
    ("speed_gain", "whether it drives faster or slower than commanded"),
    ("lag", "how long it takes to respond to a command"),
)


@dataclass(frozen=True)
class MotionReportResult:
    verdict: Verdict
    markdown: Path
    html: Path
    json: Path
    figures: tuple[Path, ...]


def why_no_commands(log: LogData) -> str:
    """Why this log's commands cannot be compared with its motion."""
    if log.commands_kind == "measured twist":
        return (
            "its only commands are its odometry's own measured twist, which explains the motion perfectly because it "
            "is the motion"
        )
    return "it has no velocity commands (no geometry_msgs/Twist or TwistStamped topic)"


def make_motion_report(
    log: LogData, output: str | Path, robot: Robot, command: str = "", seed: int = 0
) -> MotionReportResult:
    """Write ``report.md``, ``report.html``, ``report.json`` and the trajectory figure for a log without commands."""
    output = Path(output)
    why = why_no_commands(log)
    cannot = tuple(Unknown(kind, "", f"cannot tell {what}") for kind, what in CANNOT_TELL)
    sentence = (
        f"Not judged: {why}, so nothing about how the robot responds to commands can be told from it; "
        "give a log with the commands that were sent (--cmd-topic) to judge it."
    )
    verdict = Verdict(False, sentence, (), "none: the log has no commands to compare the motion with", cannot)
    t = log.trajectory
    limits = learn_limits(t, None)
    turned = float(np.sum(np.abs(np.diff(np.unwrap(t.poses[:, 2]))))) if len(t) > 1 else 0.0
    figure = "trajectory.png"
    figures.trajectory_figure(t, log.grid, output / figure, log.name)
    caption = "The trajectory on the log's map." if log.grid is not None else "The trajectory."
    lines = [f"# Report: {log.name}", "", f"**Verdict.** {sentence}", ""]
    lines += [
        f"Log: `{log.source}`, {t.duration:.0f} s, trajectory from {log.localization}. "
        + (f"**Robot assumed:** {robot.assumed}. " if robot.assumed else f"Robot: `{robot.name}`. ")
        + "Without commands the robot's description is not checked against anything.",
        "",
        "## What the motion shows",
        "",
        f"- {t.path_length():.1f} m driven and {turned:.1f} rad turned over {t.duration:.0f} s.",
    ]
    if limits is not None:
        lines += [f"- {sentence_}." for sentence_ in limits.sentences()]
    lines += [
        "",
        "## What it cannot tell without commands",
        "",
        *(f"- {u.text[0].upper()}{u.text[1:]}." for u in cannot),
    ]
    lines += ["", "## Figures", "", f"![{caption}]({figure})", "", f"*{caption}*", ""]
    lines += [f"mplog {__version__}" + (f"; `{command}`" if command else "") + f"; seed {seed}.", ""]
    text = "\n".join(lines)
    markdown = write_text(output / "report.md", text)
    html = write_text(
        output / "report.html", report_html(text, output, ((figure, caption),), verdict.status, f"Report: {log.name}")
    )
    body: dict[str, Any] = {
        "command": command,
        "seed": seed,
        "verdict": verdict.to_dict() | {"status": "not judged"},
        "why_not_judged": why,
        "log": {
            "name": log.name,
            "source": log.source,
            "localization": log.localization,
            "duration": t.duration,
            "path_length": t.path_length(),
            "turned": turned,
            "commands": log.commands_kind,
        },
        "robot": {"name": robot.name, "assumed": robot.assumed or None},
        "limits": None if limits is None else limits.to_dict(),
        "figures": [{"file": figure, "caption": caption}],
    }
    doc = write_document(output / "report.json", "report", REPORT_FORMAT_VERSION, body)
    return MotionReportResult(verdict, markdown, html, doc, (output / figure,))
