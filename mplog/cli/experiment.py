"""``mplog experiment table1|suite|hard|report|page``: the paper's Table I, randomized scenarios beyond it, the
fair, hard benchmark of every arm, any of their reports rendered again from its stored folder, and the manual's
results page from the committed ones."""

from __future__ import annotations

import os
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import typer

from mplog.cli import options
from mplog.cli.app import app
from mplog.cli.option_groups import grouped
from mplog.defaults import DEFAULT_ARMS, HARD_FAMILIES, HARD_WORLDS, METHOD_ARMS

experiment_app = typer.Typer(
    help="Reproduce the paper's Table I, run randomized scenarios and the hard benchmark: every method under the same "
    "rules, in DART.",
    no_args_is_help=True,
)
app.add_typer(experiment_app, name="experiment")


def _default_cache() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "mplog" / "experiments"


CACHE = typer.Option(
    None,
    "--cache",
    help="Folder for the healthy log, its extraction and library (reused by later runs); default "
    "$XDG_CACHE_HOME/mplog/experiments or ~/.cache/mplog/experiments.",
)
DURATION = typer.Option(200.0, "--duration", help="Simulated seconds of the healthy teleop log (the paper's 200 s).")
CLUSTERS = typer.Option(40, "--clusters", help="Clusters the library aims at (the paper's 40).")
AZIMUTH_STEP = typer.Option(1.0, "--azimuth-step", help="Degrees between the healthy log's VLP-16 firings.")
TABLE1_OUTPUT = typer.Option(Path("reports/table1"), "--output", "-o", help="Folder for table1.md, .json, figures.")
CONDITION = typer.Option(
    None, "--condition", help="Only these conditions (repeatable): normal, right, left, overload; default all."
)
ONE_GOAL = typer.Option(None, "--goal", metavar="X Y", help="Only this goal X Y in metres; default both, 3 2 and 3 -2.")
JOBS = options.JOBS
METHOD_ARMS_OPTION = options.arms_option(METHOD_ARMS)


def _command(ctx: typer.Context) -> str:
    """The command line that was given, as a user would type it again (the options set on it, in order)."""
    words = ["mplog", "experiment", str(ctx.info_name)]
    for param in ctx.command.params:
        source = ctx.get_parameter_source(param.name) if param.name else None
        if source is None or source.name != "COMMANDLINE":
            continue
        value = ctx.params[param.name]
        flag = max(param.opts, key=len)
        for item in value if getattr(param, "multiple", False) else [value]:
            words += [flag, *(f"{v:g}" if isinstance(v, float) else str(v) for v in _values(item))]
    return shlex.join(words)


def _values(item: object) -> list[object]:
    return list(item) if isinstance(item, tuple) else [item]


def _localization(localization: str | None) -> str:
    """The experiments' name of a ``--localization``: ``kiss-icp`` is what their reports call ``onboard`` (the
    name they kept from the paper's on-board runs, still accepted)."""
    if localization == "onboard":
        return localization
    name = options.localization_for(localization, "ground-truth")
    return "onboard" if name == "kiss-icp" else name


@dataclass(frozen=True)
class LibraryOptions:
    """How the healthy log behind every experiment's library is made."""

    duration: float = DURATION
    clusters: int = CLUSTERS
    azimuth_step: float = AZIMUTH_STEP


@dataclass(frozen=True)
class RulesOptions:
    """The rules every arm runs by."""

    localization: str = options.LOCALIZATION
    stop_tolerance: float = options.STOP_TOLERANCE
    xy_tolerance: float = options.XY_TOLERANCE


@dataclass(frozen=True)
class RunnerOptions:
    """Where the runs go, and where the healthy library is kept."""

    jobs: int = JOBS
    scheduler: str | None = options.SCHEDULER
    cache: Path | None = CACHE


def _shared(seed: int, library: LibraryOptions, rules: RulesOptions, runner: RunnerOptions) -> dict[str, Any]:
    """The settings every experiment takes the same way: its healthy library, its rules and where it runs."""
    from mplog.experiments.healthy_log import HealthyLogSpec

    spec = HealthyLogSpec(
        duration=library.duration, seed=seed, azimuth_step=library.azimuth_step, clusters=library.clusters
    )
    return {
        "spec": spec,
        "localization": _localization(rules.localization),
        "stop_tolerance": rules.stop_tolerance,
        "xy_tolerance": rules.xy_tolerance,
        "jobs": runner.jobs,
        "scheduler": runner.scheduler,
    }


@experiment_app.command("table1")
@grouped
def table1_command(
    ctx: typer.Context,
    output: Path = TABLE1_OUTPUT,
    arms: str = METHOD_ARMS_OPTION,
    seed: int = options.SEED,
    condition: list[str] = CONDITION,
    goal: tuple[float, float] | None = ONE_GOAL,
    time_limit: float = options.TIME_LIMIT,
    library: LibraryOptions = LibraryOptions(),
    rules: RulesOptions = RulesOptions(),
    runner: RunnerOptions = RunnerOptions(),
) -> None:
    """The paper's Table I: every arm to (3, 2) and (3, -2) under normal, right/left constrained and overload."""
    from mplog.experiments.table1 import Table1Settings, run_table1
    from mplog.experiments.table1_paper import CONDITIONS, GOALS

    settings = Table1Settings(
        arms=_arms(arms),
        conditions=tuple(condition) if condition else tuple(CONDITIONS),
        goals=(goal,) if goal is not None else GOALS,
        time_limit=time_limit,
        **_shared(seed, library, rules, runner),
    )
    result = run_table1(settings, output, runner.cache or _default_cache(), _command(ctx))
    typer.echo(result.describe())


SUITE_OUTPUT = typer.Option(Path("reports/suite"), "--output", "-o", help="Folder for suite.md, suite.json, suite.png.")
N = typer.Option(50, "--n", help="Scenarios to draw and run (each with every arm).")


@experiment_app.command("suite")
@grouped
def suite_command(
    ctx: typer.Context,
    n: int = N,
    seed: int = options.SEED,
    arms: str = METHOD_ARMS_OPTION,
    output: Path = SUITE_OUTPUT,
    library: LibraryOptions = LibraryOptions(),
    rules: RulesOptions = RulesOptions(),
    runner: RunnerOptions = RunnerOptions(),
) -> None:
    """Random reachable goals in lab and open under random faults of five families; every arm each time."""
    from mplog.experiments.suite import SuiteSettings, run_suite

    settings = SuiteSettings(n=n, seed=seed, arms=_arms(arms), **_shared(seed, library, rules, runner))
    result = run_suite(settings, output, runner.cache or _default_cache(), _command(ctx))
    typer.echo(result.describe())


HARD_OUTPUT = typer.Option(
    Path("reports/hard"), "--output", "-o", help="Folder for hard.md, hard.json, runs/, figures/."
)
HARD_N = typer.Option(40, "--n", help="Scenarios to draw (worlds and fault families take turns); every arm runs each.")
HARD_ARMS = options.arms_option(DEFAULT_ARMS)
WORLDS = typer.Option(",".join(HARD_WORLDS), "--worlds", help="Comma-separated worlds the scenarios take turns in.")
FAMILIES = typer.Option(
    ",".join(HARD_FAMILIES),
    "--families",
    help=f"Comma-separated fault families: {', '.join(HARD_FAMILIES)} (mid-run: one side capped from a moment in the "
    "run).",
)


def _arms(text: str) -> tuple[str, ...]:
    from mplog.experiments.arms import parse_arms

    return parse_arms(text)


def _names(text: str) -> tuple[str, ...]:
    return tuple(n.strip() for n in text.split(",") if n.strip())


@experiment_app.command("hard")
@grouped
def hard_command(
    ctx: typer.Context,
    n: int = HARD_N,
    seed: int = options.SEED,
    arms: str = HARD_ARMS,
    worlds: str = WORLDS,
    families: str = FAMILIES,
    output: Path = HARD_OUTPUT,
    rules: RulesOptions = RulesOptions(),
    library: LibraryOptions = LibraryOptions(),
    runner: RunnerOptions = RunnerOptions(),
) -> None:
    """Every arm on the same hard scenarios (tight worlds, severe faults) under one set of rules, with statistics;
    finished runs are kept, so an interrupted run resumes."""
    from mplog.experiments.hard import HardSettings, run_hard

    settings = HardSettings(
        n=n,
        seed=seed,
        arms=_arms(arms),
        worlds=_names(worlds),
        families=_names(families),
        **_shared(seed, library, rules, runner),
    )
    result = run_hard(settings, output, runner.cache or _default_cache(), _command(ctx))
    typer.echo(result.describe())


REPORT_FOLDER = typer.Argument(
    ..., help="An experiment's --output folder: the one that holds its table1.json, suite.json or hard.json."
)
REPORT_OUTPUT = typer.Option(
    None, "--output", "-o", help="Folder to write the report into (default: FOLDER itself, replacing its report)."
)


@experiment_app.command("report")
def report_command(folder: Path = REPORT_FOLDER, output: Path | None = REPORT_OUTPUT) -> None:
    """Render an experiment's report again from its stored record, without running anything: the same bytes a run
    of this mplog writes (Table I's figures need the runs' trajectories and stay as they are)."""
    from mplog.experiments.rerender import rerender

    typer.echo(rerender(folder, output).describe())


PAGE_REPORTS = typer.Option(
    Path("reports"),
    "--reports",
    help="Folder of the experiments' outputs (table1/, table1/onboard/, suite/, hard/...).",
)
PAGE_OUTPUT = typer.Option(Path("docs/results.md"), "--output", "-o", help="The Markdown page to write.")


@experiment_app.command("page")
def page_command(reports: Path = PAGE_REPORTS, output: Path = PAGE_OUTPUT) -> None:
    """Write the manual's results page from the committed experiment records (their reports' own tables)."""
    from mplog.experiments.results_page import write_page

    typer.echo(write_page(reports, output))
