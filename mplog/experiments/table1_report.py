"""Table I's report: ``table1.md``, written from the ``mplog.table1`` document alone, so a stored run renders again
(``mplog experiment report``) without running anything. Its figures are drawn from the runs' trajectories, which
only a run has (``table1``)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mplog.experiments.figures import arm_label
from mplog.experiments.report_parts import arms_sentence, heading, library_time
from mplog.experiments.runner import describe_localization
from mplog.experiments.table1_paper import CONDITIONS, PAPER, PaperEntry, goal_text
from mplog.io.atomic import write_text
from mplog.text import markdown_table

Row = dict[str, Any]
Case = dict[str, Row]
"""One condition and goal: every arm's row of it, by arm."""


def figure_names(condition: str) -> tuple[str, str]:
    """The wheel-speed and path figures of a condition (the paper's Figures 8 to 11), under ``figures/``."""
    return f"wheels_{condition}.png", f"paths_{condition}.png"


def cases(doc: dict[str, Any]) -> list[Case]:
    """The document's rows grouped by condition and goal, in the order they ran."""
    grouped: dict[tuple[str, tuple[float, ...]], Case] = {}
    for row in doc["rows"]:
        grouped.setdefault((row["condition"], tuple(row["goal"])), {})[row["method"]] = row
    return list(grouped.values())


def _ours(case: Case) -> Row:
    return case["ours"]


def _condition(case: Case) -> str:
    return _ours(case)["condition"]


def _label(case: Case) -> str:
    return CONDITIONS[_condition(case)][0]


def _f(value: float | None, digits: int = 2) -> str:
    return f"{value:.{digits}f}" if value is not None and math.isfinite(value) else "-"


def _paper_entries(degraded: Sequence[Case], arm: str) -> list[PaperEntry]:
    return [p for c in degraded if (p := PAPER.get((_condition(c), arm, tuple(_ours(c)["goal"]))))]


def _within(entries: Sequence[PaperEntry], tol: float) -> str:
    return f"{sum(p[3] <= tol for p in entries)} of {len(entries)}"


def _reading(arms: Sequence[str], all_cases: Sequence[Case], tol: float) -> list[str]:
    """A few sentences that read the degraded rows against the paper's, computed from the runs."""
    degraded = [c for c in all_cases if _condition(c) != "normal"]
    if not degraded:
        return []
    return [_ours_reading(degraded, tol) + "".join(_arm_reading(a, degraded, tol) for a in arms if a != "ours")]


def _ours_reading(degraded: Sequence[Case], tol: float) -> str:
    paper = _paper_entries(degraded, "ours")
    reached = sum(c["ours"]["success"] for c in degraded)
    text = f"Reading it: in the degraded conditions ours ended within {tol:g} m in {reached} of {len(degraded)} runs"
    if paper:
        text += (
            f" (the paper's own method {_within(paper, tol)} within {tol:g} m, {sum(p[4] for p in paper)} of "
            f"{len(paper)} by its Result column)"
        )
    return text + "."


def _arm_reading(arm: str, degraded: Sequence[Case], tol: float) -> str:
    theirs = _paper_entries(degraded, arm)
    extra = np.array([c[arm]["path_length"] - c["ours"]["path_length"] for c in degraded])
    behind = np.array([c[arm]["at_ours_end"]["distance_to_goal"] for c in degraded])
    text = (
        f" {arm_label(arm)} ended within {tol:g} m in {sum(c[arm]['success'] for c in degraded)} of {len(degraded)}"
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
    stopped = [c[arm]["distance_to_goal"] for c in degraded if c[arm]["end_reason"] == "goal reached"]
    if stopped:
        text += (
            " Where it says the goal was reached it stopped as soon as its localization put it within the stop "
            f"tolerance (its goal checker's xy_goal_tolerance); it truly ended {min(stopped):.3f} to "
            f"{max(stopped):.3f} m from it."
        )
    return text


def markdown(doc: dict[str, Any]) -> str:
    """``table1.md`` from a ``mplog.table1`` document."""
    arms = list(doc["arms"])
    all_cases = cases(doc)
    tol = doc["xy_tolerance"]
    baselines = " and ".join(arm_label(a) for a in arms if a != "ours")
    wall = f"{doc['wall_time']:.0f} s wall time on this machine ({library_time(doc['library'])})"
    lines = [
        *heading(f"Table I reproduced: ours against {baselines} under degraded locomotion", doc, wall),
        "",
        _library_sentence(doc["library"]),
        "",
        arms_sentence(doc["arms"]),
        "",
        rules_sentence(doc),
        "",
        *results_table(arms, all_cases),
        "",
        check_sentence(doc["check"]["misses"], tol),
        "",
        *_reading(arms, all_cases, tol),
        "",
        *_at_ours_end(arms, all_cases),
        "",
        *_adaptation(all_cases),
        "",
        *_figures(list(dict.fromkeys(_condition(c) for c in all_cases))),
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


def rules_sentence(doc: dict[str, Any]) -> str:
    """The same rules for every arm, and how the cells compare with the paper's."""
    tol = doc["xy_tolerance"]
    return (
        f"Runs: from the origin facing +x in `{doc['world']}`, {doc['time_limit']:g} s limit for every arm, "
        f"each stops when its own localization puts it within {doc['stop_tolerance']:g} m of the goal; "
        f"{doc['compute_time']}; {doc['ending']}. "
        f"Success (Result 1) = ending within {tol:g} m of the goal (true pose) without touching an obstacle. "
        f"Localization: {describe_localization(doc['localization'])}"
        + (", so only the planners differ." if doc["localization"] == "ground-truth" else ".")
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


def results_table(arms: Sequence[str], all_cases: Sequence[Case]) -> list[str]:
    return markdown_table(RESULT_COLUMNS, [_result_row(_label(c), m, c[m]) for c in all_cases for m in arms])


def _result_row(label: str, method: str, row: Row) -> list[str]:
    p_len, p_end, p_time, p_dist, p_res = _paper_cells(PAPER.get((row["condition"], method, tuple(row["goal"]))))
    x, y, _ = row["end_point"]
    reason = row["end_reason"]
    if row["collision_samples"] > 0:
        reason += f", touched an obstacle for {row['contact_time']:.2f} s ({row['collision_samples']} samples)"
    return [
        label,
        arm_label(method),
        goal_text(row["goal"]),
        f"{p_len} / {_f(row['path_length'])}",
        f"{p_end} / ({x:.2f}, {y:.2f})",
        f"{p_time} / {_f(row['run_time'])}",
        f"{p_dist} / **{_f(row['distance_to_goal'], 3)}**",
        f"{p_res} / **{int(row['success'])}**",
        reason,
    ]


def _paper_cells(paper: PaperEntry | None) -> tuple[str, ...]:
    if paper is None:
        return ("-",) * 5
    length, (x, y), run_time, distance, result = paper
    return f"{length:.2f}", f"({x:.2f}, {y:.2f})", f"{run_time:.2f}", f"{distance:.2f}", str(result)


def check_sentence(misses: Sequence[str], tol: float) -> str:
    if not misses:
        return f"Check: in every degraded condition ours ended within {tol:g} m of both goals."
    return f"Check: ours ended beyond {tol:g} m in {', '.join(misses)}."


def _at_ours_end(arms: Sequence[str], all_cases: Sequence[Case]) -> list[str]:
    """The paper's recording rule: where every other arm was when ours stopped."""
    rows = [_at_ours_end_row(c, arm) for c in all_cases for arm in arms if arm != "ours"]
    columns = ("Condition", "Goal", "ours ended at (s)", "arm", "then at", "its distance to goal (m)")
    return [
        "## The other arms at the moment ours ended (the paper's recording rule)",
        "",
        "The paper recorded move_base at the end time of its own method; the runs above go on to each arm's own "
        "end. Where each was when ours stopped:",
        "",
        *markdown_table((*columns, "its path length (m)"), rows),
    ]


def _at_ours_end_row(case: Case, arm: str) -> list[str]:
    at, ours_end = case[arm]["at_ours_end"], case["ours"]["run_time"]
    x, y, _ = at["end_point"]
    then = f"({x:.2f}, {y:.2f})" + (f", its end at {at['t']:.2f} s" if at["t"] < ours_end else "")
    return [
        _label(case),
        goal_text(case["ours"]["goal"]),
        f"{ours_end:.2f}",
        arm_label(arm),
        then,
        f"{at['distance_to_goal']:.2f}",
        f"{at['path_length']:.2f}",
    ]


def _adaptation(all_cases: Sequence[Case]) -> list[str]:
    """What ours' voting and candidates did in each run."""
    rows = []
    for case in all_cases:
        a = case["ours"]["adaptation"]
        counts = [a["steps"], a["upvotes"], a["downvotes"]]
        counts += [len(a[k]) for k in ("candidates_born", "candidates_promoted", "clusters_disabled")]
        rows.append([_label(case), goal_text(case["ours"]["goal"]), *(str(c) for c in counts)])
    columns = ("primitives driven", "upvotes", "downvotes", "candidates born", "promoted", "disabled")
    return [
        "## What ours learned on the way",
        "",
        "Each run starts from the healthy library; votes after every executed primitive (CCDMP), candidates born "
        "from what the robot really did (CCCMP) and promoted to clusters, clusters disabled.",
        "",
        *markdown_table(("Condition", "Goal", *columns), rows),
    ]


def _figures(conditions: Sequence[str]) -> list[str]:
    """The paper's Figures 8 to 11, per condition."""
    lines = ["## Figures (the paper's Figures 8 to 11)", ""]
    for condition in conditions:
        label, faults = CONDITIONS[condition]
        wheels, paths = figure_names(condition)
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


def write_report(folder: Path, doc: dict[str, Any]) -> list[Path]:
    """``table1.md`` from a ``mplog.table1`` document (its figures need the runs' trajectories: ``table1``)."""
    return [write_text(folder / "table1.md", markdown(doc))]
