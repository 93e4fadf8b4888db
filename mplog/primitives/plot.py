"""A library drawn as planners draw their primitive sets: every exemplar's path from the origin.

Colour is the exemplar's mean commanded yaw rate (blue right, dark straight, red left), line width
grows with the cluster's members, reverse exemplars are dashed, and an arrow shows the heading each
one ends at. Turns in place are drawn as arcs around the origin, from heading 0 to the heading they
end at. Disabled clusters are light grey, candidates magenta.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mplog.errors import InputError
from mplog.io.atomic import atomic_path
from mplog.primitives.library import Library
from mplog.text import counted

_STILL = 0.02
"""m/s of mean commanded speed below which an exemplar counts as a turn in place."""


def plot_library(library: Library, path: str | Path, title: str = "") -> Path:
    """Write a PNG of the library's exemplar paths to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LinearSegmentedColormap, Normalize
    from matplotlib.lines import Line2D

    clusters = sorted(library.clusters, key=lambda c: c.id)
    if not clusters:
        raise InputError("the library has no clusters to plot")
    mean_w = np.array([c.exemplar.commands[:, 1].mean() for c in clusters])
    wmax = max(float(np.max(np.abs(mean_w), initial=0.0)), 0.1)
    norm = Normalize(-wmax, wmax)
    cmap = LinearSegmentedColormap.from_list("yaw_rate", ["#2166ac", "#6a8fb8", "#303030", "#d6604d", "#b2182b"])
    members = np.array([max(len(c.members), 1) for c in clusters], dtype=float)
    widths = 0.8 + 2.2 * np.sqrt(members / members.max())
    reach = max(0.2, max(float(np.max(np.abs(c.exemplar.path[:, :2]))) for c in clusters))
    arrow = 0.07 * reach

    fig, ax = plt.subplots(figsize=(8.0, 7.0), dpi=130)
    in_place = 0
    for c, w, lw in zip(clusters, mean_w, widths, strict=True):
        mp = c.exemplar
        colour = "magenta" if c.candidate else (cmap(norm(w)) if c.enabled else "0.75")
        v = mp.commands[:, 0].mean()
        if abs(v) < _STILL:
            # A turn in place: an arc around the origin through the heading change, nested outwards.
            in_place += 1
            radius = (0.04 + 0.015 * in_place) * reach
            yaw = np.unwrap(np.r_[0.0, mp.path[:, 2]])
            a = np.linspace(0.0, yaw[-1], 30)
            pts = np.column_stack([radius * np.cos(a), radius * np.sin(a), a + np.sign(yaw[-1]) * np.pi / 2])
        else:
            pts = np.vstack([np.zeros(3), mp.path])
        ax.plot(pts[:, 0], pts[:, 1], "--" if v < -_STILL else "-", color=colour, lw=lw, alpha=0.9)
        x, y, yaw_end = pts[-1]
        ax.annotate(
            "",
            xy=(x + arrow * np.cos(yaw_end), y + arrow * np.sin(yaw_end)),
            xytext=(x, y),
            arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.0, "mutation_scale": 9},
        )
    ax.plot(0.0, 0.0, "o", color="black", ms=4, zorder=5)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=ax, shrink=0.8, label="mean commanded yaw rate w (rad/s); + turns left")
    handles = [
        Line2D([], [], color="0.3", lw=2, label="forward"),
        Line2D([], [], color="0.3", lw=2, ls="--", label="reverse"),
        Line2D([], [], color="0.3", marker=r"$\rightarrow$", ms=12, lw=0, label="end heading"),
        Line2D([], [], color="0.3", marker=r"$\circlearrowleft$", ms=12, lw=0, label="turn in place (arc)"),
        Line2D([], [], color="0.3", lw=0.8, label=f"width: members (1 to {int(members.max())})"),
    ]
    if any(not c.enabled and not c.candidate for c in clusters):
        handles.append(Line2D([], [], color="0.75", lw=2, label="disabled"))
    if any(c.candidate for c in clusters):
        handles.append(Line2D([], [], color="magenta", lw=2, label="candidate"))
    ax.legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.9)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.set_xlabel("x forward (m)")
    ax.set_ylabel("y left (m)")
    enabled = sum(c.enabled for c in clusters)
    ax.set_title(
        title
        or f"{library.kind} library for {library.robot.name}: {counted(len(clusters), 'cluster')} ({enabled} enabled), "
        f"{library.member_count} MPs\nexemplar paths from the origin, "
        f"{clusters[0].exemplar.duration:g} s each",
        fontsize=10,
    )
    fig.tight_layout()
    target = Path(path)
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format=target.suffix.lstrip(".") or "png")
    plt.close(fig)
    return target
