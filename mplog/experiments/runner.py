"""Run both navigators on the same tasks: normal navigation (``dwa``) and ours (``mp``), in one process or two.

Every run starts from its own fresh copy of the healthy library, so a run's result depends only on its
task, the library and the localization, never on which runs came before or on which worker ran it: the
process pool (``jobs``) changes the wall time, not the results.

Localization (``--localization``): ``ground-truth`` gives both navigators the simulator's pose, so the
comparison is of the planners alone; ``onboard`` gives each what it would have on the robot: ours KISS-ICP on
the simulated VLP-16 (the paper localized with lidar, BLAM), the baseline wheel odometry.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np

from mplog.errors import ConfigError
from mplog.primitives.library import Library
from mplog.sim.run_result import NavigationTask, RunResult

METHODS = ("dwa", "mp")
"""Normal navigation (move_base with DWA, ``mplog.baseline``) and ours (adaptive MPs, ``mplog.adapt``)."""
METHOD_NAMES = {"dwa": "normal navigation (move_base + DWA)", "mp": "ours (adaptive MPs)"}
LOCALIZATIONS = ("ground-truth", "onboard")
LIDAR_AZIMUTH_STEP = 1.0
"""Degrees between the simulated VLP-16's firings when ours localizes on board (as in the healthy log)."""


@dataclass(frozen=True)
class Trial:
    """One task both methods drive; ``meta`` says what it stands for (condition, fault family, ...)."""

    name: str
    task: NavigationTask
    meta: dict[str, Any]


def check_localization(localization: str) -> None:
    if localization not in LOCALIZATIONS:
        raise ConfigError(f"--localization must be one of {', '.join(LOCALIZATIONS)}, got '{localization}'")


def run_method(method: str, task: NavigationTask, library: dict[str, Any], localization: str) -> RunResult:
    """One run of ``method`` on ``task``; ``library`` is a library document (a fresh copy is adapted)."""
    if method == "dwa":
        from mplog.baseline import run_dwa

        return run_dwa(task, localization="ground-truth" if localization == "ground-truth" else "wheel-odometry")
    from mplog.adapt.localization import GroundTruth, LidarLocalizer
    from mplog.adapt.navigate import run_adaptive
    from mplog.odometry.lidar import OdometryConfig
    from mplog.sim.lidar import Vlp16

    localizer: Any = GroundTruth()
    if localization == "onboard":
        rng = np.random.default_rng(task.seed)
        lidar = Vlp16(azimuth_step_deg=LIDAR_AZIMUTH_STEP)
        localizer = LidarLocalizer(task.world, task.robot, rng, lidar, OdometryConfig(threads=1))  # repeatable
    return run_adaptive(task, Library.from_dict(library), localizer=localizer)


def run_trials(
    trials: Sequence[Trial],
    library: Library,
    localization: str = "ground-truth",
    jobs: int = 1,
    on_run: Callable[[Trial, str, RunResult], None] | None = None,
) -> list[dict[str, RunResult]]:
    """Both methods on every trial, in trial order: ``[{"dwa": run, "mp": run}, ...]``.

    ``jobs`` > 1 runs that many processes; ``on_run`` is called as each run finishes (for progress).
    """
    check_localization(localization)
    if jobs < 1:
        raise ConfigError(f"--jobs must be at least 1, got {jobs}")
    doc = library.to_dict()
    work = [(i, method) for i in range(len(trials)) for method in METHODS]
    results: list[dict[str, RunResult]] = [{} for _ in trials]

    def done(i: int, method: str, run: RunResult) -> None:
        results[i][method] = run
        if on_run is not None:
            on_run(trials[i], method, run)

    if jobs == 1:
        for i, method in work:
            done(i, method, run_method(method, trials[i].task, doc, localization))
        return results
    import multiprocessing

    # Spawned workers: DART and KISS-ICP are not fork-safe once the parent has used them.
    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(run_method, m, trials[i].task, doc, localization): (i, m) for i, m in work}
        for future in as_completed(futures):
            done(*futures[future], future.result())
    return [{m: r[m] for m in METHODS} for r in results]


def run_row(run: RunResult) -> dict[str, Any]:
    """A run's headline numbers and what its navigator did, JSON-ready (no trajectories)."""
    x, y, yaw = run.end_point
    row: dict[str, Any] = {
        "method": run.planner,
        "localization": run.localization,
        "success": run.success,
        "distance_to_goal": run.distance_to_goal,
        "end_point": [x, y, yaw],
        "path_length": run.path_length,
        "run_time": run.run_time,
        "end_reason": run.end_reason,
        "collision_samples": run.collision_samples,
        "wall_time": run.wall_time,
    }
    if "adaptation" in run.details:
        keep = ("steps", "upvotes", "downvotes", "candidates_born", "candidates_promoted", "clusters_disabled")
        row["adaptation"] = {k: run.details["adaptation"][k] for k in keep}
    if "recoveries" in run.details:
        row["recoveries"] = list(run.details["recoveries"])
        row["local_planner_failures"] = run.details["local_planner_failures"]
        failed = [e for e in run.details.get("events", []) if e.get("event") == "planning failed"]
        row["planning_failures"] = len(failed)
        row["last_planning_failure"] = failed[-1].get("reason", "") if failed else ""
    return row


def reason_kind(reason: str) -> str:
    """A run's end reason without its particulars (coordinates, counts): what to group runs by."""
    head = reason.split(":")[0].strip()
    return re.sub(r"\s+", " ", re.sub(r"\([^()]*\)", "", head)).strip() or "ended"


def state_at(run: RunResult, t: float) -> dict[str, Any]:
    """Where ``run`` was at simulated time ``t`` (clamped to the run): pose, distance to goal, path so far.

    The paper's Table I records move_base at the time our method ended.
    """
    traj = run.trajectory
    t = float(min(max(t, traj.t[0]), traj.t[-1]))
    upto = traj.slice(traj.t[0], t)
    pose = traj.interpolate(np.array([t]))[0]
    last = upto.poses[-1, :2] if len(upto) else pose[:2]
    length = upto.path_length() + float(np.hypot(*(pose[:2] - last)))
    return {
        "t": t,
        "end_point": pose,
        "distance_to_goal": float(math.hypot(pose[0] - run.goal[0], pose[1] - run.goal[1])),
        "path_length": length,
    }
