"""The typer application every command module registers with."""

import typer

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
