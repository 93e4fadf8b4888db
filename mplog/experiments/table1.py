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

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mplog.defaults import METHOD_ARMS
from mplog.errors import InputError
from mplog.experiments.arms import ARMS, ArmInput, parse_arms
from mplog.experiments.fairness import STATED_RULES
from mplog.experiments.figures import arm_label, plot_condition_paths, plot_condition_wheels
from mplog.experiments.healthy_log import HealthyLog, HealthyLogSpec, healthy_library
from mplog.experiments.report_parts import arms_sentence, heading, library_time
from mplog.experiments.runner import (
    Trial,
    check_localization,
    describe_localization,
    run_row,
    run_trials,
    state_at,
)
from mplog.io.atomic import write_text
from mplog.io.jsonfile import write_document
from mplog.progress import task
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.sim.run_result import DEFAULT_STOP_TOLERANCE, DEFAULT_XY_TOLERANCE, NavigationTask, RunResult
from mplog.text import markdown_table
from mplog.world import World

TABLE_FORMAT_VERSION = 1
WORLD = "lab"
TIME_LIMIT = 20.0
"""Simulated seconds each run is given (the navigate issue's 20 s; the paper's runs took up to 17 s)."""

CONDITIONS: dict[str, tuple[str, Faults]] = {
    "normal": ("Normal", Faults()),
    "right": ("Right Constrained", Faults(right_speed_cap=5.0)),
    "left": ("Left Constrained", Faults(left_speed_cap=5.0)),
    "overload": ("Overload", Faults(left_speed_cap=5.0, right_speed_cap=5.0)),
}
"""The paper's conditions in its order: name on the command line -> (the paper's label, faults)."""
GOALS: tuple[tuple[float, float], ...] = ((3.0, 2.0), (3.0, -2.0))
Case = tuple[Trial, dict[str, RunResult]]
"""A condition and goal, and every arm's run of it."""

PaperEntry = tuple[float, tuple[float, float], float, float, int]
PAPER: dict[tuple[str, str, tuple[float, ...]], PaperEntry] = {
    ("normal", "dwa", (3.0, 2.0)): (3.35, (3.05, 2.22), 6.87, 0.22, 1),
    ("normal", "dwa", (3.0, -2.0)): (3.27, (2.52, -1.81), 6.67, 0.51, 1),
    ("normal", "ours", (3.0, 2.0)): (3.91, (3.17, 2.03), 7.62, 0.27, 1),
    ("normal", "ours", (3.0, -2.0)): (4.06, (3.25, -1.78), 7.62, 0.33, 1),
    ("right", "dwa", (3.0, 2.0)): (6.01, (5.25, -0.74), 15.06, 3.54, 0),
    ("right", "dwa", (3.0, -2.0)): (6.40, (3.70, -3.27), 15.10, 1.45, 0),
    ("right", "ours", (3.0, 2.0)): (5.20, (3.65, 1.68), 15.01, 0.73, 1),
    ("right", "ours", (3.0, -2.0)): (5.73, (3.29, -2.71), 15.01, 0.77, 1),
    ("left", "dwa", (3.0, 2.0)): (7.12, (5.10, 2.96), 17.05, 2.31, 0),
    ("left", "dwa", (3.0, -2.0)): (4.76, (4.19, 0.98), 12.04, 3.21, 0),
    ("left", "ours", (3.0, 2.0)): (6.04, (2.55, 1.74), 17.00, 0.52, 1),
    ("left", "ours", (3.0, -2.0)): (4.65, (3.15, -1.84), 12.01, 0.21, 1),
    ("overload", "dwa", (3.0, 2.0)): (3.86, (3.65, 0.42), 10.04, 1.71, 0),
    ("overload", "dwa", (3.0, -2.0)): (3.58, (3.55, -0.36), 8.06, 1.73, 0),
    ("overload", "ours", (3.0, 2.0)): (3.74, (3.11, 1.77), 10.05, 0.25, 1),
    ("overload", "ours", (3.0, -2.0)): (3.25, (2.66, -1.72), 8.00, 0.44, 1),
}
"""The paper's Table I: (condition, method, goal) -> path length (m), end point, run time (s), distance to goal
(m), result (the paper's 1/0; it marked runs ending up to 0.77 m away as successes)."""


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
    """Ours' runs in degraded conditions that ended beyond the tolerance (the issue's check)."""
    return [
        f"{t.meta['label']} to {_goal(t.task.goal)} ({r['ours'].distance_to_goal:.3f} m)"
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
            f"{condition} {_goal(goal)}",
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
    """Figures, then the JSON and the Markdown (whose wall time includes the figures)."""
    figures = output / "figures"
    written: list[Path] = []
    figure_names: dict[str, tuple[str, str]] = {}
    for condition in settings.conditions:
        cases = [(t.task.goal, r) for t, r in zip(trials, runs, strict=True) if t.meta["condition"] == condition]
        label, faults = CONDITIONS[condition]
        wheels = plot_condition_wheels(figures / f"wheels_{condition}.png", f"{label} ({faults.describe()})", cases)
        paths = plot_condition_paths(figures / f"paths_{condition}.png", f"{label} ({faults.describe()})", world, cases)
        figure_names[condition] = (wheels.name, paths.name)
        written += [wheels, paths]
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
    written.insert(0, write_document(output / "table1.json", "table1", TABLE_FORMAT_VERSION, body))
    written.insert(0, write_text(output / "table1.md", _markdown(body, settings.arms, trials, runs, figure_names)))
    return written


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


def _goal(goal: Sequence[float]) -> str:
    return f"({goal[0]:g}, {goal[1]:g})"


def _f(value: float, digits: int = 2) -> str:
    return f"{value:.{digits}f}" if math.isfinite(value) else "-"


def _paper_entries(degraded: Sequence[Case], arm: str) -> list[PaperEntry]:
    return [p for t, _ in degraded if (p := PAPER.get((t.meta["condition"], arm, tuple(t.task.goal))))]


def _within(entries: Sequence[PaperEntry], tol: float) -> str:
    return f"{sum(p[3] <= tol for p in entries)} of {len(entries)}"


def _reading(
    arms: Sequence[str], trials: Sequence[Trial], runs: Sequence[dict[str, RunResult]], tol: float
) -> list[str]:
    """A few sentences that read the degraded rows against the paper's, computed from the runs."""
    degraded = [(t, r) for t, r in zip(trials, runs, strict=True) if t.meta["condition"] != "normal"]
    if not degraded:
        return []
    return [_ours_reading(degraded, tol) + "".join(_arm_reading(a, degraded, tol) for a in arms if a != "ours")]


def _ours_reading(degraded: Sequence[Case], tol: float) -> str:
    paper = _paper_entries(degraded, "ours")
    reached = sum(r["ours"].success for _, r in degraded)
    text = f"Reading it: in the degraded conditions ours ended within {tol:g} m in {reached} of {len(degraded)} runs"
    if paper:
        text += (
            f" (the paper's own method {_within(paper, tol)} within {tol:g} m, {sum(p[4] for p in paper)} of "
            f"{len(paper)} by its Result column)"
        )
    return text + "."


def _arm_reading(arm: str, degraded: Sequence[Case], tol: float) -> str:
    theirs = _paper_entries(degraded, arm)
    extra = np.array([r[arm].path_length - r["ours"].path_length for _, r in degraded])
    behind = np.array([state_at(r[arm], r["ours"].run_time)["distance_to_goal"] for _, r in degraded])
    text = (
        f" {arm_label(arm)} ended within {tol:g} m in {sum(r[arm].success for _, r in degraded)} of {len(degraded)}"
        + (f" (the paper's move_base: {_within(theirs, tol)})" if theirs else "")
        + f"; it drove {extra.min():+.2f} to {extra.max():+.2f} m more than ours (median "
        f"{np.median(extra):+.2f} m), and when ours stopped it was {behind.min():.2f} to {behind.max():.2f} m "
        "from the goal"
        + (
            ": under the caps the DWA asks for wheel speeds the capped side cannot give, overshoots and loops "
            "back on its closed-loop feedback."
            if arm == "dwa"
            else "."
        )
    )
    stopped = [r[arm].distance_to_goal for _, r in degraded if r[arm].end_reason == "goal reached"]
    if stopped:
        text += (
            " Where it says the goal was reached it stopped as soon as its localization put it within the stop "
            f"tolerance (its goal checker's xy_goal_tolerance); it truly ended {min(stopped):.3f} to "
            f"{max(stopped):.3f} m from it."
        )
    return text


def _markdown(
    body: dict[str, Any],
    arms: Sequence[str],
    trials: list[Trial],
    runs: list[dict[str, RunResult]],
    figure_names: dict[str, tuple[str, str]],
) -> str:
    cases = list(zip(trials, runs, strict=True))
    tol = body["xy_tolerance"]
    baselines = " and ".join(arm_label(a) for a in arms if a != "ours")
    wall = f"{body['wall_time']:.0f} s wall time on this machine ({library_time(body['library'])})"
    lines = [
        *heading(
            f"Table I reproduced: ours against {baselines} under degraded locomotion",
            body["command"],
            body["seed"],
            wall,
        ),
        "",
        _library_sentence(body["library"]),
        "",
        arms_sentence(arms),
        "",
        _rules_sentence(body),
        "",
        *_results_table(arms, cases),
        "",
        _check_sentence(body["check"]["misses"], tol),
        "",
        *_reading(arms, trials, runs, tol),
        "",
        *_at_ours_end(arms, cases),
        "",
        *_adaptation(cases),
        "",
        *_figures(figure_names),
        "Files: `table1.json` (`mplog.table1`: the same numbers, the paper's, the arms, the library and settings).",
        "",
    ]
    return "\n".join(lines)


def _library_sentence(lib: dict[str, Any]) -> str:
    spec = lib["spec"]
    return (
        f"Library: a healthy {spec['duration']:g} s scripted teleop log of the {spec['robot']} in `{spec['world']}` "
        f"(`mplog synth --world {spec['world']} --duration {spec['duration']:g} --seed {spec['seed']} "
        f"--azimuth-step {spec['azimuth_step']:g}`), `mplog extract` (KISS-ICP) and clustering aimed at "
        f"{spec['clusters']} clusters: {lib['primitives']} motion primitives in {lib['clusters']} clusters "
        "(the paper: 138 in 40)."
    )


def _rules_sentence(body: dict[str, Any]) -> str:
    """The same rules for every arm, and how the cells compare with the paper's."""
    tol = body["xy_tolerance"]
    return (
        f"Runs: from the origin facing +x in `{body['world']}`, {body['time_limit']:g} s limit for every arm, "
        f"each stops when its own localization puts it within {body['stop_tolerance']:g} m of the goal; "
        f"{body['compute_time']}; {body['ending']}. "
        f"Success (Result 1) = ending within {tol:g} m of the goal (true pose) without touching an obstacle. "
        f"Localization: {describe_localization(body['localization'])}"
        + (", so only the planners differ." if body["localization"] == "ground-truth" else ".")
        + " Each cell is **paper / mplog** (the paper ran ours and move_base only); the paper's Result column marks "
        "runs that ended up to 0.77 m away as successes, here only those within the tolerance count."
    )


RESULT_COLUMNS = (
    "Condition",
    "Method",
    "Goal",
    "Path length (m)",
    "End point",
    "Run time (s)",
    "Distance to goal (m)",
    "Result",
    "Ended by (mplog)",
)


def _results_table(arms: Sequence[str], cases: Sequence[Case]) -> list[str]:
    return markdown_table(RESULT_COLUMNS, [_result_row(t, m, pair[m]) for t, pair in cases for m in arms])


def _result_row(trial: Trial, method: str, run: RunResult) -> list[str]:
    p_len, p_end, p_time, p_dist, p_res = _paper_cells(PAPER.get((trial.meta["condition"], method, tuple(run.goal))))
    x, y, _ = run.end_point
    reason = run.end_reason + (
        f", touched an obstacle for {run.contact_time:.2f} s ({run.collision_samples} samples)" if run.collided else ""
    )
    return [
        trial.meta["label"],
        arm_label(method),
        _goal(run.goal),
        f"{p_len} / {_f(run.path_length)}",
        f"{p_end} / ({x:.2f}, {y:.2f})",
        f"{p_time} / {_f(run.run_time)}",
        f"{p_dist} / **{_f(run.distance_to_goal, 3)}**",
        f"{p_res} / **{int(run.success)}**",
        reason,
    ]


def _paper_cells(paper: PaperEntry | None) -> tuple[str, ...]:
    if paper is None:
        return ("-",) * 5
    length, (x, y), run_time, distance, result = paper
    return f"{length:.2f}", f"({x:.2f}, {y:.2f})", f"{run_time:.2f}", f"{distance:.2f}", str(result)


def _check_sentence(misses: Sequence[str], tol: float) -> str:
    if not misses:
        return f"Check: in every degraded condition ours ended within {tol:g} m of both goals."
    return f"Check: ours ended beyond {tol:g} m in {', '.join(misses)}."


def _at_ours_end(arms: Sequence[str], cases: Sequence[Case]) -> list[str]:
    """The paper's recording rule: where every other arm was when ours stopped."""
    rows = [
        _at_ours_end_row(trial, arm, pair[arm], pair["ours"].run_time)
        for trial, pair in cases
        for arm in arms
        if arm != "ours"
    ]
    columns = ("Condition", "Goal", "ours ended at (s)", "arm", "then at", "its distance to goal (m)")
    return [
        "## The other arms at the moment ours ended (the paper's recording rule)",
        "",
        "The paper recorded move_base at the end time of its own method; the runs above go on to each arm's own "
        "end. Where each was when ours stopped:",
        "",
        *markdown_table((*columns, "its path length (m)"), rows),
    ]


def _at_ours_end_row(trial: Trial, arm: str, run: RunResult, ours_end: float) -> list[str]:
    at = state_at(run, ours_end)
    x, y, _ = at["end_point"]
    then = f"({x:.2f}, {y:.2f})" + (f", its end at {at['t']:.2f} s" if at["t"] < ours_end else "")
    return [
        trial.meta["label"],
        _goal(trial.task.goal),
        f"{ours_end:.2f}",
        arm_label(arm),
        then,
        f"{at['distance_to_goal']:.2f}",
        f"{at['path_length']:.2f}",
    ]


def _adaptation(cases: Sequence[Case]) -> list[str]:
    """What ours' voting and candidates did in each run."""
    rows = []
    for trial, pair in cases:
        a = pair["ours"].details["adaptation"]
        counts = [a["steps"], a["upvotes"], a["downvotes"]]
        counts += [len(a[k]) for k in ("candidates_born", "candidates_promoted", "clusters_disabled")]
        rows.append([trial.meta["label"], _goal(trial.task.goal), *(str(c) for c in counts)])
    columns = ("primitives driven", "upvotes", "downvotes", "candidates born", "promoted", "disabled")
    return [
        "## What ours learned on the way",
        "",
        "Each run starts from the healthy library; votes after every executed primitive (CCDMP), candidates born "
        "from what the robot really did (CCCMP) and promoted to clusters, clusters disabled.",
        "",
        *markdown_table(("Condition", "Goal", *columns), rows),
    ]


def _figures(figure_names: dict[str, tuple[str, str]]) -> list[str]:
    """The paper's Figures 8 to 11, per condition."""
    lines = ["## Figures (the paper's Figures 8 to 11)", ""]
    for condition, (wheels, paths) in figure_names.items():
        label, faults = CONDITIONS[condition]
        lines += [
            f"### {label} ({faults.describe()})",
            "",
            "Expected (green: what the robot's controller commanded) against actual (blue) wheel speed per side, "
            "every arm and both goals:",
            "",
            f"![wheel speeds, {label}](figures/{wheels})",
            "",
            "Every arm's path on the map, with start, goal and the tolerance circle:",
            "",
            f"![paths, {label}](figures/{paths})",
            "",
        ]
    return lines
