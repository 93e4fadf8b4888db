"""Running the ``mplog`` command line in-process, as the tests do."""

from __future__ import annotations

import sys


def invoke(*args: object) -> int:
    """Run the ``mplog`` entry point with ``args``; its exit code."""
    from mplog.cli import main

    saved, sys.argv = sys.argv, ["mplog", *(str(a) for a in args)]
    try:
        main()
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 1
    finally:
        sys.argv = saved
    return 0
