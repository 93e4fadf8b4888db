"""Open-loop verification: replay a plan's command schedule in DART, under faults, and compare step by step.

The robot starts at rest at the plan's start; every step's commands are held for their ``dt`` back to back,
whatever happens (open loop, as the paper executes a plan); then the robot is told to stop and given
``STOP_TIME`` seconds to come to rest. Each step is compared twice with what the plan expected:

- **relative**: the motion from where the step really started to where it really ended, against the
  primitive's own end pose (what CCDMP judges: did the primitive do what it promised?);
- **map frame**: where the step really ended, against where the plan expected it to end (errors
  accumulate here).

At the end, the distance from where the robot came to rest to the goal. The result is a ``RunResult``
(planner ``open-loop``) whose ``details`` hold the steps, so it reads like any other run.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mplog.adapt.consistency import ConsistencySettings, ccdmp, end_pose_error
from mplog.geometry import FloatArray, se2_relative
from mplog.planning.plan import Plan
from mplog.primitives.primitive import MotionPrimitive
from mplog.provenance import short
from mplog.sim.record import SimRecord
from mplog.sim.rest import come_to_rest
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.timeseries import Commands
from mplog.world import World

PLANNER = "open-loop"


@dataclass(frozen=True)
class StepCheck:
    """One plan step: what was expected and what the robot did."""

    index: int
    cluster_id: int
    t_start: float
    t_end: float
    planned_start: FloatArray
    actual_start: FloatArray
    expected_end: FloatArray
    """Map frame, from the plan."""
    actual_end: FloatArray
    expected_motion: FloatArray
    """The primitive's end pose relative to its start."""
    actual_motion: FloatArray
    """The motion achieved, relative to where the step really started."""
    motion_error: tuple[float, float]
    """Metres and radians between the two motions (CCDMP's measure)."""
    map_error: tuple[float, float]
    """Metres and radians between the expected and the actual end in the map frame."""
    consistent: bool
    """Whether CCDMP calls the motion consistent with the primitive."""
    collided: bool

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Verification:
    plan: Plan
    steps: tuple[StepCheck, ...]
    run: RunResult

    @property
    def consistent_steps(self) -> int:
        return sum(s.consistent for s in self.steps)

    def describe(self) -> str:
        run = self.run
        worst = max((s.motion_error[0] for s in self.steps), default=0.0)
        x, y, _ = run.end_point
        return (
            f"verified {len(self.steps)} steps open loop ({run.faults.describe()}): {self.consistent_steps} consistent "
            f"with their primitive (worst {worst:.3f} m); came to rest at ({x:.2f}, {y:.2f}), "
            f"{run.distance_to_goal:.3f} m from the goal ({'within' if run.success else 'outside'} "
            f"{run.xy_tolerance:g} m){', collided' if run.collided else ''}"
        )


def observed_primitive(commands: FloatArray, dt: FloatArray, start: FloatArray, poses: FloatArray) -> MotionPrimitive:
    """The MP the robot really drove: the commands sent and the poses after each sample, relative to ``start``."""
    return MotionPrimitive(commands=commands, dt=dt, path=se2_relative(start, poses), source="observed")


def verify_plan(
    plan: Plan,
    task: NavigationTask,
    consistency: ConsistencySettings | None = None,
    log: str | Path | None = None,
    on_progress: Callable[[float], None] | None = None,
) -> Verification:
    """Replay ``plan`` open loop in a simulator built from ``task`` (its world, robot and faults).

    ``task.start`` and ``task.goal`` should be the plan's; ``log`` names the run's MCAP to write
    (``mplog.sim.run_log``); ``on_progress`` gets the simulated seconds of each step.
    """
    from mplog.sim.dart_robot import SkidSteerSim

    consistency = consistency or ConsistencySettings()
    wall = time.perf_counter()
    sim = SkidSteerSim(task.robot, task.world, task.faults, start=tuple(plan.start))
    sent: list[tuple[float, float, float]] = []
    checks = []
    for i, step in enumerate(plan.steps):
        t0, start = sim.time, np.array(sim.pose)
        poses, hit = [], False
        for (v, w), dt in zip(step.commands, step.dt, strict=True):
            sent.append((sim.time, float(v), float(w)))
            hit |= sim.step(float(v), float(w), float(dt)).collided
            poses.append(sim.pose)
        observed = observed_primitive(step.commands, step.dt, start, np.array(poses))
        expected = se2_relative(step.start_pose, step.end_pose)
        checks.append(
            StepCheck(
                index=i,
                cluster_id=step.cluster_id,
                t_start=t0,
                t_end=sim.time,
                planned_start=step.start_pose,
                actual_start=start,
                expected_end=step.end_pose,
                actual_end=np.array(poses[-1]),
                expected_motion=expected,
                actual_motion=observed.end_pose,
                motion_error=end_pose_error(expected, observed.end_pose),
                map_error=end_pose_error(step.end_pose, poses[-1]),
                consistent=ccdmp(expected, observed.end_pose, consistency),
                collided=hit,
            )
        )
        if on_progress is not None:
            on_progress(step.duration)
    come_to_rest(sim, sent)
    t, v, w = (np.array(c) for c in zip(*sent, strict=True))
    if log is not None:
        _write_log(log, task, plan, sim.record, sent)
    run = RunResult.from_record(
        task,
        PLANNER,
        sim.record,
        Commands(t, v, w),
        end_reason="plan replayed",
        inputs={"plan": {k: short(v) for k, v in plan.planned_on.items() if v is not None}},
        wall_time=time.perf_counter() - wall,
        details={
            "consistency": consistency.to_dict(),
            "plan": {"length": plan.length, "expected_duration": plan.duration, "end_pose": plan.end_pose},
            "steps": [c.to_dict() for c in checks],
            "planned_path": {"t": plan.times(), "poses": plan.poses()},
        },
    )
    return Verification(plan, tuple(checks), run)


def _write_log(
    path: str | Path, task: NavigationTask, plan: Plan, record: SimRecord, sent: list[tuple[float, float, float]]
) -> None:
    from mplog.sim.run_log import RunLog

    with RunLog(path, task.truth(PLANNER, "none (open loop)"), task.robot.lidar_extrinsic) as log:
        log.plan(0.0, plan.times(), plan.poses())
        for t, v, w in sent:
            log.command(t, v, w)
        log.states(record)


def write_verification(
    verification: Verification, output: str | Path, plot: str | Path | None = None, world: World | None = None
) -> list[Path]:
    """The result JSON (``mplog.run``), and on request the figure (on ``world``, default the run's by name)."""
    written = [verification.run.save(output)]
    if plot is not None:
        from mplog.adapt.plot import plot_run

        planned = verification.plan.poses()
        written.append(plot_run(plot, verification.run, planned=planned, world=world, title=verification.describe()))
    return written
