"""``mplog eval TRAJECTORY --gt BAG``: ATE and yaw error of a trajectory against a bag's ground truth."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.app import app


@app.command("eval")
def evaluate(
    trajectory: Annotated[Path, typer.Argument(help="A TUM trajectory (trajectory.tum from mplog extract).")],
    gt: Annotated[Path, typer.Option("--gt", help="The bag holding the ground truth.")],
    gt_topic: Annotated[
        str | None, typer.Option("--gt-topic", help="Ground-truth Odometry topic [default: /ground_truth].")
    ] = None,
    clock: str = options.CLOCK,
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
) -> None:
    """Print the ATE RMSE (after SE(2) alignment) and the yaw RMSE against the ground truth."""
    from mplog.geometry import se3_to_se2
    from mplog.io.bag import open_bag
    from mplog.io.clock import choose_clocks
    from mplog.io.series import read_poses
    from mplog.io.topics import choose_ground_truth_topic
    from mplog.io.tum import read_tum
    from mplog.odometry.accuracy import trajectory_error
    from mplog.timeseries import Trajectory

    t, poses = read_tum(trajectory)
    with open_bag(gt) as bag:
        topic = choose_ground_truth_topic(bag, gt_topic).topic
        gt_t, gt_poses = read_poses(bag, topic, choose_clocks(bag, [topic], clock)[topic.name].clock)
    result = trajectory_error(Trajectory(t, se3_to_se2(poses)), Trajectory(gt_t, se3_to_se2(gt_poses)))
    if as_json:
        typer.echo(json.dumps({"trajectory": str(trajectory), "ground_truth": topic.name, **result.to_dict()}))
        return
    typer.echo(
        f"ATE RMSE {result.ate_rmse * 100:.2f} cm (max {result.ate_max * 100:.2f} cm), "
        f"yaw RMSE {math.degrees(result.yaw_rmse):.3f} deg over {result.poses} poses "
        f"({result.duration:.1f} s) against {topic.name}"
    )
