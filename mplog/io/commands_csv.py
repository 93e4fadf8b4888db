"""Command scripts: CSV files of ``t,v,w`` rows (seconds, m/s, rad/s), for driving the simulator exactly.

The header line ``t,v,w`` is required; blank lines and lines starting with ``#`` are skipped. Times
must be finite, not negative and strictly increasing; each command holds until the next one (the
last holds to the end of the run). Anything else is a one-line error naming the file and line.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mplog.errors import InputError
from mplog.io.atomic import write_text
from mplog.timeseries import Commands

HEADER = ("t", "v", "w")


def read_commands_csv(path: str | Path) -> Commands:
    """The commands of a ``t,v,w`` CSV file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"command file {path} does not exist")
    try:
        lines = path.read_text().splitlines()
    except UnicodeDecodeError:
        raise InputError(f"command file {path} is not a text file; expected CSV rows 't,v,w'") from None
    rows: list[tuple[float, float, float]] = []
    header_seen = False
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        cells = [c.strip() for c in text.split(",")]
        if not header_seen:
            if tuple(c.lower() for c in cells) != HEADER:
                raise InputError(f"{path}:{number}: expected the header 't,v,w', got '{text}'")
            header_seen = True
            continue
        rows.append(_row(path, number, cells, rows[-1][0] if rows else None))
    if not rows:
        raise InputError(f"{path}: no commands after the header 't,v,w'")
    t, v, w = (np.array(col) for col in zip(*rows, strict=True))
    return Commands(t, v, w)


def _row(path: Path, number: int, cells: list[str], previous_t: float | None) -> tuple[float, float, float]:
    if len(cells) != 3:
        raise InputError(f"{path}:{number}: expected three values t,v,w, got {len(cells)}")
    try:
        t, v, w = (float(c) for c in cells)
    except ValueError:
        raise InputError(f"{path}:{number}: '{','.join(cells)}' is not three numbers t,v,w") from None
    if not all(math.isfinite(x) for x in (t, v, w)):
        raise InputError(f"{path}:{number}: values must be finite, got '{','.join(cells)}'")
    if t < 0:
        raise InputError(f"{path}:{number}: time {t:g} s is negative; scripts start at 0")
    if previous_t is not None and t <= previous_t:
        raise InputError(f"{path}:{number}: time {t:g} s does not increase (previous row {previous_t:g} s)")
    return t, v, w


def write_commands_csv(path: str | Path, commands: Commands) -> Path:
    """Write commands as a ``t,v,w`` CSV file (atomically), readable by ``read_commands_csv``."""
    body = "".join(f"{t:.6f},{v:.6f},{w:.6f}\n" for t, v, w in zip(commands.t, commands.v, commands.w, strict=True))
    return write_text(path, ",".join(HEADER) + "\n" + body)
