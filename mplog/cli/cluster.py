"""``mplog cluster``: motion primitives into a library, or new primitives into an existing library."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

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


@app.command("cluster")
def cluster(
    primitives: Annotated[
        list[Path], typer.Argument(help="primitives.json files (format mplog.primitives), one per log.")
    ],
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            help="Library to write (default: library.json beside the first primitives, unless one is there already).",
        ),
    ] = None,
    update: Annotated[
        Path | None, typer.Option("--update", help="Add the primitives to this library instead of clustering anew.")
    ] = None,
    preference: Annotated[
        float | None,
        typer.Option("--preference", help="Affinity propagation preference, <= 0; lower gives fewer clusters."),
    ] = None,
    clusters: Annotated[
        int | None, typer.Option("--clusters", help="Aim at about this many clusters (searches the preference).")
    ] = None,
    method: Annotated[
        str, typer.Option("--method", help=f"{', '.join(CLUSTER_METHODS)}; auto: exact up to {TWO_STAGE_ABOVE} MPs.")
    ] = "auto",
    preclusters: Annotated[int, typer.Option("--preclusters", help="Pre-clustering groups (two-stage).")] = PRECLUSTERS,
    damping: Annotated[
        float, typer.Option("--damping", help="Affinity propagation damping, 0.5 to 1.")
    ] = CLUSTER_DAMPING,
    max_iter: Annotated[
        int, typer.Option("--max-iter", help="Affinity propagation iterations at most.")
    ] = CLUSTER_MAX_ITER,
    scale: Annotated[
        list[str] | None,
        typer.Option(
            "--scale",
            help="Feature scale NAME=VALUE: v (m/s), w (rad/s), xy (m), yaw (rad), 0.1 each; pitch (rad), 0.05.",
        ),
    ] = None,
    fit_distance: Annotated[
        float | None,
        typer.Option("--fit-distance", help="With --update: feature distance up to which a new MP joins a cluster."),
    ] = None,
    robot: str = options.ROBOT,
    seed: int = options.SEED,
) -> None:
    """Cluster motion primitives into a library with affinity propagation (exact or two-stage)."""
    from mplog.primitives.cluster import ClusterSettings, build_library, update_library
    from mplog.primitives.features import FeatureScales
    from mplog.primitives.library import Library
    from mplog.robot import Robot

    default = primitives[0].parent / "library.json"
    target = output or default
    if update is not None and target.resolve() == update.resolve():
        raise InputError(f"--output {target} is the library given to --update; mplog never overwrites its inputs")
    if output is None and default.exists():
        raise InputError(
            f"{default} already exists (the library extract made beside {primitives[0].name}); name the new "
            "library with -o, or give -o that same file to replace it"
        )
    output = target
    prims, sources = _load_all(primitives)
    if update is not None:
        library = Library.load(update)
        report = update_library(library, prims, sources, fit_distance)
        library.save(output)
        typer.echo(
            f"{len(prims)} new MPs: {report.joined} joined existing clusters (fit distance {report.fit_distance:.2f}), "
            f"{report.in_new_clusters} formed {counted(report.new_clusters, 'new cluster')}; "
            f"{counted(len(library), 'cluster')}, "
            f"{_distances(library)} -> {output}"
        )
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
