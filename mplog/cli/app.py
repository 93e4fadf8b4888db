"""The typer application every command module registers with."""

import typer
from typer._click import Context
from typer.core import TyperOption

app = typer.Typer(
    name="mplog",
    help=(
        "Learn how a mobile robot really moves from its logs, plan with those motions, and verify the plans "
        "in simulation under the faults the robot suffers."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _flag_type(self: TyperOption, ctx: Context) -> str | None:
    """A flag takes no value, so its help shows no ``<bool>`` (typer shows one, and ``--json true`` then fails)."""
    return None if self.is_flag else _value_type(self, ctx)


_value_type = TyperOption.display_type_rich
TyperOption.display_type_rich = _flag_type  # type: ignore[method-assign]
