"""``mplog bench adapt``'s workload: where adaptation helps, measured on tight layouts under severe faults.

Every scenario is a seeded draw of a doorway layout (a room split by a wall with one doorway 0.9 to 1.1 m
wide at a random place, the start on one side, the goal on the other, routes of about 3.5 to 7 m) and of a
fault from a family. Each arm drives the same scenario (same world, start, goal, fault, time limit, stop
rule and ground-truth localization) with its own copy of the library:

- ``adapt``: the default navigator (replan from the observed pose after every primitive, voting on);
- ``no-adapt``: the same loop without voting (``NavigatorSettings(adapt=False)``);
- ``paper``: the paper's execution (``NavigatorSettings(execution="paper")``);
- ``predict``: ``adapt`` with predicted clusters from an online drive model (``NavigatorSettings(predict=True)``);
- ``kept``: ``adapt`` with one library carried through the family's scenarios in order (one robot whose
  library is saved after every run, as ``mplog navigate --save-library`` does).

Success is the task's (true pose within its tolerance) and no collision. Counts come with Wilson 95%
intervals, and each arm is compared with ``no-adapt`` on the same scenarios: wins, losses and the exact
McNemar p-value (a two-sided binomial test on the discordant pairs).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from mplog.adapt.navigate import NavigatorSettings, run_adaptive
from mplog.bench.record import Measured
from mplog.errors import ConfigError, PlanningError
from mplog.primitives.library import Library
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.sim.run_result import NavigationTask
from mplog.world import World

ARMS: dict[str, NavigatorSettings] = {
    "adapt": NavigatorSettings(),
    "no-adapt": NavigatorSettings(adapt=False),
    "paper": NavigatorSettings(execution="paper"),
    "kept": NavigatorSettings(),
    "predict": NavigatorSettings(predict=True),
}
KEPT = "kept"
REFERENCE = "no-adapt"
FAMILIES = ("one side 2-3", "compound")
"""``one side 2-3``: one side's wheels capped at 2 to 3 rad/s. ``compound``: one side capped at 3 to 4 rad/s,
a soft tyre (rolling radius 0.85 to 0.9) on a wheel of the other side and a 10 to 20 kg payload."""
TIME_LIMIT = 45.0
"""Simulated seconds per run: a 7 m route at the 0.2 m/s a side capped at 2 rad/s still drives, with turns."""


@dataclass(frozen=True)
class Scenario:
    index: int
    family: str
    world: World
    start: tuple[float, float, float]
    goal: tuple[float, float]
    faults: Faults
    doorway: tuple[float, float]
    """Centre y and width (m) of the doorway."""


@dataclass(frozen=True)
class Outcome:
    scenario: int
    family: str
    arm: str
    success: bool
    reached: bool
    """Within the tolerance at the end, collisions aside."""
    collided: bool
    distance: float
    run_time: float
    end_reason: str
    failures: int
    """Places the penalty grid recorded."""
    greedy_steps: int


def doorway_world(door_y: float, door_width: float) -> World:
    """An 8 m x 6 m room split at x = 0 by a 0.15 m wall with one doorway."""
    lo, hi = door_y - door_width / 2, door_y + door_width / 2
    walls = [((-3.0 + lo) / 2, lo + 3.0), ((hi + 3.0) / 2, 3.0 - hi)]  # (centre y, length) below and above
    doc = {
        "name": f"doorway-{door_width:.2f}",
        "description": f"8 m x 6 m room, a {door_width:.2f} m doorway at y = {door_y:.2f}",
        "room": {"center": [0.0, 0.0], "size": [8.0, 6.0], "wall_height": 1.0, "wall_thickness": 0.15},
        "box": [{"center": [0.0, cy], "size": [0.15, length, 1.0]} for cy, length in walls if length > 0],
    }
    return World.from_dict(doc)


def draw_fault(family: str, rng: np.random.Generator) -> Faults:
    side = ("left", "right")[int(rng.integers(2))]
    other = "right" if side == "left" else "left"
    if family == "one side 2-3":
        return Faults.from_dict({f"{side}_speed_cap": float(rng.uniform(2.0, 3.0))})
    if family == "compound":
        wheel = f"wheel_radius_scale_{('f', 'r')[int(rng.integers(2))]}{other[0]}"
        return Faults.from_dict(
            {
                f"{side}_speed_cap": float(rng.uniform(3.0, 4.0)),
                wheel: float(rng.uniform(0.85, 0.9)),
                "payload_kg": float(rng.uniform(10.0, 20.0)),
            }
        )
    raise ConfigError(f"unknown fault family {family!r}: choose from {', '.join(FAMILIES)}")


def draw_scenarios(n: int, seed: int, families: Sequence[str] = FAMILIES, robot: Robot | None = None) -> list[Scenario]:
    """``n`` scenarios per family, the same for a seed on any machine: a draw is kept when the robot's disk can
    go from the start to the goal on the world's grid (``Costmap`` regions; no planner is asked)."""
    from mplog.planning.costmap import Costmap

    if n < 1:
        raise ConfigError(f"--n must be at least 1, got {n}")
    radius = (robot or Robot.load("jackal")).footprint_radius
    rng = np.random.default_rng(seed)
    scenarios: list[Scenario] = []
    for family in families:
        kept = 0
        while kept < n:
            door_y, width = float(rng.uniform(-1.5, 1.5)), float(rng.uniform(0.9, 1.1))
            start = (float(rng.uniform(-3.2, -1.2)), float(rng.uniform(-2.2, 2.2)), float(rng.uniform(-np.pi, np.pi)))
            goal = (float(rng.uniform(1.2, 3.2)), float(rng.uniform(-2.2, 2.2)))
            faults = draw_fault(family, rng)
            world = doorway_world(door_y, width)
            regions = Costmap.from_world(world, radius).region_at(np.array([start[:2], goal]))
            if regions[0] == 0 or regions[0] != regions[1]:
                continue
            scenarios.append(Scenario(len(scenarios), family, world, start, goal, faults, (door_y, width)))
            kept += 1
    return scenarios


def run_arm(scenario: Scenario, arm: str, library: Library) -> Outcome:
    """One arm on one scenario; ``library`` is adapted in place."""
    task = NavigationTask(
        scenario.world, library.robot, scenario.goal, scenario.start, scenario.faults, TIME_LIMIT, seed=scenario.index
    )
    try:
        run = run_adaptive(task, library, ARMS[arm])
    except PlanningError as exc:  # the first plan failed: nothing was driven
        return Outcome(scenario.index, scenario.family, arm, False, False, False, math.nan, 0.0, str(exc), 0, 0)
    plans = run.details["plans"]
    return Outcome(
        scenario.index,
        scenario.family,
        arm,
        run.success and not run.collided,
        run.success,
        run.collided,
        run.distance_to_goal,
        run.run_time,
        run.end_reason,
        len(run.details["failures"]),
        sum(p["greedy"] for p in plans),
    )


def _run_items(args: tuple[list[Scenario], str, dict[str, Any]]) -> list[Outcome]:
    """An arm over scenarios in order; the kept arm carries its library from one to the next."""
    scenarios, arm, library_doc = args
    kept = Library.from_dict(library_doc)
    return [run_arm(s, arm, kept if arm == KEPT else Library.from_dict(library_doc)) for s in scenarios]


def compare_arms(
    library: Library,
    scenarios: Sequence[Scenario],
    arms: Sequence[str] = tuple(ARMS),
    jobs: int = 1,
    on_done: Callable[[list[Outcome]], None] | None = None,
) -> list[Outcome]:
    """Every arm on every scenario. A job is one run, or for the kept arm one family's scenarios in order (the
    draw's); ``on_done`` gets the outcomes so far after every job. The result is in scenario and arm order."""
    unknown = [a for a in arms if a not in ARMS]
    if unknown:
        raise ConfigError(f"unknown arm {unknown[0]!r}: choose from {', '.join(ARMS)}")
    doc = library.to_dict()
    families = list(dict.fromkeys(s.family for s in scenarios))
    work = [([s for s in scenarios if s.family == f], KEPT, doc) for f in families if KEPT in arms]
    work += [([s], arm, doc) for s in scenarios for arm in arms if arm != KEPT]
    outcomes: list[Outcome] = []
    if jobs <= 1:
        for item in work:
            outcomes += _run_items(item)
            if on_done is not None:
                on_done(outcomes)
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            for future in as_completed([pool.submit(_run_items, item) for item in work]):
                outcomes += future.result()
                if on_done is not None:
                    on_done(outcomes)
    order = {arm: i for i, arm in enumerate(arms)}
    return sorted(outcomes, key=lambda o: (o.scenario, order[o.arm]))


@dataclass(frozen=True)
class ArmSummary:
    family: str
    arm: str
    successes: int
    runs: int
    interval: tuple[float, float]
    """Wilson 95% interval of the success rate."""
    wins: int
    """Scenarios this arm succeeded on and the reference arm failed."""
    losses: int
    p_value: float
    """Exact McNemar test against the reference arm (1.0 for the reference itself)."""
    collisions: int


def summarize(outcomes: Sequence[Outcome], reference: str = REFERENCE) -> list[ArmSummary]:
    """Per family and arm: successes, Wilson interval, paired wins and losses against ``reference``."""
    from scipy.stats import binomtest

    rows = []
    by = {(o.family, o.arm, o.scenario): o for o in outcomes}
    for family in dict.fromkeys(o.family for o in outcomes):
        for arm in dict.fromkeys(o.arm for o in outcomes):
            mine = [o for o in outcomes if o.family == family and o.arm == arm]
            if not mine:  # a partial result: this arm has no finished run in this family yet
                continue
            k, n = sum(o.success for o in mine), len(mine)
            ci = binomtest(k, n).proportion_ci(method="wilson")
            pairs = [
                (o.success, by[(family, reference, o.scenario)].success)
                for o in mine
                if (family, reference, o.scenario) in by
            ]
            wins = sum(a and not b for a, b in pairs)
            losses = sum(b and not a for a, b in pairs)
            p = binomtest(wins, wins + losses).pvalue if wins + losses else 1.0
            interval = (ci.low, ci.high)
            rows.append(ArmSummary(family, arm, k, n, interval, wins, losses, float(p), sum(o.collided for o in mine)))
    return rows


def adapt_bench(
    library: Library,
    library_name: str,
    n: int,
    seed: int,
    arms: Sequence[str],
    families: Sequence[str],
    jobs: int = 1,
    save: Callable[[dict[str, Any]], object] | None = None,
) -> Measured:
    """``mplog bench adapt``: every arm on the same seeded doorway scenarios (``compare_arms``); ``save`` gets the
    document so far after every finished job, so a long run keeps what it has; a line per family and arm."""
    from mplog.progress import task

    scenarios = draw_scenarios(n, seed, families)
    shown = [0]

    def done(outcomes: list[Outcome]) -> None:
        advance(len(outcomes) - shown[0])
        shown[0] = len(outcomes)
        if save is not None:
            body = {"n": n, "seed": seed, "arms": list(arms), "runs": [asdict(o) for o in outcomes]}
            save({**body, "summary": [asdict(r) for r in summarize(outcomes)]})

    with task("bench adapt (runs)", total=len(scenarios) * len(arms)) as advance:
        outcomes = compare_arms(library, scenarios, arms, jobs, on_done=done)
    lines = [
        f"library: {library_name}; {n} doorway scenarios per family, seed {seed}; ground truth",
        "family         arm        success  Wilson 95%     vs no-adapt: wins losses  McNemar p  collisions",
    ]
    lines += [
        f"{r.family:13s}  {r.arm:9s}  {r.successes:3d}/{r.runs:<3d}  {r.interval[0]:.2f}-{r.interval[1]:.2f}"
        f"      {r.wins:4d} {r.losses:6d}  {r.p_value:9.3f}  {r.collisions:10d}"
        for r in summarize(outcomes)
    ]
    return Measured("adapt", 1, lines, None)


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench adapt``: per family, each arm's successes and its McNemar p against
    no adaptation."""
    families: dict[str, list[str]] = {}
    for r in sorted(doc["summary"], key=lambda r: doc["arms"].index(r["arm"])):
        p = "" if r["arm"] == REFERENCE else f" (p {r['p_value']:.2f})"
        families.setdefault(r["family"], []).append(f"{r['arm']} {r['successes']}/{r['runs']}{p}")
    return "; ".join(f"{family}: {', '.join(arms)}" for family, arms in families.items())
