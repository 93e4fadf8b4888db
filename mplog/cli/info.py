"""``mplog info BAG``: what a bag holds and which topics ``mplog extract`` would use."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.app import app


@app.command()
def info(
    bag: Annotated[Path, typer.Argument(help="A bag: .mcap, .db3 or .bag file, or a rosbag2 folder.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print the overview as JSON instead of a table.")] = False,
    scan_topic: str | None = options.SCAN_TOPIC,
    cmd_topic: str | None = options.CMD_TOPIC,
    pose_topic: str | None = options.POSE_TOPIC,
    clock: str = options.CLOCK,
    extrinsic: options.Extrinsic | None = options.EXTRINSIC,
    base_frame: str = options.BASE_FRAME,
    robot: str = options.ROBOT,
) -> None:
    """Topics, types, counts, rates and duration of a bag, and the topics and clocks extract would use
    (with the same input options as extract; --extrinsic, --base-frame and --robot are checked and shown)."""
    from mplog.io.overview import bag_overview
    from mplog.robot import Robot

    inputs = options.input_options(scan_topic, cmd_topic, pose_topic, clock, extrinsic, base_frame)
    robot_description = Robot.load(robot)
    overview = bag_overview(bag, scan_topic, cmd_topic, pose_topic, clock)
    overview["inputs"] = {**inputs, "robot": robot_description.name}
    if as_json:
        typer.echo(json.dumps(overview, indent=1))
        return
    from rich.console import Console
    from rich.table import Table

    # Off a terminal rich would cut the table at 80 columns, and with it the topic names people copy.
    console = Console(highlight=False, width=None if sys.stdout.isatty() else 1_000)
    table = Table(title=f"{bag} ({overview['storage']}, {overview['duration']:.2f} s)", title_justify="left")
    for column, justify in (("topic", "left"), ("type", "left"), ("count", "right"), ("Hz", "right")):
        table.add_column(column, justify=justify)  # type: ignore[arg-type]
    for t in overview["topics"]:
        rate = "" if t["rate_hz"] is None else f"{t['rate_hz']:.1f}"
        kind = t["type"] if t["readable"] else f"{t['type']} (no definition)"
        table.add_row(t["name"], kind, str(t["count"]), rate)
    console.print(table)
    for note in overview["notes"]:
        console.print(f"note: {note}")
    uses = overview["extract_would_use"]
    for role in ("scans", "commands", "poses", "ground_truth"):
        choice = uses[role]
        if role == "poses" and choice is None:
            continue
        text = "none" if choice is None else f"{choice['topic']} ({choice['type']})"
        if choice and choice["reason"]:
            text += f", {choice['reason']}"
        if choice is None and role == "scans":
            text += f": {uses['scans_missing']}"
        if choice and choice["alternatives"]:
            text += f"; also possible: {', '.join(choice['alternatives'])}"
        console.print(f"{role.replace('_', ' ')}: {text}")
    for name, decision in uses["clocks"].items():
        console.print(f"clock of {name}: {decision['clock']} ({decision['reason']})")
    if "first_scan" in overview:
        s = overview["first_scan"]
        times = f"per-point times over {s['sweep_seconds'] * 1000:.1f} ms" if s["per_point_times"] else "no point times"
        console.print(f"first scan: {s['points']} points in frame {s['frame_id'] or '(none)'}, {times}")
    console.print(f"{overview['messages']} messages from {overview['start']:.3f} to {overview['end']:.3f} s")
