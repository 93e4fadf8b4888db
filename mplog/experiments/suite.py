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
  at base_link; a flat battery, the motors' torque limit scaled by 0.5 to 0.8 (the lower end leaves a turn on
  the spot little of its yaw while straight driving hardly changes, and 0.8 is nearly healthy:
  ``mplog bench friction --fault torque_scale=S`` measures both).

The library for both worlds is the one learned from the healthy lab log: a motion primitive is how the
robot moves relative to where it starts, on the same floor (the simulator's friction is the same in every
world), so a healthy open log would give the same motions; one library keeps the world the only thing
that differs between the two halves.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mplog.defaults import METHOD_ARMS
from mplog.errors import InputError
from mplog.experiments.arms import ARMS, ArmInput, parse_arms
from mplog.experiments.fairness import STATED_RULES
from mplog.experiments.figures import arm_label
from mplog.experiments.healthy_log import HealthyLog, HealthyLogSpec, healthy_library
from mplog.experiments.runner import Trial, check_localization, run_row, run_trials
from mplog.experiments.scenarios import CLEARANCE, FaultRanges, Scenario, WorldCheck, draw_faults
from mplog.experiments.suite_report import aborts, family_stats, markdown, write_figure
from mplog.io.atomic import write_text
from mplog.io.jsonfile import read_document, write_document
from mplog.progress import task
from mplog.robot import Robot
from mplog.sim.run_result import DEFAULT_STOP_TOLERANCE, DEFAULT_XY_TOLERANCE, NavigationTask, RunResult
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
    """The figure, then the JSON, then the Markdown from the JSON as written (``suite_report``), so a fresh run's
    report is the one ``mplog experiment report`` renders again from its folder."""
    rows = [
        {"scenario": s.index, "world": s.world, "family": s.family, "fault": s.fault, "method": m, **run_row(r[m])}
        for s, r in zip(scenarios, runs, strict=True)
        for m in settings.arms
    ]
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
        "families": family_stats(rows, settings.arms, FAMILIES),
        "aborts": aborts(rows, healthy.library.robot.footprint_radius),
        "scenarios": [s.to_dict() for s in scenarios],
        "runs": rows,
    }
    figure = write_figure(output, body)
    body["wall_time"] = time.perf_counter() - started
    json_file = write_document(output / "suite.json", "suite", SUITE_FORMAT_VERSION, body)
    md = write_text(output / "suite.md", markdown(read_document(json_file, "suite", SUITE_FORMAT_VERSION)))
    return [md, json_file, figure]
