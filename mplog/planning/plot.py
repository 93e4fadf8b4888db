"""A picture of a plan: the map, where the robot's centre may not go, the steps and the robot's footprint."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mplog.geometry import FloatArray, se2_transform_points
from mplog.grid import UNKNOWN
from mplog.io.atomic import atomic_path
from mplog.planning.costmap import Costmap
from mplog.planning.penalty import PenaltyGrid
from mplog.planning.plan import Plan


def plot_plan(
    path: str | Path,
    plan: Plan,
    costmap: Costmap,
    footprint: FloatArray,
    penalty: PenaltyGrid | None = None,
    title: str = "",
) -> Path:
    """Write a PNG of ``plan`` on ``costmap``; ``footprint`` is the robot's polygon (N, 2) in base_link."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Circle, Polygon

    grid = costmap.grid
    fig, ax = plt.subplots(figsize=(8, 8.6), dpi=110)
    # Map: obstacles black, unknown mid grey, free white; where the centre may not go, light red.
    # Unknown stays grey even where it counts as blocked (--unknown blocked): it is not a seen obstacle.
    shade = np.where(grid.data == UNKNOWN, 1, np.where(costmap.obstacle, 0, np.where(costmap.traversable, 3, 2)))
    colours = ListedColormap(["#202020", "#9a9a9a", "#f4c7c3", "#ffffff"])
    ax.imshow(shade, origin="lower", extent=grid.extent, cmap=colours, vmin=0, vmax=3, interpolation="nearest")
    if penalty is not None and penalty.values.max() > 0:
        masked = np.ma.masked_less_equal(penalty.values, 0.0)
        image = ax.imshow(masked, origin="lower", extent=penalty.extent, cmap="Oranges", alpha=0.6)
        fig.colorbar(image, ax=ax, fraction=0.04, pad=0.02, label="penalty beta (m)")
    poses = plan.poses()
    label = f"plan: {len(plan.steps)} primitives (labels: cluster ids), footprint at each sample"
    ax.plot(poses[:, 0], poses[:, 1], color="#1f5fbf", lw=2.0, label=label, zorder=4)
    for i, step in enumerate(plan.steps):
        for pose in step.path:
            outline = se2_transform_points(pose, footprint)
            ax.add_patch(Polygon(outline, closed=True, fill=False, ec="#1f5fbf", lw=0.4, alpha=0.35))
        ax.plot(*step.end_pose[:2], "o", ms=3.5, color="#1f5fbf", zorder=5)
        if len(plan.steps) <= 40:
            ax.annotate(
                str(step.cluster_id), tuple(step.end_pose[:2]), xytext=(3, 3), textcoords="offset points", fontsize=7
            )
        if i == 0:
            ax.add_patch(Polygon(se2_transform_points(step.start_pose, footprint), closed=True, fill=False, ec="g"))
    ax.add_patch(Polygon(se2_transform_points(plan.end_pose, footprint), closed=True, fill=False, ec="#1f5fbf", lw=1.5))
    sx, sy, syaw = plan.start
    ax.plot(sx, sy, "o", color="green", ms=8, label="start", zorder=6)
    ax.arrow(sx, sy, 0.4 * np.cos(syaw), 0.4 * np.sin(syaw), width=0.03, color="green", zorder=6)
    gx, gy, gyaw = plan.goal
    tolerance = float(plan.settings.get("xy_tolerance", 0.25))
    ax.plot(gx, gy, "*", color="#c00000", ms=14, label=f"goal (tolerance {tolerance:g} m)", zorder=6)
    ax.add_patch(Circle((gx, gy), tolerance, fill=False, ec="#c00000", lw=1.2, ls="--"))
    if gyaw is not None:
        ax.arrow(gx, gy, 0.4 * np.cos(gyaw), 0.4 * np.sin(gyaw), width=0.03, color="#c00000", zorder=6)
    ax.plot([], [], "s", color="#f4c7c3", label=f"robot centre keeps out (radius {costmap.robot_radius:.2f} m)")
    ax.set_xlim(grid.extent[0], grid.extent[1])
    ax.set_ylim(grid.extent[2], grid.extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, color="#cccccc", lw=0.4)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.07), ncol=2, fontsize=8, frameon=False)
    ax.set_title(
        title
        or (
            f"{plan.length:.2f} m, {plan.duration:.1f} s expected, {plan.expansions} expansions in "
            f"{plan.planning_time * 1e3:.0f} ms"
        ),
        fontsize=10,
    )
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
    return Path(path)
