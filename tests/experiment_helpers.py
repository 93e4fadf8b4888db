"""Rendering an experiment's stored folder again, as the experiment tests check it."""

from __future__ import annotations

from pathlib import Path


def rendered_again(folder: Path, into: Path, mplog) -> dict[str, bytes]:
    """``mplog experiment report FOLDER -o INTO`` (``mplog`` the conftest fixture): every file it wrote, by its
    path under INTO."""
    code, out, err = mplog("experiment", "report", folder, "--output", into)
    assert code == 0, err
    assert out.count("\n") == 1 and f"rendered from {folder}" in out
    return {str(p.relative_to(into)): p.read_bytes() for p in sorted(into.rglob("*")) if p.is_file()}
