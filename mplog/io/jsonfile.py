"""Versioned JSON documents: ``{"format": "mplog.<kind>", "version": N, ...}``.

Every JSON file mplog writes (primitives, library, plan, run results, summaries) carries its
format and version, so a reader can refuse a file of another kind or of a newer version with a
clear message instead of failing somewhere deep inside.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from mplog import __version__
from mplog.errors import InputError
from mplog.io.atomic import write_text


def _plain(value: Any) -> Any:
    """numpy scalars and arrays as plain Python; non-finite floats as null (JSON has no NaN)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return _plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


def dumps_document(kind: str, version: int, body: dict[str, Any]) -> str:
    doc = {"format": f"mplog.{kind}", "version": version, "mplog_version": __version__, **body}
    return json.dumps(_plain(doc), indent=1, sort_keys=False) + "\n"


def write_document(path: str | Path, kind: str, version: int, body: dict[str, Any]) -> Path:
    """Write ``body`` as a versioned ``mplog.<kind>`` document, atomically."""
    return write_text(path, dumps_document(kind, version, body))


def read_json(path: str | Path) -> Any:
    """The parsed content of a JSON file; a one-line error if it is missing or not JSON."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not valid JSON ({exc})") from None


def read_document(path: str | Path, kind: str, max_version: int) -> dict[str, Any]:
    """Read a versioned ``mplog.<kind>`` document; a one-line error if it is anything else."""
    doc = read_json(path)
    if not isinstance(doc, dict) or "format" not in doc:
        raise InputError(f"{path}: not an mplog file (no 'format' field); expected mplog.{kind}")
    if doc["format"] != f"mplog.{kind}":
        raise InputError(f"{path}: is a {doc['format']} file, expected mplog.{kind}")
    version = doc.get("version")
    if not isinstance(version, int) or version < 1:
        raise InputError(f"{path}: mplog.{kind} file has no valid version")
    if version > max_version:
        raise InputError(
            f"{path}: mplog.{kind} version {version} is newer than this mplog reads ({max_version}); upgrade mplog"
        )
    return doc


def dumps_line(value: Any) -> str:
    """``value`` (numpy arrays and scalars allowed, non-finite floats as null) as one line of JSON."""
    return json.dumps(_plain(value))
