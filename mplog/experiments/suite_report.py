"""The suite's report: statistics per fault family, the baselines' aborts, ``suite.md`` and ``suite.png``.

The figure and the Markdown are written from the ``mplog.suite`` document alone (``write_report``), so a stored run
renders again (``mplog experiment report``) without running anything.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mplog.experiments.figures import arm_label, plot_suite
from mplog.experiments.report_parts import arms_sentence, heading, library_time, outcome_mark
from mplog.experiments.runner import describe_localization, reason_kind
from mplog.io.atomic import write_text
from mplog.planning.costmap import Costmap
from mplog.text import markdown_table
from mplog.world import World


def write_report(folder: Path, doc: dict[str, Any]) -> list[Path]:
    """``suite.md`` and ``suite.png`` from a ``mplog.suite`` document."""
    return [write_text(folder / "suite.md", markdown(doc)), write_figure(folder, doc)]


def write_figure(folder: Path, doc: dict[str, Any]) -> Path:
    """``suite.png``: success rate and distance to goal per fault family and arm, from the document's runs."""
    return plot_suite(
        folder / "suite.png", doc["runs"], list(doc["arms"]), doc["draws"]["families"], doc["xy_tolerance"]
    )


def family_stats(rows: Sequence[dict[str, Any]], arms: Sequence[str], families: Sequence[str]) -> list[dict[str, Any]]:
    """Per fault family (and all), each arm's runs, successes, distances to goal and collisions."""
    stats = []
    for family in (*families, "all"):
        entry: dict[str, Any] = {"family": family}
        for method in arms:
            mine = [r for r in rows if r["method"] == method and family in (r["family"], "all")]
            d = np.array([r["distance_to_goal"] for r in mine])
            entry[method] = {
                "runs": len(mine),
                "successes": int(sum(r["success"] for r in mine)),
                "success_rate": float(np.mean([r["success"] for r in mine])) if mine else math.nan,
                "distance_median": float(np.median(d)) if d.size else math.nan,
                "distance_p90": float(np.percentile(d, 90)) if d.size else math.nan,
                "distance_max": float(d.max()) if d.size else math.nan,
                "collided": int(sum(r["collision_samples"] > 0 for r in mine)),
            }
        stats.append(entry)
    return stats


def aborts(rows: Sequence[dict[str, Any]], robot_radius: float) -> list[dict[str, Any]]:
    """The baselines' aborts (their navigation stacks gave up after the recoveries) by arm and kind: how many, the
    global planner's last failures (no valid plan) and how far from the nearest obstacle the robot stood at the
    end (exact, to the obstacle cells' squares)."""
    aborted = [r for r in rows if reason_kind(r["end_reason"]) == "aborted"]
    costmaps: dict[str, Costmap] = {}
    out = []
    for method, reason in sorted({(r["method"], r["end_reason"]) for r in aborted}):
        group = [r for r in aborted if r["method"] == method and r["end_reason"] == reason]
        for r in group:
            if r["world"] not in costmaps:
                costmaps[r["world"]] = Costmap.from_world(World.load(r["world"]), robot_radius)
        clearance = [float(costmaps[r["world"]].obstacle_distance(r["end_point"][:2])) for r in group]
        reach = min(costmaps[r["world"]].distance_reach for r in group)
        failures = Counter(
            reason_kind(r["last_planning_failure"]) + ": " + _particulars_removed(r["last_planning_failure"])
            for r in group
            if r.get("last_planning_failure")
        )
        out.append(
            {
                "method": method,
                "end_reason": reason,
                "runs": len(group),
                "scenarios": [r["scenario"] for r in group],
                "end_clearance": [min(clearance), max(clearance)],
                "end_clearance_exact_up_to": reach,
                "last_planning_failures": dict(failures.most_common()),
            }
        )
    return out


def end_reasons(body: dict[str, Any], arms: Sequence[str]) -> list[str]:
    """How the runs ended, per arm, and what the baselines' aborts were."""
    rows = body["runs"]
    lines = []
    for method in arms:
        mine = [r for r in rows if r["method"] == method]
        kinds = Counter(reason_kind(r["end_reason"]) for r in mine)
        parts = []
        for kind, count in kinds.most_common():
            hits = sum(r["success"] for r in mine if reason_kind(r["end_reason"]) == kind)
            parts.append(f"{kind} {count} ({hits} within the tolerance)")
        lines.append(f"- {arm_label(method)} ended by: " + "; ".join(parts) + ".")
    for entry in body["aborts"]:
        lo, hi = entry["end_clearance"]
        reach = entry["end_clearance_exact_up_to"]
        if lo >= reach:
            span = f"more than {reach:.2f}"
        else:
            span = f"{lo:.2f} to " + (f"more than {reach:.2f}" if hi >= reach else f"{hi:.2f}")
        what = entry["end_reason"].removeprefix("aborted: ")
        line = (
            f"- {arm_label(entry['method'])}'s {entry['runs']} aborts for {what} (scenarios "
            f"{', '.join(str(i) for i in entry['scenarios'])}): it ran its recoveries and gave up; the robot "
            f"ended {span} m from the nearest obstacle"
        )
        if entry["last_planning_failures"]:
            failures = "; ".join(f"{k} ({n})" for k, n in entry["last_planning_failures"].items())
            line += f"; the global planner's last failure: {failures}"
        lines.append(line + ".")
    return lines


def _particulars_removed(reason: str) -> str:
    tail = reason.split(":", 1)[1] if ":" in reason else reason
    return " ".join(re.sub(r"\([^()]*\)", "", re.sub(r"np\.float64\(([^()]*)\)", r"\1", tail)).split())


def markdown(body: dict[str, Any]) -> str:
    """``suite.md`` from a ``mplog.suite`` document."""
    arms = list(body["arms"])
    lib = body["library"]
    wall = f"{body['wall_time']:.0f} s wall time on this machine ({library_time(lib)})"
    lines = [
        *heading(
            "Beyond Table I: randomized scenarios, ours against the baselines", body, f"{body['n']} scenarios, {wall}"
        ),
        "",
        _library_sentence(lib),
        "",
        arms_sentence(body["arms"]),
        "",
        _scenarios_sentence(body),
        "",
        *family_table(body["families"], arms),
        "",
        *end_reasons(body, arms),
        "",
        "![success rate and distance to goal per fault family](suite.png)",
        "",
        "## Every scenario",
        "",
        *_scenario_table(arms, body["scenarios"], body["runs"]),
        "",
        "Files: `suite.json` (`mplog.suite`: the settings, every scenario and every run's numbers), `suite.png`.",
        "",
    ]
    return "\n".join(lines)


def _library_sentence(lib: dict[str, Any]) -> str:
    spec = lib["spec"]
    return (
        f"Library (both worlds): the healthy {spec['duration']:g} s teleop log in `{spec['world']}` (seed "
        f"{spec['seed']}), extracted and clustered aiming at {spec['clusters']}: {lib['primitives']} motion primitives "
        f"in {lib['clusters']} clusters. It serves `open` too: a primitive is a motion relative to its start on the "
        "same floor, so a healthy open log would give the same motions."
    )


def _scenarios_sentence(body: dict[str, Any]) -> str:
    """How the scenarios were drawn and the rules every arm runs them by."""
    draws, tol = body["draws"], body["xy_tolerance"]
    return (
        f"Scenarios: even ones in `lab`, odd ones in `open`; a random start (any heading) and goal, each "
        f"{draws['clearance']:g} m clear of obstacles, {draws['distances']['lab'][0]:g} to "
        f"{draws['distances']['lab'][1]:g} m apart in lab and {draws['distances']['open'][0]:g} to "
        f"{draws['distances']['open'][1]:g} m in open, joined by an 8-connected grid A* on the ground-truth costmap "
        "that keeps the footprint's whole disk clear (no method under test takes part in the draw); time limit "
        f"{draws['time_limit']['base']:g} s + {draws['time_limit']['per_metre']:g} s per metre of that grid path. "
        "Fault families take turns: one side "
        f"capped at {draws['cap_range'][0]:g} to {draws['cap_range'][1]:g} rad/s (side drawn); both sides capped at "
        f"one value in the same range; soft tyres on one side (both wheels of the side drawn) at radius scale "
        f"{draws['tyre_range'][0]:g} to {draws['tyre_range'][1]:g}; a {draws['payload_range'][0]:g} to "
        f"{draws['payload_range'][1]:g} kg payload at base_link; a flat battery, torque limit scaled by "
        f"{draws['torque_range'][0]:g} to {draws['torque_range'][1]:g}. Localization: "
        + describe_localization(body["localization"])
        + f". Every arm stops when its own localization puts it within {body['stop_tolerance']:g} m of the "
        f"goal; {body['compute_time']}; {body['ending']}. "
        f"Success: ending within {tol:g} m of the goal (true pose) without touching an obstacle."
    )


def family_table(families: Sequence[dict[str, Any]], arms: Sequence[str]) -> list[str]:
    """Per fault family (and all), each arm's successes, distances to goal and collisions."""
    columns = ["Fault family", "scenarios"]
    for arm in arms:
        columns += [f"{arm_label(arm)}: success", "distance to goal median / 90% / max (m)", "collided"]
    rows = []
    for entry in families:
        cells = []
        for method in arms:
            m = entry[method]
            rate = f"{m['successes']}/{m['runs']} ({100 * m['success_rate']:.0f}%)" if m["runs"] else "-"
            dist = (
                f"{m['distance_median']:.2f} / {m['distance_p90']:.2f} / {m['distance_max']:.2f}" if m["runs"] else "-"
            )
            cells += [rate, dist, str(m["collided"]) if m["runs"] else "-"]
        name = f"**{entry['family']}**" if entry["family"] == "all" else entry["family"]
        rows.append([name, str(entry[arms[0]]["runs"]), *cells])
    return markdown_table(columns, rows)


def _scenario_table(
    arms: Sequence[str], scenarios: Sequence[dict[str, Any]], runs: Sequence[dict[str, Any]]
) -> list[str]:
    columns = ["#", "world", "fault", "start (x, y, yaw)", "goal", "grid path (m)", "limit (s)"]
    by_run = {(r["scenario"], r["method"]): r for r in runs}
    rows = []
    for s in scenarios:
        cells = []
        for method in arms:
            run = by_run[(s["index"], method)]
            reason = run["end_reason"] if len(run["end_reason"]) <= 50 else run["end_reason"][:48].rstrip() + "..."
            mark = outcome_mark(run["success"], run["reached"], "collided")
            cells.append(f"{mark} {run['distance_to_goal']:.3f} m, {run['run_time']:.1f} s ({reason})")
        start = f"({s['start'][0]:.2f}, {s['start'][1]:.2f}, {s['start'][2]:.2f})"
        goal = f"({s['goal'][0]:.2f}, {s['goal'][1]:.2f})"
        rows.append(
            [str(s["index"]), s["world"], s["fault"], start, goal, f"{s['grid_path_length']:.2f}",
             f"{s['time_limit']:g}", *cells]
        )  # fmt: skip
    return markdown_table([*columns, *(arm_label(a) for a in arms)], rows)
