"""Beyond the paper: randomized scenarios in ``lab`` and ``open``, both methods, per fault family.

Scenario ``i`` of seed ``S`` is drawn from its own generator (``default_rng([S, i])``), so ``--n 10`` is the
first ten scenarios of ``--n 50``. Worlds alternate (even ``i`` lab, odd open) and the fault families take
turns in pairs, so every family gets as many scenarios as the others, half in each world.

- Start: a random pose (uniform heading) whose cell keeps ``CLEARANCE`` metres between the robot's disk
  and the nearest obstacle. Goal: a random point with the same clearance, ``DISTANCES[world]`` metres from
  the start in a straight line, that the healthy library can reach: the MP planner (the adaptive
  navigator's first plan, to the task's tolerance) and an 8-connected grid A* that keeps the footprint's whole
  disk clear (``grid_astar``) both find a path on the world's ground-truth costmap. Draws that fail are
  redrawn. (The baseline's own global planner, navfn on costmap_2d costs, lets the centre come as close as the
  inscribed radius; the draw keeps the stricter check, so the scenarios are the same as before it changed.)
- Time limit: ``BASE_TIME`` plus ``TIME_PER_METRE`` for every metre of that grid path's length
  (about 28 s for the paper's 3.6 m; the paper's and Table I's 20 s are too short for the 10 m of open).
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
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mplog import __version__
from mplog.errors import InputError, PlanningError
from mplog.experiments.figures import plot_suite
from mplog.experiments.healthy_log import HealthyLog, HealthyLogSpec, healthy_library
from mplog.experiments.runner import METHOD_NAMES, METHODS, Trial, reason_kind, run_row, run_trials
from mplog.io.atomic import write_text
from mplog.io.jsonfile import write_document
from mplog.planning.astar import MotionPlanner, PlannerSettings
from mplog.planning.costmap import Costmap
from mplog.planning.grid_search import grid_astar
from mplog.primitives.library import Library
from mplog.progress import task
from mplog.sim.faults import Faults
from mplog.sim.run_result import DEFAULT_XY_TOLERANCE, NavigationTask, RunResult
from mplog.world import World

SUITE_FORMAT_VERSION = 1
WORLDS = ("lab", "open")
FAMILIES = ("one side capped", "both capped", "soft tyres, one side", "payload", "flat battery")
CAP_RANGE = (3.0, 7.0)
"""rad/s of a capped side (the paper's 5 in the middle)."""
TYRE_RANGE = (0.85, 0.95)
PAYLOAD_RANGE = (5.0, 15.0)
"""kg, carried at base_link."""
TORQUE_RANGE = (0.5, 0.8)
DISTANCES = {"lab": (2.0, 6.0), "open": (3.0, 10.0)}
"""Straight-line metres from start to goal, by world."""
CLEARANCE = 0.3
"""Metres between the robot's disk and the nearest obstacle at the start and the goal."""
BASE_TIME, TIME_PER_METRE = 10.0, 5.0
MAX_DRAWS = 1000
CHECK_TIME_LIMIT = 2.0
"""Seconds the reachability check's MP search may take."""


@dataclass(frozen=True)
class Scenario:
    index: int
    world: str
    family: str
    fault: str
    """The drawn fault in words (which side, how much)."""
    faults: Faults
    start: tuple[float, float, float]
    goal: tuple[float, float]
    grid_path_length: float
    """Metres of the grid planner's shortest path on the ground-truth costmap."""
    time_limit: float

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["faults"] = self.faults.to_dict()
        return d


@dataclass(frozen=True)
class SuiteSettings:
    n: int = 50
    seed: int = 0
    spec: HealthyLogSpec = field(default_factory=HealthyLogSpec)
    localization: str = "ground-truth"
    jobs: int = 1

    def __post_init__(self) -> None:
        if self.n < 1:
            raise InputError(f"--n must be at least 1, got {self.n}")
        if self.seed < 0:
            raise InputError(f"--seed must be 0 or more, got {self.seed}")


def draw_faults(family: str, rng: np.random.Generator) -> tuple[Faults, str]:
    """A fault set of ``family`` and its description in words."""
    if family == "one side capped":
        side = str(rng.choice(["left", "right"]))
        cap = round(float(rng.uniform(*CAP_RANGE)), 2)
        return Faults(**{f"{side}_speed_cap": cap}), f"{side} side capped at {cap:.2f} rad/s"
    if family == "both capped":
        cap = round(float(rng.uniform(*CAP_RANGE)), 2)
        return Faults(left_speed_cap=cap, right_speed_cap=cap), f"both sides capped at {cap:.2f} rad/s"
    if family == "soft tyres, one side":
        side = str(rng.choice(["left", "right"]))
        scale = round(float(rng.uniform(*TYRE_RANGE)), 3)
        wheels = ("fl", "rl") if side == "left" else ("fr", "rr")
        return Faults(**{f"wheel_radius_scale_{w}": scale for w in wheels}), f"{side} tyres at {scale:.3f} radius"
    if family == "payload":
        kg = round(float(rng.uniform(*PAYLOAD_RANGE)), 1)
        return Faults(payload_kg=kg), f"{kg:.1f} kg payload"
    if family == "flat battery":
        scale = round(float(rng.uniform(*TORQUE_RANGE)), 2)
        return Faults(torque_scale=scale), f"torque limit x {scale:.2f}"
    raise InputError(f"fault family '{family}': use one of {', '.join(FAMILIES)}")


class _WorldCheck:
    """A world's costmap and the healthy library's planner on it, to draw reachable starts and goals."""

    def __init__(self, world: World, library: Library) -> None:
        self.world = world
        self.costmap = Costmap.from_world(world, library.robot.footprint_radius)
        settings = PlannerSettings(xy_tolerance=DEFAULT_XY_TOLERANCE, time_limit=CHECK_TIME_LIMIT)
        self.planner = MotionPlanner(library.enabled_exemplars(), self.costmap, settings)
        self.min_clearance = library.robot.footprint_radius + CLEARANCE

    def free_point(self, rng: np.random.Generator) -> np.ndarray:
        xmin, xmax, ymin, ymax = self.world.bounds
        for _ in range(MAX_DRAWS):
            xy = rng.uniform([xmin, ymin], [xmax, ymax])
            if float(self.costmap.clearance_at(xy)) >= self.min_clearance:
                return xy
        raise InputError(f"world {self.world.name}: found no free point in {MAX_DRAWS} draws")

    def reachable(self, start: tuple[float, float, float], goal: tuple[float, float]) -> float | None:
        """Metres of the grid path when both planners reach ``goal`` from ``start``, else None."""
        try:
            self.planner.plan(start, goal)
            return grid_astar(self.costmap, start[:2], goal).length
        except PlanningError:
            return None


def draw_scenario(index: int, seed: int, check: _WorldCheck) -> Scenario:
    """Scenario ``index`` of ``seed`` in ``check``'s world (its family set by the index)."""
    rng = np.random.default_rng([seed, index])
    family = FAMILIES[(index // len(WORLDS)) % len(FAMILIES)]
    faults, fault = draw_faults(family, rng)
    lo, hi = DISTANCES.get(check.world.name, DISTANCES["open"])
    for _ in range(MAX_DRAWS):
        sx, sy = check.free_point(rng)
        start = (round(float(sx), 2), round(float(sy), 2), round(float(rng.uniform(-math.pi, math.pi)), 3))
        gx, gy = check.free_point(rng)
        goal = (round(float(gx), 2), round(float(gy), 2))
        if not lo <= math.hypot(goal[0] - start[0], goal[1] - start[1]) <= hi:
            continue
        length = check.reachable(start, goal)
        if length is not None:
            limit = float(math.ceil(BASE_TIME + TIME_PER_METRE * length))
            return Scenario(index, check.world.name, family, fault, faults, start, goal, length, limit)
    raise InputError(f"world {check.world.name}: no reachable start and goal in {MAX_DRAWS} draws")


def draw_scenarios(n: int, seed: int, library: Library) -> list[Scenario]:
    checks = {name: _WorldCheck(World.load(name), library) for name in WORLDS}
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
        reached = {m: sum(r[m].success for r in self.runs) for m in METHODS}
        return (
            f"suite: {n} scenarios in {', '.join(WORLDS)}; within {DEFAULT_XY_TOLERANCE:g} m: normal navigation "
            f"{reached['dwa']}/{n}, ours {reached['mp']}/{n}; {self.wall_time:.0f} s -> {self.written[0].parent}/"
        )


def run_suite(settings: SuiteSettings, output: str | Path, cache: str | Path, command: str) -> Suite:
    """Draw, run and write ``suite.md``, ``suite.json`` and ``suite.png``."""
    started = time.perf_counter()
    output = Path(output)
    healthy = healthy_library(settings.spec, cache)
    library, worlds = healthy.library, {name: World.load(name) for name in WORLDS}
    scenarios = draw_scenarios(settings.n, settings.seed, library)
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
                seed=settings.seed,
            ),
            {"scenario": s.index},
        )
        for s in scenarios
    ]
    with task("suite: runs", total=2 * len(trials)) as advance:
        runs = run_trials(trials, library, settings.localization, settings.jobs, on_run=lambda *_: advance())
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
        {"scenario": s.index, "world": s.world, "family": s.family, "fault": s.fault, **run_row(r[m])}
        for s, r in zip(scenarios, runs, strict=True)
        for m in METHODS
    ]
    figure = plot_suite(output / "suite.png", rows, FAMILIES, DEFAULT_XY_TOLERANCE)
    body = {
        "command": command,
        "seed": settings.seed,
        "n": settings.n,
        "localization": settings.localization,
        "xy_tolerance": DEFAULT_XY_TOLERANCE,
        "library": {
            "spec": healthy.spec.to_dict(),
            "primitives": healthy.library.member_count,
            "clusters": len(healthy.library),
            "cached": healthy.cached,
            "build_seconds": healthy.build_seconds,
            "used_for": list(WORLDS),
        },
        "draws": {
            "families": list(FAMILIES),
            "cap_range": CAP_RANGE,
            "tyre_range": TYRE_RANGE,
            "payload_range": PAYLOAD_RANGE,
            "torque_range": TORQUE_RANGE,
            "distances": DISTANCES,
            "clearance": CLEARANCE,
            "time_limit": {"base": BASE_TIME, "per_metre": TIME_PER_METRE},
        },
        "families": _family_stats(rows),
        "aborts": _aborts(rows, healthy.library.robot.footprint_radius),
        "scenarios": [s.to_dict() for s in scenarios],
        "runs": rows,
    }
    body["wall_time"] = time.perf_counter() - started
    json_file = write_document(output / "suite.json", "suite", SUITE_FORMAT_VERSION, body)
    md = write_text(output / "suite.md", _markdown(body, scenarios, runs))
    return [md, json_file, figure]


def _family_stats(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    stats = []
    for family in (*FAMILIES, "all"):
        entry: dict[str, Any] = {"family": family}
        for method in METHODS:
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
    """Normal navigation's aborts by kind: how many, the global planner's last failures (no valid plan) and how far
    from the nearest obstacle the robot stood at the end (exact, to the obstacle cells' squares)."""
    aborted = [r for r in rows if r["method"] == "dwa" and reason_kind(r["end_reason"]) == "aborted"]
    costmaps: dict[str, Costmap] = {}
    out = []
    for reason in sorted({r["end_reason"] for r in aborted}):
        group = [r for r in aborted if r["end_reason"] == reason]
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
                "end_reason": reason,
                "runs": len(group),
                "scenarios": [r["scenario"] for r in group],
                "end_clearance": [min(clearance), max(clearance)],
                "end_clearance_exact_up_to": reach,
                "last_planning_failures": dict(failures.most_common()),
            }
        )
    return out


def _end_reasons(body: dict[str, Any]) -> list[str]:
    """How the runs ended, per method, and what normal navigation's aborts were."""
    rows = body["runs"]
    lines = []
    for method in METHODS:
        mine = [r for r in rows if r["method"] == method]
        kinds = Counter(reason_kind(r["end_reason"]) for r in mine)
        parts = []
        for kind, count in kinds.most_common():
            hits = sum(r["success"] for r in mine if reason_kind(r["end_reason"]) == kind)
            parts.append(f"{kind} {count} ({hits} within the tolerance)")
        lines.append(f"- {METHOD_NAMES[method]} ended by: " + "; ".join(parts) + ".")
    for entry in body["aborts"]:
        lo, hi = entry["end_clearance"]
        reach = entry["end_clearance_exact_up_to"]
        if lo >= reach:
            span = f"more than {reach:.2f}"
        else:
            span = f"{lo:.2f} to " + (f"more than {reach:.2f}" if hi >= reach else f"{hi:.2f}")
        what = entry["end_reason"].removeprefix("aborted: ")
        line = (
            f"- normal navigation's {entry['runs']} aborts for {what} (scenarios "
            f"{', '.join(str(i) for i in entry['scenarios'])}): move_base ran its recoveries and gave up; the robot "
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


def _markdown(body: dict[str, Any], scenarios: list[Scenario], runs: list[dict[str, RunResult]]) -> str:
    lib, draws = body["library"], body["draws"]
    spec = lib["spec"]
    tol = body["xy_tolerance"]
    built = (
        "the library from the cache" if lib["cached"] else f"of which {lib['build_seconds']:.0f} s learning the library"
    )
    lines = [
        "# Beyond Table I: randomized scenarios, normal navigation against ours",
        "",
        f"Command: `{body['command']}`  ",
        f"Seed {body['seed']}, mplog {__version__}, {body['n']} scenarios, {body['wall_time']:.0f} s wall time on "
        f"this machine ({built}).",
        "",
        f"Library (both worlds): the healthy {spec['duration']:g} s teleop log in `{spec['world']}` (seed "
        f"{spec['seed']}), extracted and clustered aiming at {spec['clusters']}: {lib['primitives']} motion primitives "
        f"in {lib['clusters']} clusters. It serves `open` too: a primitive is a motion relative to its start on the "
        "same floor, so a healthy open log would give the same motions.",
        "",
        f"Scenarios: even ones in `lab`, odd ones in `open`; a random start (any heading) and goal, each "
        f"{draws['clearance']:g} m clear of obstacles, {draws['distances']['lab'][0]:g} to "
        f"{draws['distances']['lab'][1]:g} m apart in lab and {draws['distances']['open'][0]:g} to "
        f"{draws['distances']['open'][1]:g} m in open, reachable by the healthy library's MP planner and by an "
        "8-connected grid A* on the ground-truth costmap that keeps the footprint's whole disk clear; time limit "
        f"{draws['time_limit']['base']:g} s + {draws['time_limit']['per_metre']:g} s per metre of that grid path. "
        "Fault families take turns: one side "
        f"capped at {draws['cap_range'][0]:g} to {draws['cap_range'][1]:g} rad/s (side drawn); both sides capped at "
        f"one value in the same range; soft tyres on one side (both wheels of the side drawn) at radius scale "
        f"{draws['tyre_range'][0]:g} to {draws['tyre_range'][1]:g}; a {draws['payload_range'][0]:g} to "
        f"{draws['payload_range'][1]:g} kg payload at base_link; a flat battery, torque limit scaled by "
        f"{draws['torque_range'][0]:g} to {draws['torque_range'][1]:g}. Localization: "
        + (
            "the simulator's pose for both methods."
            if body["localization"] == "ground-truth"
            else "ours KISS-ICP on the simulated VLP-16, normal navigation wheel odometry."
        )
        + f" Success: ending within {tol:g} m of the goal.",
        "",
        "| Fault family | scenarios | normal navigation: success | distance to goal median / 90% / max (m) "
        "| ours: success | distance to goal median / 90% / max (m) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for entry in body["families"]:
        cells = []
        for method in METHODS:
            m = entry[method]
            rate = f"{m['successes']}/{m['runs']} ({100 * m['success_rate']:.0f}%)" if m["runs"] else "-"
            dist = (
                f"{m['distance_median']:.2f} / {m['distance_p90']:.2f} / {m['distance_max']:.2f}" if m["runs"] else "-"
            )
            cells += [rate, dist]
        name = f"**{entry['family']}**" if entry["family"] == "all" else entry["family"]
        lines.append(f"| {name} | {entry['dwa']['runs']} | " + " | ".join(cells) + " |")
    lines += ["", *_end_reasons(body), "", "![success rate and distance to goal per fault family](suite.png)"]
    lines += [
        "",
        "## Every scenario",
        "",
        "| # | world | fault | start (x, y, yaw) | goal | grid path (m) | limit (s) | normal navigation | ours |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for s, pair in zip(scenarios, runs, strict=True):
        cells = []
        for method in METHODS:
            run = pair[method]
            mark = "ok" if run.success else "**miss**"
            reason = run.end_reason if len(run.end_reason) <= 50 else run.end_reason[:48].rstrip() + "..."
            cells.append(f"{mark} {run.distance_to_goal:.3f} m, {run.run_time:.1f} s ({reason})")
        lines.append(
            f"| {s.index} | {s.world} | {s.fault} | ({s.start[0]:.2f}, {s.start[1]:.2f}, {s.start[2]:.2f}) | "
            f"({s.goal[0]:.2f}, {s.goal[1]:.2f}) | {s.grid_path_length:.2f} | {s.time_limit:g} | "
            + " | ".join(cells)
            + " |"
        )
    lines += [
        "",
        "Files: `suite.json` (`mplog.suite`: the settings, every scenario and every run's numbers), `suite.png`.",
        "",
    ]
    return "\n".join(lines)
