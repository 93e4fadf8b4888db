"""The command line has one vocabulary: an option name means the same thing, with the same type, everywhere."""

from __future__ import annotations

import sys
from collections import defaultdict

import pytest
from typer.main import get_command
from typer.testing import CliRunner

from mplog.cli import app, main, options
from mplog.defaults import EXTRACT_LOCALIZATIONS
from mplog.localization import LOCALIZATIONS

RETIRED = {
    "--log": "--mcap",
    "--map-resolution": "--resolution",
    "--baseline-localization": "--localization",
    "--library/--no-library": "--no-library",
}
SHARED = (
    "--mcap",
    "--goal-yaw",
    "--time-limit",
    "--resolution",
    "--consistency-xy",
    "--consistency-yaw",
    "--fault",
    "--faults",
    "--seed",
    "--fail-on-miss",
    "--seed",
    "--stop-tolerance",
    "--xy-tolerance",
    "--scheduler",
)
"""Options defined once in ``mplog.cli.options``: the same help, word for word, in every command."""
DIFFERENT = {
    ("--seed", "mplog bench consistency"): "seeds the start/goal pairs only, 1 by default",
    ("--headings", "mplog bench friction"): "a list of headings in degrees, not a count of lattice headings",
    ("--stop-tolerance", "mplog bench mppi"): "the benchmark keeps Nav2's goal checker default, 0.25 m",
    ("--n", "mplog bench cluster"): "repeatable sizes of the clustering benchmark, not a count of scenarios",
}
"""What still shares a name without sharing its meaning, and why (each to be renamed)."""


def _commands(command, path=("mplog",)):
    subcommands = getattr(command, "commands", None)
    if subcommands is None:
        yield " ".join(path), command
        return
    for name, sub in subcommands.items():
        yield from _commands(sub, (*path, name))


def _options() -> dict[str, list[tuple[str, object]]]:
    by_name: dict[str, list[tuple[str, object]]] = defaultdict(list)
    for where, command in _commands(get_command(app)):
        for param in command.params:
            if param.param_type_name != "option":
                continue
            name = "/".join([max(param.opts, key=len), *param.secondary_opts])
            if (name, where) in DIFFERENT:
                continue
            by_name[name].append((where, param))
    return by_name


OPTIONS = _options()


def test_no_command_uses_a_retired_name() -> None:
    used = {name: [where for where, _ in OPTIONS[name]] for name in RETIRED if name in OPTIONS}
    assert not used, f"retired option names still in use: {used} (use {[RETIRED[n] for n in used]})"


@pytest.mark.parametrize("name", sorted(OPTIONS))
def test_an_option_has_one_type_and_arity_everywhere(name: str) -> None:
    kinds = {(p.bare_type(), p.nargs, p.is_flag, p.multiple) for _, p in OPTIONS[name]}  # type: ignore[attr-defined]
    assert len(kinds) == 1, f"{name}: {kinds} across {[w for w, _ in OPTIONS[name]]}"


@pytest.mark.parametrize("name", SHARED)
def test_a_shared_option_reads_the_same_everywhere(name: str) -> None:
    assert len(OPTIONS[name]) >= 2, f"{name} is shared by fewer than two commands"
    helps = {(p.help, p.default) for _, p in OPTIONS[name]}  # type: ignore[attr-defined]
    assert len(helps) == 1, f"{name} differs across {[w for w, _ in OPTIONS[name]]}: {helps}"


def test_a_plan_s_goal_tolerance_has_one_name() -> None:
    """The search's goal tolerance is --plan-tolerance in plan and navigate; --xy-tolerance judges a run's end."""
    assert {w for w, _ in OPTIONS["--plan-tolerance"]} >= {"mplog plan", "mplog navigate"}
    assert "mplog plan" not in {w for w, _ in OPTIONS["--xy-tolerance"]}


def test_goals_are_x_y_everywhere() -> None:
    assert {p.nargs for _, p in OPTIONS["--goal"]} == {2}  # type: ignore[attr-defined]


LOG_COMMANDS = {"mplog extract", "mplog report", "mplog fleet extract"}
"""Commands that take a trajectory from a log: their --localization adds fused and auto to a navigator's sources."""


def test_the_localization_vocabulary_is_the_library_s() -> None:
    for where, param in OPTIONS["--localization"]:
        values = EXTRACT_LOCALIZATIONS if where in LOG_COMMANDS else LOCALIZATIONS
        assert param.metavar == "|".join(values), where  # type: ignore[attr-defined]
    assert set(EXTRACT_LOCALIZATIONS) & set(LOCALIZATIONS) == {"kiss-icp", "wheel-odometry"}


@pytest.mark.parametrize("logs", [True, False])
def test_localization_reads_the_same_in_every_command_of_its_kind(logs: bool) -> None:
    kind = [p for where, p in OPTIONS["--localization"] if (where in LOG_COMMANDS) == logs]
    assert len(kind) >= 2 if not logs else len(kind) == len(LOG_COMMANDS)
    shared = options.LOG_LOCALIZATION if logs else options.LOCALIZATION
    assert {(p.help, p.default) for p in kind} == {(shared.help, shared.default)}  # type: ignore[attr-defined]


def test_flags_show_no_value_and_refuse_one(monkeypatch, capsys) -> None:
    help_text = CliRunner().invoke(app, ["info", "--help"], env={"COLUMNS": "120"}).stdout
    json_line = next(line for line in help_text.splitlines() if "--json" in line)
    assert "<bool>" not in json_line
    monkeypatch.setattr(sys, "argv", ["mplog", "info", "x.bag", "--json", "true"])
    with pytest.raises(SystemExit) as exit_info:
        main()
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and err.startswith("mplog: error: ") and err.count("\n") == 1


@pytest.mark.parametrize(
    "args",
    [["no-such-command"], ["plan", "--goal", "1"], ["navigate", "--goal", "1", "1", "--no-such-option"]],
)
def test_usage_errors_are_one_line_with_exit_code_2(args, monkeypatch, capsys) -> None:
    monkeypatch.setattr(sys, "argv", ["mplog", *args])
    with pytest.raises(SystemExit) as exit_info:
        main()
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and err.startswith("mplog: error: ") and err.count("\n") == 1, err


def test_navigate_refuses_a_goal_heading_as_plan_would_take_it(monkeypatch, capsys) -> None:
    for heading in (["1.57"], ["--goal-yaw", "1.57"]):
        monkeypatch.setattr(sys, "argv", ["mplog", "navigate", "--planner", "dwa", "--goal", "1", "1", *heading])
        with pytest.raises(SystemExit) as exit_info:
            main()
        err = capsys.readouterr().err
        assert exit_info.value.code == 2 and "not a goal heading" in err and err.count("\n") == 1


def test_help_shows_toml_tables_as_written() -> None:
    """Square brackets in help are rich markup unless escaped: the faults file's [[schedule]] must show."""
    help_text = CliRunner().invoke(app, ["synth", "--help"], env={"COLUMNS": "250"}).stdout
    assert "[[schedule]]" in help_text
