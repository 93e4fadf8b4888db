"""``mplog extract BAG``: trajectory, map and motion primitives from a bag."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.app import app
from mplog.text import counted


@app.command()
def extract(
    bag: Annotated[Path, typer.Argument(help="A bag: .mcap, .db3 or .bag file, or a rosbag2 folder.")],
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Output folder (default: <bag name>-extract).")
    ] = None,
    smooth: Annotated[
        float, typer.Option("--smooth", help="Seconds of the local fit that smooths the odometry (0: raw poses).")
    ] = 1.1,
    voxel_size: Annotated[float, typer.Option("--voxel-size", help="KISS-ICP voxel size in metres.")] = 0.5,
    no_deskew: Annotated[
        bool, typer.Option("--no-deskew", help="Register scans rigidly even where points carry times.")
    ] = False,
    threads: Annotated[
        int,
        typer.Option(
            "--threads", help="KISS-ICP registration threads: 0 every core; 1 repeats bit for bit, but slower."
        ),
    ] = 0,
    mp_duration: Annotated[float, typer.Option("--mp-duration", help="Seconds per motion primitive.")] = 1.0,
    mp_samples: Annotated[
        int, typer.Option("--mp-samples", help="Samples K of command and path per motion primitive.")
    ] = 5,
    resolution: float = options.RESOLUTION,
    map_min_height: Annotated[
        float, typer.Option("--map-min-height", help="Obstacles start this high above the floor.")
    ] = 0.10,
    map_max_height: Annotated[
        float, typer.Option("--map-max-height", help="Obstacles end this high above the floor.")
    ] = 1.5,
    no_library: Annotated[
        bool, typer.Option("--no-library", help="Do not cluster the primitives into library.json (mplog cluster).")
    ] = False,
    clusters: Annotated[
        int | None, typer.Option("--clusters", help="Aim the library at about this many clusters (default: median).")
    ] = None,
    robot: str = options.ROBOT,
    scan_topic: str | None = options.SCAN_TOPIC,
    cmd_topic: str | None = options.CMD_TOPIC,
    pose_topic: str | None = options.POSE_TOPIC,
    clock: str = options.CLOCK,
    extrinsic: options.Extrinsic | None = options.EXTRINSIC,
    base_frame: str = options.BASE_FRAME,
    localization: str = options.LOG_LOCALIZATION,
) -> None:
    """Recover the trajectory (KISS-ICP), the occupancy map and the motion primitives of a bag."""
    from mplog.errors import InputError
    from mplog.extraction import ExtractOptions, adopt_robot, extract, learn_library, write_outputs
    from mplog.odometry.lidar import OdometryConfig
    from mplog.odometry.occupancy import MapConfig
    from mplog.primitives.cluster import ClusterSettings
    from mplog.primitives.extract import ExtractConfig
    from mplog.robot import Robot

    if not (voxel_size > 0 and mp_duration > 0 and mp_samples >= 1 and resolution > 0 and smooth >= 0):
        raise InputError("--voxel-size, --mp-duration, --mp-samples, --resolution must be positive, --smooth >= 0")
    if threads < 0:
        raise InputError(f"--threads must be 0 (every core) or a positive count, got {threads}")
    if not map_max_height > map_min_height:
        raise InputError("--map-max-height must be above --map-min-height")
    settings = ExtractOptions(
        **options.input_options(scan_topic, cmd_topic, pose_topic, clock, extrinsic, base_frame, localization),
        smooth=smooth,
        odometry=OdometryConfig(voxel_size=voxel_size, deskew=not no_deskew, threads=threads),
        map=MapConfig(resolution=resolution, min_height=map_min_height, max_height=map_max_height),
        primitives=ExtractConfig(duration=mp_duration, samples=mp_samples),
    )
    robot_description = Robot.load(robot)
    result = extract(bag, settings)
    out = output if output is not None else Path(f"{bag.name.split('.')[0]}-extract")
    learned = None
    robot_description = adopt_robot(result, robot_description)
    if not no_library:
        learned = learn_library(result, out, ClusterSettings(clusters=clusters), robot_description)
    write_outputs(result, out, learned, robot_description)
    from rich.console import Console

    err = Console(stderr=True, highlight=False, soft_wrap=True)
    for note in result.notes:
        err.print(f"note: {note}")
    s = result.summary
    prims = "no motion primitives" if result.primitives is None else f"{len(result.primitives)} motion primitives"
    if learned is not None:
        prims += f" in {counted(len(learned), 'cluster')}"
    rate = s["scans"]["read"] / max(s["timings"]["total_extract"], 1e-9)
    typer.echo(
        f"{out}: {s['trajectory']['poses']} poses over {s['trajectory']['duration']:.1f} s "
        f"({s['trajectory']['path_length']:.2f} m), {prims}, "
        f"{'a map' if result.grid is not None else 'no map'}; {s['scans']['read']} scans at {rate:.1f} scans/s"
    )
