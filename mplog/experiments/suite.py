"""Beyond the paper: randomized scenarios in ``lab`` and ``open``, every arm, per fault family.

Scenario ``i`` of seed ``S`` is drawn from its own generator (``default_rng([S, i])``), so ``--n 10`` is the
first ten scenarios of ``--n 50``. Worlds alternate (even ``i`` lab, odd open) and the fault families take
turns in pairs, so every family gets as many scenarios as the others, half in each world.

- Start: a random pose (uniform heading) and a goal ``DISTANCES[world]`` metres from it in a straight line,
  drawn and checked without any method under test (``mplog.experiments.scenarios``): both keep ``CLEARANCE``
  metres between the robot's disk and the nearest obstacle, and an 8-connected grid A* that keeps the whole disk
  clear joins them on the world's ground-truth costmap, bounded by expansions, not by a clock. Draws that fail
  are redrawn.
- Time limit: ``BASE_TIME`` plus ``TIME_PER_METRE`` for every metre of that grid path's length
  (about 28 s for the paper's 3.6 m; the paper's and Table I's 20 s are too short for the 10 m of open).
  Every arm (``mplog.experiments.arms``; by default ours, move_base with the DWA and Nav2 with MPPI) stops by
  the same rule (the task's stop tolerance) and on the same localization.
- Faults, one family per scenario (``FAMILIES``): one side capped at 3 to 7 rad/s (the side drawn); both
  sides capped at one value in 3 to 7 rad/s; soft tyres on one side, both wheels of the side drawn at a
  radius scale of 0.85 to 0.95 (the paper's "missing air in the wheel of one side"); a payload of 5 to 15 kg
  at base_link; a flat battery, the motors' torque limit scaled by 0.5 to 0.8 (measured on the healthy
  Jackal: at 0.5 a 1 rad/s turn on the spot makes 0.40 of the healthy yaw in 3 s, and at 0.47 and below
  none at all, while straight driving hardly changes; 0.8 is nearly healthy).

The library for both worlds is the one learned from the healthy lab log: a motion primitive is how the
robot moves relative to where it starts, on the same floor (the simulator's friction is the same in every
world), so a healthy open log would give the same motions; one library keeps the world the only thing
that differs between the two halves.
"""

from __future__ import annotations

import math
import re
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mplog.defaults import METHOD_ARMS
from mplog.errors import InputError
from mplog.experiments.arms import ARMS, ArmInput, parse_arms
from mplog.experiments.fairness import STATED_RULES
from mplog.experiments.figures import arm_label, plot_suite
from mplog.experiments.healthy_log import HealthyLog, HealthyLogSpec, healthy_library
from mplog.experiments.report_parts import arms_sentence, heading, library_time, outcome_mark
from mplog.experiments.runner import (
    Trial,
    check_localization,
    describe_localization,
    reason_kind,
    run_row,
    run_trials,
)
from mplog.experiments.scenarios import CLEARANCE, FaultRanges, Scenario, WorldCheck, draw_faults
from mplog.io.atomic import write_text
from mplog.io.jsonfile import write_document
from mplog.planning.costmap import Costmap
from mplog.progress import task
from mplog.robot import Robot
from mplog.sim.run_result import DEFAULT_STOP_TOLERANCE, DEFAULT_XY_TOLERANCE, NavigationTask, RunResult
from mplog.text import markdown_table
from mplog.world import World

SUITE_FORMAT_VERSION = 1
WORLDS = ("lab", "open")
FAMILIES = ("one side capped", "both capped", "soft tyres, one side", "payload", "flat battery")
RANGES = FaultRanges()
DISTANCES = {"lab": (2.0, 6.0), "open": (3.0, 10.0)}
"""Straight-line metres from start to goal, by world."""
BASE_TIME, TIME_PER_METRE = 10.0, 5.0


@dataclass(frozen=True)
class SuiteSettings:
    n: int = 50
    seed: int = 0
    arms: tuple[str, ...] = METHOD_ARMS
    spec: HealthyLogSpec = field(default_factory=HealthyLogSpec)
    localization: str = "ground-truth"
    stop_tolerance: float = DEFAULT_STOP_TOLERANCE
    xy_tolerance: float = DEFAULT_XY_TOLERANCE
    jobs: int = 1
    scheduler: str | None = None
    """A running Dask scheduler's address: the runs go to its workers instead of ``jobs`` local processes."""

    def __post_init__(self) -> None:
        check_localization(self.localization)
        parse_arms(",".join(self.arms))
        if self.n < 1:
            raise InputError(f"--n must be at least 1, got {self.n}")
        if self.seed < 0:
            raise InputError(f"--seed must be 0 or more, got {self.seed}")


def draw_scenario(index: int, seed: int, check: WorldCheck) -> Scenario:
    """Scenario ``index`` of ``seed`` in ``check``'s world (its family set by the index)."""
    rng = np.random.default_rng([seed, index])
    family = FAMILIES[(index // len(WORLDS)) % len(FAMILIES)]
    faults, fault = draw_faults(family, rng, RANGES)
    distances = DISTANCES.get(check.world.name, DISTANCES["open"])
    start, goal, length = check.draw_route(rng, straight=distances)
    limit = float(math.ceil(BASE_TIME + TIME_PER_METRE * length))
    return Scenario(index, check.world.name, family, fault, faults, start, goal, length, limit)


def draw_scenarios(n: int, seed: int, robot: Robot) -> list[Scenario]:
    checks = {name: WorldCheck(World.load(name), robot) for name in WORLDS}
    return [draw_scenario(i, seed, checks[WORLDS[i % len(WORLDS)]]) for i in range(n)]


@dataclass(frozen=True)
class Suite:
    settings: SuiteSettings
    healthy: HealthyLog
    scenarios: list[Scenario]
    runs: list[dict[str, RunResult]]
    wall_time: float
    written: list[Path]

    def describe(self) -> str:
        n = len(self.scenarios)
        reached = ", ".join(f"{arm_label(m)} {sum(r[m].success for r in self.runs)}/{n}" for m in self.settings.arms)
        tol = self.settings.xy_tolerance
        return (
            f"suite: {n} scenarios in {', '.join(WORLDS)}; within {tol:g} m without collision: {reached}; "
            f"{self.wall_time:.0f} s -> {self.written[0].parent}/"
        )


def run_suite(settings: SuiteSettings, output: str | Path, cache: str | Path, command: str) -> Suite:
    """Draw, run and write ``suite.md``, ``suite.json`` and ``suite.png``."""
    started = time.perf_counter()
    output = Path(output)
    healthy = healthy_library(settings.spec, cache)
    library, worlds = healthy.library, {name: World.load(name) for name in WORLDS}
    scenarios = draw_scenarios(settings.n, settings.seed, library.robot)
    trials = [
        Trial(
            f"{s.index:03d}",
            NavigationTask(
                worlds[s.world],
                library.robot,
                goal=s.goal,
                start=s.start,
                faults=s.faults,
                time_limit=s.time_limit,
                xy_tolerance=settings.xy_tolerance,
                stop_tolerance=settings.stop_tolerance,
                seed=settings.seed,
            ),
            {"scenario": s.index},
        )
        for s in scenarios
    ]
    inputs = ArmInput(trials[0].task, check_localization(settings.localization), library.to_dict())
    with task("suite: runs", total=len(settings.arms) * len(trials)) as advance:
        runs = run_trials(
            trials, settings.arms, inputs, settings.jobs, on_run=lambda *_: advance(), scheduler=settings.scheduler
        )
    written = _write(output, settings, healthy, scenarios, runs, command, started)
    return Suite(settings, healthy, scenarios, runs, time.perf_counter() - started, written)


def _write(
    output: Path,
    settings: SuiteSettings,
    healthy: HealthyLog,
    scenarios: list[Scenario],
    runs: list[dict[str, RunResult]],
    command: str,
    started: float,
) -> list[Path]:
    rows = [
        {"scenario": s.index, "world": s.world, "family": s.family, "fault": s.fault, "method": m, **run_row(r[m])}
        for s, r in zip(scenarios, runs, strict=True)
        for m in settings.arms
    ]
    figure = plot_suite(output / "suite.png", rows, settings.arms, FAMILIES, settings.xy_tolerance)
    body = {
        "command": command,
        "seed": settings.seed,
        "n": settings.n,
        "localization": settings.localization,
        "xy_tolerance": settings.xy_tolerance,
        "stop_tolerance": settings.stop_tolerance,
        **STATED_RULES,
        "arms": {arm: ARMS[arm].description for arm in settings.arms},
        "library": {
            **healthy.to_dict(),
            "build_seconds": healthy.build_seconds,
            "used_for": list(WORLDS),
        },
        "draws": {
            "families": list(FAMILIES),
            "cap_range": RANGES.cap,
            "tyre_range": RANGES.tyre,
            "payload_range": RANGES.payload,
            "torque_range": RANGES.torque,
            "distances": DISTANCES,
            "clearance": CLEARANCE,
            "time_limit": {"base": BASE_TIME, "per_metre": TIME_PER_METRE},
        },
        "families": _family_stats(rows, settings.arms),
        "aborts": _aborts(rows, healthy.library.robot.footprint_radius),
        "scenarios": [s.to_dict() for s in scenarios],
        "runs": rows,
    }
    body["wall_time"] = time.perf_counter() - started
    json_file = write_document(output / "suite.json", "suite", SUITE_FORMAT_VERSION, body)
    md = write_text(output / "suite.md", _markdown(body, settings.arms, scenarios, runs))
    return [md, json_file, figure]


def _family_stats(rows: Sequence[dict[str, Any]], arms: Sequence[str]) -> list[dict[str, Any]]:
    stats = []
    for family in (*FAMILIES, "all"):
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


def _aborts(rows: Sequence[dict[str, Any]], robot_radius: float) -> list[dict[str, Any]]:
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


def _end_reasons(body: dict[str, Any], arms: Sequence[str]) -> list[str]:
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


def _markdown(
    body: dict[str, Any], arms: Sequence[str], scenarios: list[Scenario], runs: list[dict[str, RunResult]]
) -> str:
    lib = body["library"]
    wall = f"{body['wall_time']:.0f} s wall time on this machine ({library_time(lib)})"
    lines = [
        *heading(
            "Beyond Table I: randomized scenarios, ours against the baselines",
            body["command"],
            body["seed"],
            f"{body['n']} scenarios, {wall}",
        ),
        "",
        _library_sentence(lib),
        "",
        arms_sentence(arms),
        "",
        _scenarios_sentence(body),
        "",
        *_family_table(body["families"], arms),
        "",
        *_end_reasons(body, arms),
        "",
        "![success rate and distance to goal per fault family](suite.png)",
        "",
        "## Every scenario",
        "",
        *_scenario_table(arms, scenarios, runs),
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


def _family_table(families: Sequence[dict[str, Any]], arms: Sequence[str]) -> list[str]:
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


def _scenario_table(arms: Sequence[str], scenarios: list[Scenario], runs: list[dict[str, RunResult]]) -> list[str]:
    columns = ["#", "world", "fault", "start (x, y, yaw)", "goal", "grid path (m)", "limit (s)"]
    rows = []
    for s, pair in zip(scenarios, runs, strict=True):
        cells = []
        for method in arms:
            run = pair[method]
            reason = run.end_reason if len(run.end_reason) <= 50 else run.end_reason[:48].rstrip() + "..."
            mark = outcome_mark(run.success, run.reached, "collided")
            cells.append(f"{mark} {run.distance_to_goal:.3f} m, {run.run_time:.1f} s ({reason})")
        start = f"({s.start[0]:.2f}, {s.start[1]:.2f}, {s.start[2]:.2f})"
        goal = f"({s.goal[0]:.2f}, {s.goal[1]:.2f})"
        rows.append(
            [str(s.index), s.world, s.fault, start, goal, f"{s.grid_path_length:.2f}", f"{s.time_limit:g}", *cells]
        )
    return markdown_table([*columns, *(arm_label(a) for a in arms)], rows)
