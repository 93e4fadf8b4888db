"""User-facing errors.

Anything the user can fix (a missing file, a wrong topic, an unreachable goal) raises an
``MplogError``; the command line prints its message on one line and exits with code 2. Any other
exception is a bug and keeps its traceback.
"""


class MplogError(Exception):
    """An error the user can act on; the message says what was wrong and what to do."""

    exit_code = 2


class InputError(MplogError):
    """A file or argument given by the user cannot be used (missing, malformed, wrong type)."""


class BagError(InputError):
    """A bag cannot be read, or lacks what the command needs."""


class ConfigError(InputError):
    """A robot, world, fault or settings description is invalid."""


class PlanningError(MplogError):
    """No plan exists for the request (start or goal blocked, goal unreachable, limits hit)."""


class OutputError(MplogError):
    """An output cannot be written (no permission, a folder in the way, a full disk)."""
