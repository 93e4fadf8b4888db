"""``run_mppi``: a Nav2 robot with the MPPI controller drives one ``NavigationTask`` in DART.

The stack is the one ``mplog.baseline.mppi.nav2`` models (the default behaviour tree, NavFn replanning, the
controller server, the recoveries) over costmap_2d costs with Nav2's inflation, on the nominal model of the
robot: MPPI knows nothing of the faults. Its twist reaches the wheels through the same diff-drive layer as
the DWA baseline's (``track_scale`` times the yaw rate it wants, from the robot's track calibration), and
the velocity it starts from is wheel odometry's, as the controller server reads the odometry topic.

Where the pose comes from is a pose source (``mplog.localization.Localizer``: ``start(sim)`` and
``pose(sim)``): the simulator's (``ground-truth``), wheel odometry's (``wheel-odometry``), KISS-ICP on the
simulated VLP-16 (``kiss-icp``), or any such object. The simulation holds still while the stack computes,
as it does for every navigator here, so the controller's compute time never costs the robot; it is
measured (wall and CPU seconds per cycle) and reported beside the run.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mplog.baseline.calibration import TrackCalibration
from mplog.baseline.global_planner import GlobalPlanner
from mplog.baseline.local_costmap import LocalCostmap
from mplog.baseline.mppi.nav2 import Nav2, Nav2Settings
from mplog.baseline.mppi.optimizer import Optimizer
from mplog.baseline.mppi.settings import MppiSettings
from mplog.baseline.mppi.window import RollingWindow
from mplog.baseline.navigator import default_calibration, record_cycle, with_headings
from mplog.errors import ConfigError
from mplog.geometry import FloatArray
from mplog.localization import LidarLocalizer, Localizer, localizer_for
from mplog.odometry.wheel import WheelOdometry
from mplog.planning.costmap import Costmap
from mplog.sim.rest import come_to_rest
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.timeseries import Commands, Trajectory

if TYPE_CHECKING:
    from mplog.sim.run_log import RunLog

GOAL_APPROACH = 0.5
"""Metres of plan behind the goal whose direction gives the goal its heading (the goal has none of its own)."""


def run_mppi(
    task: NavigationTask,
    *,
    localization: str | Localizer = "wheel-odometry",
    log: Path | None = None,
    on_progress: Callable[[float], None] | None = None,
    settings: MppiSettings | None = None,
    nav2: Nav2Settings | None = None,
    stop_tolerance: float | None = None,
    calibration: TrackCalibration | None = None,
) -> RunResult:
    """Drive ``task`` with Nav2 and MPPI and return its result.

    ``settings`` defaults to ``MppiSettings.for_robot`` (Nav2's shipped parameters, the robot's limits);
    ``stop_tolerance`` is the goal checker's ``xy_goal_tolerance`` (default the task's ``stop_tolerance``, the stop
    rule every navigator gets); ``nav2`` the rest of
    the stack's parameters. The MPPI noise is drawn from a generator seeded with the task's seed, so a run
    repeats exactly. An unreachable goal raises ``PlanningError`` before the run starts.
    """
    from mplog.sim.dart_robot import SkidSteerSim

    wall_start = time.perf_counter()
    robot, goal = task.robot, np.asarray(task.goal, dtype=float)
    calibration = calibration or default_calibration(robot)
    scale = calibration.track_scale
    settings = settings or MppiSettings.for_robot(robot, scale)
    nav2 = nav2 or Nav2Settings()
    tolerance = task.stop_tolerance if stop_tolerance is None else float(stop_tolerance)
    if not (np.isfinite(tolerance) and tolerance >= 0):
        raise ConfigError(f"stop tolerance must be zero or positive, got {stop_tolerance}")
    nav2 = replace(nav2, xy_goal_tolerance=tolerance)
    costmap = LocalCostmap(Costmap.from_world(task.world, robot.footprint_radius), robot.footprint, nav2.costmap)
    global_planner = GlobalPlanner(costmap, goal)
    global_planner.plan(task.start)  # an unreachable goal is the user's to fix, not a run outcome

    sim = SkidSteerSim(robot, task.world, task.faults, start=task.start)
    odometry = WheelOdometry(robot, scale, task.start)
    source = localizer_for(localization, task) if isinstance(localization, str) else localization
    window = RollingWindow(costmap)
    optimizer = Optimizer(settings, window, np.random.default_rng(task.seed))
    clock = [0.0]
    events: list[dict[str, Any]] = []
    plans: list[dict[str, Any]] = []
    run_log: RunLog | None = None

    def make_plan(pose: FloatArray) -> FloatArray:
        path = global_planner.plan(pose)
        poses = with_headings(np.concatenate([path.xy, goal[None, :]]))
        poses[-1, 2] = _approach_heading(poses)
        plans.append({"t": clock[0], "length": path.length, "cost": path.cost, "poses": poses})
        if run_log is not None:
            run_log.plan(clock[0], np.full(len(poses), clock[0]), poses)
        return poses

    def on_event(t: float, doc: dict[str, Any]) -> None:
        events.append({"t": t, **doc})
        if run_log is not None:
            run_log.event(t, doc)

    navigator = Nav2(nav2, optimizer, costmap, make_plan, settings.controller_period, on_event)
    sent: list[tuple[float, float, float]] = []
    believed: list[tuple[float, FloatArray]] = []
    wall_times: list[float] = []
    cpu_times: list[float] = []
    end_reason = "time limit"
    with contextlib.ExitStack() as stack:
        if log is not None:
            from mplog.sim.run_log import RunLog

            lidar = isinstance(source, LidarLocalizer)
            run_log = stack.enter_context(RunLog(log, task.truth("mppi", source.name), robot.lidar_extrinsic, lidar))
            if lidar:
                source.scan_sink = run_log.scan  # type: ignore[attr-defined]
        pose = source.start(sim)
        # Stop when less than half a DART step is left: the simulator cannot step for less.
        while task.time_limit - sim.time > 0.5 * sim.time_step:
            t = clock[0] = sim.time
            if sim.time > 0:
                pose = source.pose(sim)
            believed.append((t, pose))
            wall, cpu = time.perf_counter(), time.process_time()
            cycle = navigator.cycle(t, pose, odometry.twist)
            if cycle.control is not None:
                wall_times.append(time.perf_counter() - wall)
                cpu_times.append(time.process_time() - cpu)
            if cycle.done:
                end_reason = cycle.outcome
                break
            sent.append((t, cycle.v, cycle.w))
            chunk = sim.step(cycle.v, cycle.w * scale, min(cycle.period, task.time_limit - t))
            odometry.update(chunk)
            record_cycle(run_log, on_progress, t, cycle.v, cycle.w, pose, chunk, sim.time - t)
        cycles = len(sent)
        come_to_rest(sim, sent, run_log)

    t_sent, v_sent, w_sent = np.array(sent, dtype=float).reshape(-1, 3).T
    estimate = None
    if source.name != "ground-truth":
        estimate = Trajectory(np.array([b[0] for b in believed]), np.stack([b[1] for b in believed]))
    details = {
        "outcome": end_reason,
        "cycles": cycles,
        "cycle_time": cycle_time_summary(wall_times, cpu_times, settings.batch_size, settings.time_steps),
        "plans": plans,
        "controller_failures": navigator.controller_failures,
        "recoveries": navigator.recoveries_run,
        "events": events,
        "calibration": {"source": calibration.source or "measured for this run", **calibration.to_dict()},
        "settings": {"mppi": settings.to_dict(), "nav2": asdict(nav2)},
        "compute_time_accounting": "the simulation holds still while the stack computes",
    }
    return RunResult.from_record(
        task,
        "mppi",
        sim.record,
        Commands(t_sent, v_sent, w_sent),
        localization=source.name,
        estimate=estimate,
        end_reason=end_reason,
        wall_time=time.perf_counter() - wall_start,
        details=details,
    )


def cycle_time_summary(wall: list[float], cpu: list[float], batch_size: int, time_steps: int) -> dict[str, Any]:
    """Median, 99th percentile and maximum seconds (wall and CPU) of the control cycles that ran the optimizer,
    and every cycle's, so benchmarks can pool runs."""
    w = np.asarray(wall or [0.0])
    c = np.asarray(cpu or [0.0])
    return {
        "cycles": len(wall),
        "batch_size": batch_size,
        "time_steps": time_steps,
        "median": float(np.median(w)),
        "p99": float(np.percentile(w, 99)),
        "max": float(w.max()),
        "mean": float(w.mean()),
        "cpu_median": float(np.median(c)),
        "cpu_p99": float(np.percentile(c, 99)),
        "wall_seconds": [float(x) for x in wall],
        "cpu_seconds": [float(x) for x in cpu],
    }


def _approach_heading(poses: FloatArray) -> float:
    """The direction from the plan point ``GOAL_APPROACH`` metres before the goal to the goal."""
    xy = poses[:, :2]
    back = np.hypot(*(xy - xy[-1]).T)
    before = np.flatnonzero(back >= GOAL_APPROACH)
    origin = xy[before[-1]] if before.size else xy[0]
    if np.allclose(origin, xy[-1]):
        return float(poses[-1, 2])
    dx, dy = xy[-1] - origin
    return float(np.arctan2(dy, dx))
