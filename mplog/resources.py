"""Where the built-in robots, worlds and command scripts live, in a checkout and in an installed wheel."""

from __future__ import annotations

from pathlib import Path

from mplog.errors import ConfigError


def data_dir() -> Path:
    """The folder holding ``robots/``, ``worlds/`` and ``commands/``.

    In a checkout ``mplog/data`` is a symlink to the top-level ``data/``; a wheel carries a copy.
    """
    return Path(__file__).resolve().parent / "data"


def builtin_names(kind: str) -> list[str]:
    """Names of the built-in descriptions of one kind (``robots`` or ``worlds``)."""
    return sorted(p.stem for p in (data_dir() / kind).glob("*.toml"))


def resolve_description(name_or_path: str | Path, kind: str) -> Path:
    """A built-in name (``jackal``, ``lab``) or a path to a TOML file, as an existing path."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ConfigError(f"{kind[:-1]} file {path} does not exist")
        return path
    builtin = data_dir() / kind / f"{name_or_path}.toml"
    if not builtin.is_file():
        known = ", ".join(builtin_names(kind))
        raise ConfigError(f"unknown {kind[:-1]} '{name_or_path}': use one of {known} or a path to a .toml file")
    return builtin
