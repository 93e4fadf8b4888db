"""The ``mplog`` command line: thin wrappers that parse, call one function, and print.

Command modules import their heavy dependencies (DART, KISS-ICP, scikit-learn, matplotlib) inside
the command, so ``mplog --help`` stays fast.
"""

from __future__ import annotations

import sys

import typer

# typer 0.29 vendors click; its exceptions are not re-exported elsewhere.
from typer._click.exceptions import ClickException, NoArgsIsHelpError, UsageError
from typer.exceptions import Abort

from mplog import __version__
from mplog.cli import (
    bench,  # noqa: F401  (registers its commands)
    calibrate,  # noqa: F401
    cluster,  # noqa: F401
    demo,  # noqa: F401
    evaluate,  # noqa: F401
    experiment,  # noqa: F401
    extract,  # noqa: F401
    fleet,  # noqa: F401
    info,  # noqa: F401
    library,  # noqa: F401
    navigate,  # noqa: F401
    plan,  # noqa: F401
    report,  # noqa: F401
    synth,  # noqa: F401
    verify,  # noqa: F401
)
from mplog.cli.app import app
from mplog.errors import MplogError


def _say(message: str, prefix: str = "") -> None:
    """One line on stderr (rich, imported here so that ``mplog --help`` does not load it); ``prefix`` in bold red."""
    from rich.console import Console
    from rich.text import Text

    Console(stderr=True, highlight=False, soft_wrap=True).print(Text(prefix, style="bold red") + Text(message))


def _version(value: bool) -> None:
    if value:
        typer.echo(f"mplog {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version."),
) -> None:
    """mplog: motion primitives from robot logs, planning, verification and degradation reports."""


def main() -> None:
    """Entry point: user errors become one line on stderr and exit code 2; bugs keep their traceback.
    Ctrl-C and SIGTERM end the run with every partial output removed (exit 130 and 143).

    A file-system error that reaches here (a file the command could not read or write: no permission, a
    folder in the way, a full disk) is the user's to fix too, so it gets the same one line."""
    from mplog.io.atomic import Terminated, interrupts_as_exceptions

    interrupts_as_exceptions()
    try:
        code = app(standalone_mode=False)
    except NoArgsIsHelpError:
        sys.exit(2)  # the help is printed already
    except UsageError as exc:
        # The same one line as every other user error, rather than click's boxed usage text.
        where = f"{exc.ctx.command_path}: " if exc.ctx is not None and exc.ctx.parent is not None else ""
        _fail(f"{where}{exc.format_message()} (see --help)", 2)
    except ClickException as exc:
        _fail(exc.format_message(), exc.exit_code)
    except Abort:
        _say("mplog: aborted")
        sys.exit(1)
    except MplogError as exc:
        _fail(str(exc), exc.exit_code)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        _fail(f"{where}{exc.strerror or exc}", 2)
    except KeyboardInterrupt as exc:
        _say("mplog: terminated" if isinstance(exc, Terminated) else "mplog: interrupted")
        sys.exit(143 if isinstance(exc, Terminated) else 130)
    if isinstance(code, int) and code:
        sys.exit(code)


def _fail(message: str, code: int) -> None:
    _say(" ".join(message.split()), prefix="mplog: error: ")
    sys.exit(code)
