"""``mplog cluster``: motion primitives into a library, or new primitives into an existing library."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from mplog.cli import options
from mplog.cli.app import app
from mplog.defaults import CLUSTER_DAMPING, CLUSTER_MAX_ITER, CLUSTER_METHODS, PRECLUSTERS, TWO_STAGE_ABOVE
from mplog.errors import InputError
from mplog.text import counted

if TYPE_CHECKING:
    from mplog.primitives.library import Library
    from mplog.primitives.primitive import MotionPrimitive


def _load_all(paths: list[Path]) -> tuple[list[MotionPrimitive], list[dict[str, Any]]]:
    from mplog.primitives.library import source_record
    from mplog.primitives.primitive import load_primitives

    primitives: list[MotionPrimitive] = []
    sources = []
    for path in paths:
        prims, metadata = load_primitives(path)
        primitives += prims
        sources.append(source_record(path, prims, metadata))
    return primitives, sources


def _distances(library: Library) -> str:
    d = library.member_distances()
    return f"member-to-exemplar feature distance max {d.max():.2f}, mean {d.mean():.2f}"


PRIMITIVES = typer.Argument(help="primitives.json files (format mplog.primitives), one per log.")
OUTPUT = typer.Option(
    None,
    "--output",
    "-o",
    help="Library to write (default: library.json beside the first primitives, unless one is there already).",
)
UPDATE = typer.Option(None, "--update", help="Add the primitives to this library instead of clustering anew.")
PREFERENCE = typer.Option(
    None, "--preference", help="Affinity propagation preference, <= 0; lower gives fewer clusters."
)
CLUSTERS = typer.Option(None, "--clusters", help="Aim at about this many clusters (searches the preference).")
METHOD = typer.Option(
    "auto", "--method", help=f"{', '.join(CLUSTER_METHODS)}; auto: exact up to {TWO_STAGE_ABOVE} MPs."
)
PRECLUSTERS_OPTION = typer.Option(PRECLUSTERS, "--preclusters", help="Pre-clustering groups (two-stage).")
DAMPING = typer.Option(CLUSTER_DAMPING, "--damping", help="Affinity propagation damping, 0.5 to 1.")
MAX_ITER = typer.Option(CLUSTER_MAX_ITER, "--max-iter", help="Affinity propagation iterations at most.")
SCALE = typer.Option(
    None,
    "--scale",
    help="Feature scale NAME=VALUE: v (m/s), w (rad/s), xy (m), yaw (rad), 0.1 each; pitch (rad), 0.05.",
)
FIT_DISTANCE = typer.Option(
    None, "--fit-distance", help="With --update: feature distance up to which a new MP joins a cluster."
)


@app.command("cluster")
def cluster(
    primitives: list[Path] = PRIMITIVES,
    output: Path | None = OUTPUT,
    update: Path | None = UPDATE,
    preference: float | None = PREFERENCE,
    clusters: int | None = CLUSTERS,
    method: str = METHOD,
    preclusters: int = PRECLUSTERS_OPTION,
    damping: float = DAMPING,
    max_iter: int = MAX_ITER,
    scale: list[str] | None = SCALE,
    fit_distance: float | None = FIT_DISTANCE,
    robot: str = options.ROBOT,
    seed: int = options.SEED,
) -> None:
    """Cluster motion primitives into a library with affinity propagation (exact or two-stage)."""
    from mplog.primitives.cluster import ClusterSettings, build_library
    from mplog.primitives.features import FeatureScales
    from mplog.robot import Robot

    output = _target(primitives[0], output, update)
    prims, sources = _load_all(primitives)
    if update is not None:
        typer.echo(_update(update, prims, sources, fit_distance, output))
        return
    settings = ClusterSettings(
        scales=FeatureScales().with_overrides(scale or []),
        preference=preference,
        clusters=clusters,
        method=method,
        preclusters=preclusters,
        damping=damping,
        max_iter=max_iter,
        seed=seed,
    )
    library = build_library(prims, settings, Robot.load(robot), sources)
    library.save(output)
    if library.robot.assumed:
        typer.echo(f"note: ROBOT ASSUMED: {library.robot.assumed}; the library keeps that note", err=True)
    made = library.provenance["history"][-1]
    how = "exact affinity propagation" if made["method"] == "exact" else f"two-stage ({made['preclusters']} groups)"
    converged = f"converged in {made['iterations']} iterations" if made["converged"] else "DID NOT CONVERGE"
    typer.echo(
        f"{counted(len(prims), 'MP')} -> {counted(len(library), 'cluster')} ({how}, "
        f"preference {made['preference']:.1f}, {converged}); "
        f"{_distances(library)} -> {output}"
    )


def _target(first: Path, output: Path | None, update: Path | None) -> Path:
    """The library file to write: ``--output``, or library.json beside the first primitives where none is there;
    never the library given to ``--update``."""
    default = first.parent / "library.json"
    target = output or default
    if update is not None and target.resolve() == update.resolve():
        raise InputError(f"--output {target} is the library given to --update; mplog never overwrites its inputs")
    if output is None and default.exists():
        raise InputError(
            f"{default} already exists (the library extract made beside {first.name}); name the new "
            "library with -o, or give -o that same file to replace it"
        )
    return target


def _update(
    path: Path, prims: list[MotionPrimitive], sources: list[dict[str, Any]], fit_distance: float | None, output: Path
) -> str:
    """``--update``: the new primitives into the library at ``path``, saved to ``output``; the summary line."""
    from mplog.primitives.cluster import update_library
    from mplog.primitives.library import Library

    library = Library.load(path)
    report = update_library(library, prims, sources, fit_distance)
    library.save(output)
    return (
        f"{len(prims)} new MPs: {report.joined} joined existing clusters (fit distance {report.fit_distance:.2f}), "
        f"{report.in_new_clusters} formed {counted(report.new_clusters, 'new cluster')}; "
        f"{counted(len(library), 'cluster')}, "
        f"{_distances(library)} -> {output}"
    )
