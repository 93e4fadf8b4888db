"""Normal navigation in the simulator: move_base with a grid global planner and the DWA, on wheel odometry.

``run_dwa`` drives one ``NavigationTask`` in DART at the DWA's control rate (20 Hz) until move_base says
the goal is reached, gives up, or the time limit comes, and records the run in the shared ``mplog.run``
format (and, on request, its MCAP log).

The global planner is navfn on costmap_2d's costs (``mplog.baseline.global_planner``): cells within the
footprint's inscribed radius of an obstacle are forbidden, those between the inscribed and the circumscribed
radius and beyond cost more the nearer they are, and the robot's own cell is cleared, so it plans from
wherever the robot stands outside the inscribed radius. The plan ends exactly at the goal, as navfn's does.

The DWA forward-simulates the nominal unicycle and knows nothing of faults. Its twist reaches the wheels
through a diff-drive layer calibrated once on the healthy robot (``mplog.baseline.calibration``): the
robot's own controller turns twists into wheel speeds on the nominal track, so the baseline sends it
``track_scale`` times the yaw rate it wants, which yields exactly the wheel speeds of the effective track,
as Jackal's diff_drive_controller with its wheel separation multiplier would. Feedback is any of the shared
localizers (``mplog.localization``): wheel odometry on the same effective track (the default), the
simulator's pose, or KISS-ICP on the simulated VLP-16 (as a real stack localizes with its lidar, AMCL or lidar
odometry); the velocity the DWA starts its window from is wheel odometry's in every case, as move_base reads it
from the odometry topic.

Stopping: the DWA's ``xy_goal_tolerance`` is the task's ``stop_tolerance``, the same stop rule every navigator
gets; success is judged afterwards on the true pose against the task's ``xy_tolerance``. Compute time: the
simulation holds still while move_base computes a cycle, then runs one control period of the command.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from mplog.baseline.calibration import TrackCalibration, default_calibration
from mplog.baseline.dwa import DwaSettings
from mplog.baseline.global_planner import GlobalPlanner
from mplog.baseline.local_costmap import CostmapSettings, LocalCostmap
from mplog.baseline.local_planner import LocalPlanner
from mplog.baseline.move_base import MoveBase, MoveBaseSettings
from mplog.errors import ConfigError
from mplog.geometry import FloatArray
from mplog.localization import LOCALIZATIONS, GroundTruth, Localizer, WheelOdometryLocalizer, localizer_for
from mplog.odometry.wheel import WheelOdometry
from mplog.planning.costmap import Costmap
from mplog.sim.rest import come_to_rest
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.timeseries import Commands, Trajectory

if TYPE_CHECKING:
    from mplog.sim.record import SimRecord
    from mplog.sim.run_log import RunLog

Localization = Literal["wheel-odometry", "ground-truth", "kiss-icp"]


def run_dwa(
    task: NavigationTask,
    *,
    log: Path | None = None,
    on_progress: Callable[[float], None] | None = None,
    localization: str | Localizer = "wheel-odometry",
    calibration: TrackCalibration | None = None,
    dwa: DwaSettings | None = None,
    move_base: MoveBaseSettings | None = None,
    costmap: CostmapSettings | None = None,
) -> RunResult:
    """Drive ``task`` with normal navigation and return its result.

    ``localization``: a localizer, or its name (``mplog.localization.LOCALIZATIONS``). ``dwa`` defaults to
    dwa_local_planner's defaults with the robot's limits and the task's stop tolerance as ``xy_goal_tolerance``;
    ``calibration`` to ``default_calibration``. An unreachable goal raises ``PlanningError`` before the
    run starts; planning failures during the run are move_base's to handle.
    """
    from mplog.sim.dart_robot import SkidSteerSim

    if isinstance(localization, str) and localization not in LOCALIZATIONS:
        raise ConfigError(f"baseline localization '{localization}': use one of {', '.join(LOCALIZATIONS)}")
    wall_start = time.perf_counter()
    robot, goal = task.robot, np.asarray(task.goal, dtype=float)
    calibration = calibration or default_calibration(robot)
    scale = calibration.track_scale
    localizer: Localizer
    if localization == "wheel-odometry":  # the robot's odometry on this run's calibration
        localizer = WheelOdometryLocalizer(robot, scale)
    else:
        localizer = localizer_for(localization, task) if isinstance(localization, str) else localization
    dwa = dwa or DwaSettings.for_robot(robot, scale, xy_goal_tolerance=task.stop_tolerance)
    move_base = move_base or MoveBaseSettings()
    local_costmap = LocalCostmap(Costmap.from_world(task.world, robot.footprint_radius), robot.footprint, costmap)
    global_planner = GlobalPlanner(local_costmap, goal)
    global_planner.plan(task.start)  # an unreachable goal is the user's to fix, not a run outcome

    clock = [0.0]
    events: list[dict[str, Any]] = []
    plans: list[dict[str, Any]] = []

    def make_plan(pose: FloatArray) -> FloatArray:
        path = global_planner.plan(pose)
        plan = np.concatenate([path.xy, goal[None, :]])
        poses = with_headings(plan)
        record = {"t": clock[0], "length": path.length, "cost": path.cost, "planning_time": path.planning_time}
        plans.append({**record, "poses": poses})
        if run_log is not None:
            run_log.plan(clock[0], np.full(len(plan), clock[0]), poses)
        return plan

    def on_event(t: float, doc: dict[str, Any]) -> None:
        events.append({"t": t, **doc})
        if run_log is not None:
            run_log.event(t, doc)

    sim = SkidSteerSim(robot, task.world, task.faults, start=task.start)
    odometry = WheelOdometry(robot, scale, task.start)  # the twist move_base reads from the odometry topic
    navigator = MoveBase(move_base, LocalPlanner(dwa, local_costmap), make_plan, on_event)
    period = dwa.sim_period
    sent: list[tuple[float, float, float]] = []
    believed: list[tuple[float, FloatArray]] = []
    cycle_times: list[float] = []
    end_reason = "time limit"
    run_log: RunLog | None = None
    with contextlib.ExitStack() as stack:
        if log is not None:
            from mplog.sim.run_log import RunLog

            lidar = localizer.name == "kiss-icp"
            run_log = stack.enter_context(RunLog(log, task.truth("dwa", localizer.name), robot.lidar_extrinsic, lidar))
            if lidar:
                localizer.scan_sink = run_log.scan  # type: ignore[attr-defined]
        pose = localizer.start(sim)
        if sim.time > 0.0:  # the localizer let the robot stand still a moment (a first scan)
            sent.append((0.0, 0.0, 0.0))
            odometry.update(sim.record)
        # Stop when less than half a DART step is left: the simulator cannot step for less.
        while task.time_limit - sim.time > 0.5 * sim.time_step:
            t = clock[0] = sim.time
            pose = localizer.pose(sim)
            believed.append((t, pose))
            tick = time.perf_counter()
            cycle = navigator.cycle(t, pose, odometry.twist)
            cycle_times.append(time.perf_counter() - tick)
            if cycle.done:
                end_reason = cycle.outcome
                break
            sent.append((t, cycle.v, cycle.w))
            chunk = sim.step(cycle.v, cycle.w * scale, min(period, task.time_limit - t))
            odometry.update(chunk)
            record_cycle(run_log, on_progress, t, cycle.v, cycle.w, pose, chunk, sim.time - t)
        cycles = len(sent)
        come_to_rest(sim, sent, run_log)

    t_sent, v_sent, w_sent = np.array(sent, dtype=float).reshape(-1, 3).T
    details = {
        "outcome": end_reason,
        "cycles": cycles,
        "cycle_time": {"mean": float(np.mean(cycle_times or [0.0])), "max": float(np.max(cycle_times or [0.0]))},
        "plans": plans,
        "local_planner_failures": navigator.local_failures,
        "recoveries": navigator.recoveries_run,
        "events": events,
        "global_planner": {"potential_time": global_planner.potential_time, **asdict(global_planner.settings)},
        "calibration": {"source": calibration.source or "measured for this run", **calibration.to_dict()},
        "settings": {"dwa": asdict(dwa), "move_base": asdict(move_base), "costmap": asdict(local_costmap.settings)},
    }
    return RunResult.from_record(
        task,
        "dwa",
        sim.record,
        Commands(t_sent, v_sent, w_sent),
        localization=localizer.name,
        estimate=None if isinstance(localizer, GroundTruth) or not believed else _trajectory(believed),
        end_reason=end_reason,
        wall_time=time.perf_counter() - wall_start,
        details=details,
    )


def _trajectory(believed: list[tuple[float, FloatArray]]) -> Trajectory:
    return Trajectory(np.array([t for t, _ in believed]), np.stack([p for _, p in believed]))


def record_cycle(
    run_log: RunLog | None,
    on_progress: Callable[[float], None] | None,
    t: float,
    v: float,
    w: float,
    pose: FloatArray,
    chunk: SimRecord,
    elapsed: float,
) -> None:
    """One control cycle of a baseline into its run log (command, belief, the simulated states) and progress
    (``elapsed`` simulated seconds)."""
    if run_log is not None:
        run_log.command(t, v, w)
        run_log.localization(t, pose)
        run_log.states(chunk)
        run_log.flush()
    if on_progress is not None:
        on_progress(elapsed)


def with_headings(xy: FloatArray) -> FloatArray:
    """(N, 3) plan poses facing along the path (the last keeps its predecessor's heading)."""
    step = np.diff(xy, axis=0)
    yaw = np.arctan2(step[:, 1], step[:, 0]) if len(step) else np.zeros(0)
    yaw = np.concatenate([yaw, yaw[-1:] if len(yaw) else [0.0]])
    return np.column_stack([xy, yaw])
