"""Options grouped into one settings object, so a command with many options takes few parameters.

A group is a frozen dataclass whose fields' defaults are typer Options. ``grouped`` shows every parameter of a
command that is annotated with a group as the group's options, at the parameter's place and in the fields' order,
and hands the command one instance of the group: the command line and its ``--help`` are exactly those of the
options written out one by one.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from collections.abc import Callable
from typing import Any, TypeVar, get_type_hints

Command = TypeVar("Command", bound=Callable[..., Any])


def _is_group(kind: Any) -> bool:
    return isinstance(kind, type) and dataclasses.is_dataclass(kind)


def grouped(command: Command) -> Command:
    """``command`` with each option group among its parameters spread into the group's options (see the module)."""
    hints = get_type_hints(command, include_extras=True)
    groups: dict[str, tuple[type, list[str]]] = {}
    parameters: list[inspect.Parameter] = []
    for parameter in inspect.signature(command).parameters.values():
        kind = hints.get(parameter.name, parameter.annotation)
        if not _is_group(kind):
            parameters.append(parameter.replace(annotation=kind))
            continue
        fields = get_type_hints(kind, include_extras=True)
        names = [f.name for f in dataclasses.fields(kind)]
        groups[parameter.name] = (kind, names)
        parameters += [
            inspect.Parameter(
                f.name, inspect.Parameter.POSITIONAL_OR_KEYWORD, default=f.default, annotation=fields[f.name]
            )
            for f in dataclasses.fields(kind)
        ]
    seen = [p.name for p in parameters]
    if len(seen) != len(set(seen)):
        raise TypeError(f"{command.__name__}: an option group repeats a parameter name: {sorted(seen)}")

    @functools.wraps(command)
    def run(**given: Any) -> Any:
        for name, (kind, names) in groups.items():
            given[name] = kind(**{n: given.pop(n) for n in names})
        return command(**given)

    run.__signature__ = inspect.Signature(parameters)  # type: ignore[attr-defined]
    run.__annotations__ = {p.name: p.annotation for p in parameters}
    return run  # type: ignore[return-value]
