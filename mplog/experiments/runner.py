"""Run arms on the same tasks, in one process or several, and check that they ran under the same rules.

Every run starts from its own fresh copy of the libraries, so a run's result depends only on its task, the
arm and the localization, never on which runs came before or on which worker ran it: the process pool
(``jobs``) changes the wall time, not the results.

Localization (``--localization``), the same for every arm: ``ground-truth`` gives each the simulator's pose,
so the comparison is of the planners alone; ``onboard`` gives each KISS-ICP on the simulated VLP-16 (the
paper localized with lidar, and a real move_base stack with AMCL or lidar odometry); ``wheel-odometry`` gives
each the encoders.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from mplog.errors import ConfigError
from mplog.experiments.arms import ArmInput, run_arm
from mplog.experiments.fairness import check_same_rules, rules_of
from mplog.sim.run_result import NavigationTask, RunResult

LOCALIZATIONS = {"ground-truth": "ground-truth", "onboard": "kiss-icp", "wheel-odometry": "wheel-odometry"}
"""``--localization`` -> the localizer every arm gets (``mplog.localization``)."""


@dataclass(frozen=True)
class Trial:
    """One task every arm drives; ``meta`` says what it stands for (condition, fault family, ...)."""

    name: str
    task: NavigationTask
    meta: dict[str, Any]
    warmups: tuple[NavigationTask, ...] = ()
    """Earlier runs of the same robot, for an arm that keeps its library (``ours-kept``)."""


def check_localization(localization: str) -> str:
    """The localizer name ``--localization`` stands for; a one-line error for anything else."""
    if localization not in LOCALIZATIONS:
        raise ConfigError(f"--localization must be one of {', '.join(LOCALIZATIONS)}, got '{localization}'")
    return LOCALIZATIONS[localization]


def describe_localization(localization: str) -> str:
    return {
        "ground-truth": "the simulator's pose for every method",
        "onboard": "on board, KISS-ICP on the simulated VLP-16 for every method",
        "wheel-odometry": "wheel odometry (the encoders) for every method",
    }[localization]


def run_trials(
    trials: Sequence[Trial],
    arms: Sequence[str],
    inputs: ArmInput,
    jobs: int = 1,
    on_run: Callable[[int, str, RunResult], None] | None = None,
    skip: Callable[[int, str], bool] | None = None,
    scheduler: str | None = None,
) -> list[dict[str, RunResult]]:
    """Every arm on every trial, in trial order: ``[{arm: run, ...}, ...]``; each trial's runs checked for the same
    rules. ``inputs`` carries the localization and libraries (its task is replaced by each trial's).

    ``jobs`` > 1 runs that many processes; ``scheduler`` (a running Dask scheduler's address) runs every run as a
    Dask task on its workers instead, where a run whose worker dies is rerun by Dask. ``on_run(trial_index, arm,
    run)`` is called as each run finishes (to write it, for progress); ``skip(trial_index, arm)`` leaves runs out
    (already done), and those are absent.
    """
    if jobs < 1:
        raise ConfigError(f"--jobs must be at least 1, got {jobs}")
    if scheduler is not None and jobs > 1:
        raise ConfigError("--jobs is for processes on this machine; a Dask cluster (--scheduler) has its own workers")
    work = [(i, a) for i in range(len(trials)) for a in arms if skip is None or not skip(i, a)]
    results: list[dict[str, RunResult]] = [{} for _ in trials]

    def given(i: int) -> ArmInput:
        return replace(inputs, task=trials[i].task, warmups=trials[i].warmups)

    def done(i: int, arm: str, run: RunResult) -> None:
        results[i][arm] = run
        if on_run is not None:
            on_run(i, arm, run)

    if scheduler is not None:
        _run_on_dask(scheduler, work, given, done)
    elif jobs == 1:
        for i, arm in work:
            done(i, arm, run_arm(arm, given(i)))
    else:
        import multiprocessing

        # Spawned workers: DART and KISS-ICP are not fork-safe once the parent has used them. Leaving the pool's
        # block terminates its workers, so Ctrl-C or SIGTERM stops an experiment at once (the finished runs
        # were handed to on_run already) instead of waiting for every queued run.
        with multiprocessing.get_context("spawn").Pool(jobs) as pool:
            for i, arm, run in pool.imap_unordered(_run_indexed, [(i, a, given(i)) for i, a in work]):
                done(i, arm, run)
    ordered = [{a: r[a] for a in arms if a in r} for r in results]
    for trial, runs in zip(trials, ordered, strict=True):
        check_same_rules({a: rules_of(r) for a, r in runs.items()}, trial.name)
    return ordered


def _run_indexed(job: tuple[int, str, ArmInput]) -> tuple[int, str, RunResult]:
    """``run_arm`` for a process pool's ``imap_unordered``: the run with the trial and arm it belongs to."""
    i, arm, given = job
    return i, arm, run_arm(arm, given)


def _run_on_dask(
    scheduler: str,
    work: list[tuple[int, str]],
    given: Callable[[int], ArmInput],
    done: Callable[[int, str, RunResult], None],
) -> None:
    """Each run as a Dask task on the scheduler's workers (``mplog.fleet.engine``); a run that failed raises here."""
    import uuid

    from mplog.fleet.engine import dask_client, map_tasks

    batch = uuid.uuid4().hex[:8]  # task keys unique on a scheduler that outlives this invocation
    keys = {f"mplog-run-{batch}-{i}-{arm}": (i, arm) for i, arm in work}

    def finished(key: str, result: Any) -> None:
        if isinstance(result, BaseException):
            raise result
        done(*keys[key], result)

    with dask_client(scheduler=scheduler) as client:
        map_tasks(client, run_arm, [(arm, given(i)) for i, arm in work], list(keys), finished)


def run_row(run: RunResult) -> dict[str, Any]:
    """A run's headline numbers and what its navigator did, JSON-ready (no trajectories)."""
    x, y, yaw = run.end_point
    row: dict[str, Any] = {
        "planner": run.planner,
        "localization": run.localization,
        "success": run.success,
        "reached": run.reached,
        "distance_to_goal": run.distance_to_goal,
        "end_point": [x, y, yaw],
        "path_length": run.path_length,
        "run_time": run.run_time,
        "end_reason": run.end_reason,
        "collision_samples": run.collision_samples,
        "contact_time": run.contact_time,
        "stop_tolerance": run.stop_tolerance,
        "time_limit": run.time_limit,
        "wall_time": run.wall_time,
        "cpu_time": run.details.get("cpu_time", math.nan),
    }
    if "adaptation" in run.details:
        keep = ("steps", "upvotes", "downvotes", "candidates_born", "candidates_promoted", "clusters_disabled")
        row["adaptation"] = {k: run.details["adaptation"][k] for k in keep}
    if "warmups" in run.details:
        row["warmups"] = run.details["warmups"]
    if "recoveries" in run.details:
        row["recoveries"] = list(run.details["recoveries"])
        for failures in ("local_planner_failures", "controller_failures"):  # move_base's, Nav2's
            if failures in run.details:
                row[failures] = run.details[failures]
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
