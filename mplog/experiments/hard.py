"""``mplog experiment hard``: every arm on the same hard scenarios, under the same rules, with statistics.

Scenarios (``mplog.experiments.scenarios``, drawn without any method under test): scenario ``i`` is in world
``worlds[i % len(worlds)]`` with fault family ``families[(i // len(worlds)) % len(families)]``, so families and
worlds take turns evenly; start and goal are ``ROUTE`` metres apart along the grid check's path. The time limit
scales with what the faulty robot can still do: ``BASE_TIME + TIME_PER_METRE * route / speed_fraction``. For
``ours-kept`` each scenario also draws ``WARMUPS`` earlier routes in the same world, driven with the same
faults and one library before the measured run.

Every run's headline numbers are written to ``runs/<scenario>-<arm>.json`` as it finishes; a run whose file
is there with the same scenario, world, rules, library and code is not run again, so an interrupted experiment
resumes, and one run on changed code starts over.
The report (``hard.md``, ``hard.json`` as ``mplog.hard``, one figure per family and an ablation figure) is
written from every finished run.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mplog import __version__
from mplog.defaults import DEFAULT_ARMS, HARD_FAMILIES, HARD_WORLDS
from mplog.errors import InputError
from mplog.experiments.arms import ARMS, ArmInput, parse_arms
from mplog.experiments.clearance import closest_approach
from mplog.experiments.fairness import RULES, STATED_RULES, check_same_rules, rules_of
from mplog.experiments.healthy_log import HealthyLog, HealthyLogSpec, healthy_library
from mplog.experiments.runner import Trial, check_localization, run_row, run_trials
from mplog.experiments.scenarios import (
    CLEARANCE,
    FaultRanges,
    Scenario,
    WorldCheck,
    draw_faults,
    speed_fraction,
)
from mplog.io.atomic import write_text
from mplog.io.jsonfile import read_document, write_document
from mplog.planning.costmap import Costmap
from mplog.progress import task
from mplog.provenance import code_hash
from mplog.robot import Robot
from mplog.sim.run_result import DEFAULT_STOP_TOLERANCE, DEFAULT_XY_TOLERANCE, NavigationTask, RunResult
from mplog.world import World

HARD_FORMAT_VERSION = 1
RUN_ROW_VERSION = 1
WORLDS = HARD_WORLDS
FAMILIES = {
    "cap-one": "one side capped",
    "cap-both": "both capped",
    "soft-tyre": "soft tyres, one side",
    "payload": "payload",
    "flat-battery": "flat battery",
    "low-friction": "low friction",
    "compound": "compound",
    "mid-run": "one side capped mid-run",
}
"""Command-line name -> fault family."""
if tuple(FAMILIES) != HARD_FAMILIES:  # the command line lists HARD_FAMILIES without importing this module
    raise RuntimeError(f"mplog.defaults.HARD_FAMILIES {HARD_FAMILIES} must name the families here, {tuple(FAMILIES)}")
RANGES = FaultRanges(
    cap=(2.0, 7.0), tyre=(0.8, 0.95), payload=(5.0, 20.0), torque=(0.4, 0.8), friction=(0.3, 0.6), onset=(5.0, 20.0)
)
ROUTE = (5.0, 30.0)
"""Metres along the grid check's path from start to goal."""
WARMUP_ROUTE = (3.0, 12.0)
WARMUPS = 2
BASE_TIME, TIME_PER_METRE = 10.0, 4.0


@dataclass(frozen=True)
class HardScenario:
    scenario: Scenario
    warmups: tuple[tuple[tuple[float, float, float], tuple[float, float], float], ...]
    """(start, goal, time limit) of each ``ours-kept`` warm-up route."""

    def to_dict(self) -> dict[str, Any]:
        return {
            **self.scenario.to_dict(),
            "warmups": [{"start": list(s), "goal": list(g), "time_limit": t} for s, g, t in self.warmups],
        }


@dataclass(frozen=True)
class HardSettings:
    n: int = 40
    seed: int = 0
    arms: tuple[str, ...] = DEFAULT_ARMS
    worlds: tuple[str, ...] = WORLDS
    families: tuple[str, ...] = HARD_FAMILIES
    """Command-line names (keys of ``FAMILIES``)."""
    spec: HealthyLogSpec = field(default_factory=HealthyLogSpec)
    localization: str = "ground-truth"
    stop_tolerance: float = DEFAULT_STOP_TOLERANCE
    xy_tolerance: float = DEFAULT_XY_TOLERANCE
    jobs: int = 1
    scheduler: str | None = None
    """A running Dask scheduler's address: the runs go to its workers instead of ``jobs`` local processes."""

    def __post_init__(self) -> None:
        if self.n < 1:
            raise InputError(f"--n must be at least 1, got {self.n}")
        if self.seed < 0:
            raise InputError(f"--seed must be 0 or more, got {self.seed}")
        check_localization(self.localization)
        parse_arms(",".join(self.arms))
        for world in self.worlds:
            World.load(world)  # a one-line error for an unknown world
        if not self.worlds:
            raise InputError("--worlds: give one or more worlds")
        unknown = [f for f in self.families if f not in FAMILIES]
        if unknown or not self.families:
            raise InputError(f"--families: unknown family {unknown or '(none)'}: use some of {', '.join(FAMILIES)}")
        if not (math.isfinite(self.stop_tolerance) and self.stop_tolerance > 0):
            raise InputError(f"--stop-tolerance must be a positive number of metres, got {self.stop_tolerance}")
        if not (math.isfinite(self.xy_tolerance) and self.xy_tolerance > 0):
            raise InputError(f"--xy-tolerance must be a positive number of metres, got {self.xy_tolerance}")

    def rules(self) -> dict[str, Any]:
        return {
            "localization": self.localization,
            "stop_tolerance": self.stop_tolerance,
            "xy_tolerance": self.xy_tolerance,
            **STATED_RULES,
        }


def _limit(route: float, fraction: float) -> float:
    return float(math.ceil(BASE_TIME + TIME_PER_METRE * route / fraction))


def draw_hard_scenario(index: int, settings: HardSettings, checks: dict[str, WorldCheck], robot: Robot) -> HardScenario:
    """Scenario ``index``: its world and family by turns, its faults, route and warm-ups from its own generators."""
    worlds, families = settings.worlds, settings.families
    world = worlds[index % len(worlds)]
    family = FAMILIES[families[(index // len(worlds)) % len(families)]]
    rng = np.random.default_rng([settings.seed, index])
    faults, fault = draw_faults(family, rng, RANGES)
    check = checks[world]
    start, goal, length = check.draw_route(rng, route=ROUTE)
    fraction = speed_fraction(faults, robot)
    scenario = Scenario(index, world, family, fault, faults, start, goal, length, _limit(length, fraction))
    warm_rng = np.random.default_rng([settings.seed, index, 1])
    warmups = []
    for _ in range(WARMUPS):
        s, g, length = check.draw_route(warm_rng, route=WARMUP_ROUTE)
        warmups.append((s, g, _limit(length, fraction)))
    return HardScenario(scenario, tuple(warmups))


def draw_hard_scenarios(settings: HardSettings, robot: Robot) -> list[HardScenario]:
    checks = {name: WorldCheck(World.load(name), robot) for name in settings.worlds}
    return [draw_hard_scenario(i, settings, checks, robot) for i in range(settings.n)]


@dataclass(frozen=True)
class Hard:
    settings: HardSettings
    scenarios: list[HardScenario]
    rows: list[dict[str, Any]]
    ran: int
    """Runs made by this invocation (the others were resumed from their files)."""
    wall_time: float
    written: list[Path]

    def describe(self) -> str:
        parts = []
        for arm in self.settings.arms:
            mine = [r for r in self.rows if r["arm"] == arm]
            parts.append(f"{arm} {sum(r['success'] for r in mine)}/{len(mine)}")
        return (
            f"hard: {len(self.scenarios)} scenarios, {len(self.rows)} runs ({self.ran} run now, the rest resumed); "
            f"success: {', '.join(parts)}; {self.wall_time:.0f} s -> {self.written[0].parent}/"
        )


def _task(world: World, robot: Robot, s: Scenario, settings: HardSettings, start: Any, goal: Any, limit: float):
    return NavigationTask(
        world,
        robot,
        goal=goal,
        start=start,
        faults=s.faults,
        time_limit=limit,
        xy_tolerance=settings.xy_tolerance,
        stop_tolerance=settings.stop_tolerance,
        seed=settings.seed,
    )


def _key(scenario: HardScenario, arm: str, settings: HardSettings, healthy: HealthyLog, world: World, code: str) -> str:
    """What a finished run's file must match to be reused: the scenario, the world's description (an edited world
    file of the same name must not reuse old runs), the arm, the rules, the library and mplog's code."""
    doc = {
        "scenario": scenario.to_dict(),
        "world": world.to_dict(),
        "arm": arm,
        "rules": settings.rules(),
        "library": healthy.spec.to_dict(),
        "mplog": __version__,
        "code": code,
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:16]


def run_hard(settings: HardSettings, output: str | Path, cache: str | Path, command: str) -> Hard:
    """Draw the scenarios, run every arm that has no finished file, and write the report."""
    from mplog.primitives.kinematic import designed_library

    started = time.perf_counter()
    output = Path(output)
    runs_dir = output / "runs"
    healthy = healthy_library(settings.spec, cache)
    robot = healthy.library.robot
    worlds = {name: World.load(name) for name in settings.worlds}
    costmaps = {name: Costmap.from_world(w, robot.footprint_radius) for name, w in worlds.items()}
    scenarios = draw_hard_scenarios(settings, robot)
    trials = []
    for hs in scenarios:
        s, world = hs.scenario, worlds[hs.scenario.world]
        trials.append(
            Trial(
                f"{s.index:03d}",
                _task(world, robot, s, settings, s.start, s.goal, s.time_limit),
                {"scenario": s.index},
                tuple(_task(world, robot, s, settings, ws, wg, wl) for ws, wg, wl in hs.warmups),
            )
        )
    code = code_hash()
    keys = {
        (i, arm): _key(hs, arm, settings, healthy, worlds[hs.scenario.world], code)
        for i, hs in enumerate(scenarios)
        for arm in settings.arms
    }
    rows: dict[tuple[int, str], dict[str, Any]] = {}
    for (i, arm), key in keys.items():
        path = runs_dir / f"{i:03d}-{arm}.json"
        if path.is_file():
            doc = read_document(path, "hard-run", RUN_ROW_VERSION)
            if doc.get("key") == key:
                rows[(i, arm)] = doc["row"]
    resumed = len(rows)

    def finished(i: int, arm: str, run: RunResult) -> None:
        s = scenarios[i].scenario
        row = {
            "scenario": s.index,
            "world": s.world,
            "family": s.family,
            "fault": s.fault,
            "arm": arm,
            **run_row(run),
            "closest_approach": closest_approach(run, costmaps[s.world], robot),
            "rules": rules_of(run),
        }
        path = write_document(
            runs_dir / f"{i:03d}-{arm}.json", "hard-run", RUN_ROW_VERSION, {"key": keys[(i, arm)], "row": row}
        )
        rows[(i, arm)] = read_document(path, "hard-run", RUN_ROW_VERSION)["row"]  # as a resumed run reads it
        advance()

    inputs = ArmInput(
        trials[0].task,
        check_localization(settings.localization),
        healthy.library.to_dict(),
        designed_library(robot).to_dict() if "ours-designed" in settings.arms else None,
    )
    todo = len(keys) - resumed
    with task("hard: runs", total=todo) as advance:
        run_trials(
            trials,
            settings.arms,
            inputs,
            settings.jobs,
            on_run=finished,
            skip=lambda i, a: (i, a) in rows,
            scheduler=settings.scheduler,
        )
    ordered = [rows[(i, arm)] for i in range(len(scenarios)) for arm in settings.arms]
    for i in range(len(scenarios)):
        check_same_rules({arm: rows[(i, arm)]["rules"] for arm in settings.arms}, f"{i:03d}")
    written = _write(output, settings, healthy, scenarios, ordered, command, started)
    return Hard(settings, scenarios, ordered, todo, time.perf_counter() - started, written)


def _write(
    output: Path,
    settings: HardSettings,
    healthy: HealthyLog,
    scenarios: list[HardScenario],
    rows: list[dict[str, Any]],
    command: str,
    started: float,
) -> list[Path]:
    """Figures, then the JSON, then the Markdown from the JSON as written (``hard_report``), so a fresh run's
    report is the one ``mplog experiment report`` renders again from its folder."""
    from mplog.experiments.hard_report import markdown, statistics, write_figures

    body = {
        "command": command,
        "seed": settings.seed,
        "n": settings.n,
        "arms": {arm: ARMS[arm].description for arm in settings.arms},
        "worlds": list(settings.worlds),
        "families": {f: FAMILIES[f] for f in settings.families},
        "rules": {**settings.rules(), "shared_by_every_arm": list(RULES)},
        "draws": {
            "ranges": RANGES.to_dict(),
            "route": ROUTE,
            "clearance": CLEARANCE,
            "time_limit": {"base": BASE_TIME, "per_metre": TIME_PER_METRE, "divided_by": "speed_fraction"},
            "warmups": {"count": WARMUPS, "route": WARMUP_ROUTE},
        },
        "library": healthy.to_dict(),
        "stats": statistics(rows, settings.arms, [FAMILIES[f] for f in settings.families], settings.worlds),
        "scenarios": [s.to_dict() for s in scenarios],
        "runs": rows,
    }
    figures = write_figures(output, body)
    body["wall_time"] = time.perf_counter() - started
    json_file = write_document(output / "hard.json", "hard", HARD_FORMAT_VERSION, body)
    md = write_text(output / "hard.md", markdown(read_document(json_file, "hard", HARD_FORMAT_VERSION)))
    return [md, json_file, *figures]
