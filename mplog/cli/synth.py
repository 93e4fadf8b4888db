"""``mplog synth``: synthesize a log (a bag) of the simulated robot driving in a world."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from mplog.cli import options
from mplog.cli.app import app
from mplog.cli.option_groups import grouped

if TYPE_CHECKING:
    from mplog.sim.habits import LogHabits

DURATION = typer.Option(
    None,
    "--duration",
    help="Simulated seconds to record. Default: 60 with the scripted teleop, the last row's time with --commands.",
)
COMMANDS = typer.Option(
    None, "--commands", help="A CSV command script (header t,v,w) to replay instead of the scripted teleop."
)
AZIMUTH_STEP = typer.Option(0.2, "--azimuth-step", help="Lidar azimuth step in degrees (0.2 is the VLP-16 at 10 Hz).")
FORMAT = typer.Option(
    None,
    "--format",
    help="Bag format: mcap (rosbag2 MCAP), db3 (rosbag2 sqlite3) or bag1 (ROS 1). Default: from --output.",
)
STAMPED = typer.Option(False, "--stamped", help="Write /cmd_vel as geometry_msgs/msg/TwistStamped instead of Twist.")
LIDAR_DROPOUT = typer.Option(
    False,
    "--lidar-dropout",
    help="Drop lidar returns as a real VLP-16 misses them: about 10%, more at low intensity (grazing hits) and long "
    "range.",
)
DROP_SCANS = typer.Option(0.0, "--drop-scans", help="Probability (0 to 1) that a whole scan is missing from the log.")
STAMP_JITTER = typer.Option(
    0.0, "--stamp-jitter", help="Seconds (1-sigma) of noise on the header stamps of scans, stamped commands and IMU."
)
LIDAR_CLOCK_OFFSET = typer.Option(
    0.0, "--lidar-clock-offset", help="Seconds added to every scan's header stamp (the lidar's clock runs apart)."
)
JOYSTICK = typer.Option(
    False,
    "--joystick",
    help="Commands as unstamped Twist at an irregular rate (20 to 150 ms apart), as a joystick sends.",
)
TWIST_MUX = typer.Option(
    False,
    "--twist-mux",
    help="Commands through a twist_mux: /joy_teleop/cmd_vel drives, /cmd_vel (navigation) is overridden, the output "
    "is /jackal_velocity_controller/cmd_vel.",
)
FROZEN_STAMPS = typer.Option(
    None,
    "--frozen-stamps",
    metavar="TOPIC",
    help="A topic whose driver stamps every message with one frozen time (e.g. /velodyne_points).",
)
IMU = typer.Option(False, "--imu", help="Add /imu/data (sensor_msgs/Imu, 50 Hz): gravity and gyro with noise and bias.")
OUTPUT = typer.Option(
    None,
    "--output",
    "-o",
    help="The bag file to write (.mcap, .db3 or .bag). Default: synth.mcap (or synth.db3, synth.bag).",
)


@dataclass(frozen=True)
class HabitOptions:
    """The sensor and log habits of real robots, each off by default (``mplog.sim.habits.LogHabits``)."""

    lidar_dropout: bool = LIDAR_DROPOUT
    drop_scans: float = DROP_SCANS
    stamp_jitter: float = STAMP_JITTER
    lidar_clock_offset: float = LIDAR_CLOCK_OFFSET
    joystick: bool = JOYSTICK
    twist_mux: bool = TWIST_MUX
    frozen_stamps: str | None = FROZEN_STAMPS
    imu: bool = IMU

    def habits(self) -> LogHabits:
        from mplog.sim.habits import LogHabits

        return LogHabits(
            lidar_dropout=self.lidar_dropout,
            scan_drop=self.drop_scans,
            stamp_jitter=self.stamp_jitter,
            lidar_clock_offset=self.lidar_clock_offset,
            joystick=self.joystick,
            twist_mux=self.twist_mux,
            frozen_stamps=self.frozen_stamps,
            imu=self.imu,
        )


synth_app = typer.Typer(
    help="Synthesize a log (a bag) of the simulated robot, or a whole fleet of them (mplog synth fleet).",
    context_settings={"help_option_names": ["-h", "--help"]},
)
app.add_typer(synth_app, name="synth")


@synth_app.callback(invoke_without_command=True)
@grouped
def synth(
    ctx: typer.Context,
    world: str = options.WORLD,
    robot: str = options.ROBOT,
    duration: float = DURATION,
    seed: int = options.SEED,
    fault: list[str] = options.FAULT,
    faults_file: Path = options.FAULTS_FILE,
    commands: Path = COMMANDS,
    azimuth_step: float = AZIMUTH_STEP,
    fmt: str = FORMAT,
    stamped: bool = STAMPED,
    habits: HabitOptions = HabitOptions(),
    output: Path = OUTPUT,
) -> None:
    """Drive the simulated robot (scripted teleop or a command script) and write the bag its sensors would give."""
    if ctx.invoked_subcommand is not None:
        return
    from mplog.io.bag_writer import BAG_FORMATS, bag_format_for
    from mplog.io.commands_csv import read_commands_csv
    from mplog.progress import task
    from mplog.robot import Robot
    from mplog.sim.lidar import Vlp16
    from mplog.sim.synth import SynthSettings, synthesize
    from mplog.world import World

    output = output if output is not None else Path(f"synth{BAG_FORMATS[fmt or 'mcap']}")
    fmt = bag_format_for(output, fmt)
    script = read_commands_csv(commands) if commands is not None else None
    if duration is None:
        duration = float(script.t[-1]) if script is not None else 60.0
    settings = SynthSettings(
        world=World.load(world),
        robot=Robot.load(robot),
        duration=duration,
        seed=seed,
        faults=options.faults_from_options(faults_file, fault),
        commands=script,
        commands_source=str(commands or ""),
        lidar=Vlp16(azimuth_step_deg=azimuth_step),
        stamped=stamped,
        habits=habits.habits(),
    )
    with task("synth (simulated s)", total=settings.duration, unit="s") as advance:
        summary = synthesize(settings, output, fmt, on_progress=advance)
    typer.echo(summary.describe())


@synth_app.command("fleet")
def synth_fleet(
    output: Annotated[Path, typer.Option("--output", "-o", help="The fleet folder: ROBOT/dayNN.mcap, manifest.csv.")],
    robots: Annotated[
        int, typer.Option("--robots", help="Robots: healthy, tyre losing 1% a day, weak motor, in turn.")
    ] = 3,
    days: Annotated[
        int, typer.Option("--days", help="Days, one log per robot and day (the first 2 stay healthy).")
    ] = 8,
    duration: Annotated[float, typer.Option("--duration", help="Simulated seconds per log.")] = 20.0,
    azimuth_step: Annotated[
        float,
        typer.Option(
            "--azimuth-step", help="Lidar azimuth step in degrees (2: coarser makes KISS-ICP drift in the lab world)."
        ),
    ] = 2.0,
    world: str = options.WORLD,
    robot: str = options.ROBOT,
    seed: int = options.SEED,
) -> None:
    """A simulated fleet: each robot's daily logs with a degradation developing over the days, and a manifest."""
    from mplog.progress import task
    from mplog.robot import Robot
    from mplog.sim.fleet import plan_fleet, synthesize_fleet
    from mplog.sim.lidar import Vlp16
    from mplog.sim.synth import SynthSettings
    from mplog.world import World

    plan_fleet(robots, days)
    base = SynthSettings(
        world=World.load(world),
        robot=Robot.load(robot),
        duration=duration,
        seed=seed,
        lidar=Vlp16(azimuth_step_deg=azimuth_step),
    )
    with task("synth fleet (logs)", total=robots * days) as advance:
        plan = synthesize_fleet(base, robots, days, output, on_log=advance)
    size = sum(p.stat().st_size for p in output.rglob("*.mcap"))
    histories = ", ".join(
        f"{r.name} {r.history}" + (f" from day {r.start_day}" if r.start_day is not None else "") for r in plan
    )
    typer.echo(f"{output}: {robots * days} logs ({size / 1e6:.1f} MB), manifest.csv; {histories}")
