"""The paper's Table I: ours against the baselines under the paper's four locomotion conditions.

A library learned from a healthy 200 s teleop log in ``lab`` (``healthy_log``); then for each condition
(normal; right constrained, ``right_speed_cap=5``; left constrained, ``left_speed_cap=5``; overload, both
sides capped at 5 rad/s) and each goal ((3, 2) and (3, -2), from the origin facing +x), every arm
(``mplog.experiments.arms``; by default ours, move_base with the DWA and Nav2 with MPPI) drives in DART with
the same time limit. The table has the paper's columns (path length, end point, run time, distance to goal,
result: 1 when the run ended within 0.25 m of the goal) with the paper's own numbers beside ours where the
paper has them (ours and move_base), and per condition the figures of the paper's Figures 8 to 11: expected
against actual wheel speed per side over time for every arm, and every arm's path on the map.

The paper recorded move_base "at the end time of our method"; every other arm here runs to its own end
(its goal reached or abort, or the time limit), and its state at the moment ours ended is given too, so ours
is always one of the arms.

Every arm follows the same rules (``mplog.experiments.fairness``): the same stop tolerance on its own
localization, the same localization, time limit and world; success is the true end pose within the
tolerance without a collision.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mplog.defaults import METHOD_ARMS
from mplog.errors import InputError
from mplog.experiments.arms import ARMS, ArmInput, parse_arms
from mplog.experiments.fairness import STATED_RULES
from mplog.experiments.figures import arm_label, plot_condition_paths, plot_condition_wheels
from mplog.experiments.healthy_log import HealthyLog, HealthyLogSpec, healthy_library
from mplog.experiments.runner import Trial, check_localization, run_row, run_trials, state_at
from mplog.experiments.table1_paper import CONDITIONS, GOALS, PAPER, goal_text
from mplog.experiments.table1_report import figure_names, write_report
from mplog.io.jsonfile import read_document, write_document
from mplog.progress import task
from mplog.robot import Robot
from mplog.sim.run_result import DEFAULT_STOP_TOLERANCE, DEFAULT_XY_TOLERANCE, NavigationTask, RunResult
from mplog.world import World

TABLE_FORMAT_VERSION = 1
WORLD = "lab"
TIME_LIMIT = 20.0
"""Simulated seconds each run is given (the paper's runs took up to 17 s, by its Table I)."""


@dataclass(frozen=True)
class Table1Settings:
    spec: HealthyLogSpec = field(default_factory=HealthyLogSpec)
    arms: tuple[str, ...] = METHOD_ARMS
    conditions: tuple[str, ...] = tuple(CONDITIONS)
    goals: tuple[tuple[float, float], ...] = GOALS
    time_limit: float = TIME_LIMIT
    localization: str = "ground-truth"
    stop_tolerance: float = DEFAULT_STOP_TOLERANCE
    xy_tolerance: float = DEFAULT_XY_TOLERANCE
    jobs: int = 1
    scheduler: str | None = None
    """A running Dask scheduler's address: the runs go to its workers instead of ``jobs`` local processes."""

    def __post_init__(self) -> None:
        check_localization(self.localization)
        parse_arms(",".join(self.arms))
        if "ours" not in self.arms:
            raise InputError("--arms: Table I records every arm at the time ours ended; include ours")
        unknown = [c for c in self.conditions if c not in CONDITIONS]
        if unknown or not self.conditions:
            raise InputError(f"condition {unknown or '(none)'}: use some of {', '.join(CONDITIONS)}")
        if not self.goals:
            raise InputError("give at least one goal")


@dataclass(frozen=True)
class Table1:
    settings: Table1Settings
    healthy: HealthyLog
    trials: list[Trial]
    runs: list[dict[str, RunResult]]
    wall_time: float
    written: list[Path]

    def describe(self) -> str:
        n = len(self.runs)
        reached = ", ".join(f"{arm_label(m)} {sum(r[m].success for r in self.runs)}/{n}" for m in self.settings.arms)
        misses = _misses(self.trials, self.runs)
        check = (
            "ours reached every goal in every degraded condition" if not misses else f"ours missed {'; '.join(misses)}"
        )
        return (
            f"Table I: {n} case{'' if n == 1 else 's'}; within {self.trials[0].task.xy_tolerance:g} m: {reached}; "
            f"{check}; {self.wall_time:.0f} s -> {self.written[0].parent}/"
        )


def _misses(trials: Sequence[Trial], runs: Sequence[dict[str, RunResult]]) -> list[str]:
    """Ours' runs in degraded conditions that ended beyond the tolerance (what the report's check names)."""
    return [
        f"{t.meta['label']} to {goal_text(t.task.goal)} ({r['ours'].distance_to_goal:.3f} m)"
        for t, r in zip(trials, runs, strict=True)
        if t.meta["condition"] != "normal" and not r["ours"].success
    ]


def run_table1(settings: Table1Settings, output: str | Path, cache: str | Path, command: str) -> Table1:
    """Run every condition and goal with every arm and write ``table1.md``, ``table1.json`` and figures."""
    start = time.perf_counter()
    output = Path(output)
    healthy = healthy_library(settings.spec, cache)
    world, robot = World.load(WORLD), healthy.library.robot
    trials = [
        Trial(
            f"{condition} {goal_text(goal)}",
            NavigationTask(
                world,
                robot,
                goal=goal,
                faults=CONDITIONS[condition][1],
                time_limit=settings.time_limit,
                xy_tolerance=settings.xy_tolerance,
                stop_tolerance=settings.stop_tolerance,
                seed=settings.spec.seed,
            ),
            {"condition": condition, "label": CONDITIONS[condition][0]},
        )
        for condition in settings.conditions
        for goal in settings.goals
    ]
    inputs = ArmInput(trials[0].task, check_localization(settings.localization), healthy.library.to_dict())
    with task("table1: runs", total=len(settings.arms) * len(trials)) as advance:
        runs = run_trials(
            trials, settings.arms, inputs, settings.jobs, on_run=lambda *_: advance(), scheduler=settings.scheduler
        )
    written = _write(output, settings, healthy, trials, runs, world, robot, command, start)
    return Table1(settings, healthy, trials, runs, time.perf_counter() - start, written)


def _write(
    output: Path,
    settings: Table1Settings,
    healthy: HealthyLog,
    trials: list[Trial],
    runs: list[dict[str, RunResult]],
    world: World,
    robot: Robot,
    command: str,
    started: float,
) -> list[Path]:
    """Figures, then the JSON, then the Markdown from the JSON as written (``table1_report``), so a fresh run's
    report is the one ``mplog experiment report`` renders again from its folder."""
    figures = output / "figures"
    written: list[Path] = []
    for condition in settings.conditions:
        cases = [(t.task.goal, r) for t, r in zip(trials, runs, strict=True) if t.meta["condition"] == condition]
        label, faults = CONDITIONS[condition]
        wheels, paths = (figures / name for name in figure_names(condition))
        written.append(plot_condition_wheels(wheels, f"{label} ({faults.describe()})", cases))
        written.append(plot_condition_paths(paths, f"{label} ({faults.describe()})", world, cases))
    rows = [_row(t, method, r) for t, r in zip(trials, runs, strict=True) for method in settings.arms]
    misses = _misses(trials, runs)
    body = {
        "command": command,
        "seed": settings.spec.seed,
        "wall_time": time.perf_counter() - started,
        "world": WORLD,
        "robot": robot.name,
        "time_limit": settings.time_limit,
        "xy_tolerance": settings.xy_tolerance,
        "stop_tolerance": settings.stop_tolerance,
        "localization": settings.localization,
        **STATED_RULES,
        "arms": {arm: ARMS[arm].description for arm in settings.arms},
        "library": _library_doc(healthy),
        "rows": rows,
        "paper": _paper_doc(),
        "check": {"ours_reached_every_degraded_goal": not misses, "misses": misses},
    }
    json_file = write_document(output / "table1.json", "table1", TABLE_FORMAT_VERSION, body)
    (md,) = write_report(output, read_document(json_file, "table1", TABLE_FORMAT_VERSION))
    return [md, json_file, *written]


def _paper_doc() -> list[dict[str, Any]]:
    return [
        {
            "condition": c,
            "method": m,
            "goal": list(g),
            "path_length": p[0],
            "end_point": list(p[1]),
            "run_time": p[2],
            "distance_to_goal": p[3],
            "result": p[4],
        }
        for (c, m, g), p in PAPER.items()
    ]


def _row(trial: Trial, method: str, runs: dict[str, RunResult]) -> dict[str, Any]:
    run = runs[method]
    row = {
        "condition": trial.meta["condition"],
        "faults": run.faults.to_dict(),
        "goal": list(run.goal),
        "method": method,
        **run_row(run),
    }
    if method != "ours":
        row["at_ours_end"] = {"ours_ended_at": runs["ours"].run_time, **state_at(run, runs["ours"].run_time)}
    return row


def _library_doc(healthy: HealthyLog) -> dict[str, Any]:
    history = healthy.library.provenance.get("history", [])
    clustering: dict[str, Any] = next((h for h in history if h.get("action") == "cluster"), {})
    return {
        **healthy.to_dict(),
        "clustering": clustering,
        "build_seconds": healthy.build_seconds,
        "file": str(healthy.library_file),
    }
