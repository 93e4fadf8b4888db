"""The figures of a run (the paper's Figures 8 and 10): planned against executed path, and wheel speeds.

Left, the world's obstacles with the path the plan expected and the path the robot really drove; right,
per side, the wheel speed the planner expected (what the robot's controller commanded, green as in the
paper) against the speed the wheels really turned (blue), over time.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from mplog.io.atomic import atomic_path
from mplog.sim.run_result import RunResult, WheelSpeeds
from mplog.world import World


def plot_run(
    path: str | Path,
    run: RunResult,
    planned: ArrayLike | None = None,
    world: World | None = None,
    title: str = "",
) -> Path:
    """Write a PNG of ``run``; ``planned`` (N, 3) is the expected path, ``world`` defaults to ``run.world``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    world = world or World.load(run.world)
    grid = world.occupancy_grid(0.05)
    fig = plt.figure(figsize=(13, 6.2), dpi=100)
    spec = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.25])
    ax = fig.add_subplot(spec[:, 0])
    ax.imshow(grid.data > 50, origin="lower", extent=grid.extent, cmap="Greys", vmin=0, vmax=1.4)
    if planned is not None:
        p = np.asarray(planned, dtype=float).reshape(-1, 3)
        ax.plot(p[:, 0], p[:, 1], "--", color="#2ca02c", lw=1.8, label="planned (expected)")
    xy = run.trajectory.poses
    ax.plot(xy[:, 0], xy[:, 1], color="#1f5fbf", lw=1.8, label=f"executed ({run.planner})")
    if run.estimate is not None:
        e = run.estimate.poses
        ax.plot(e[:, 0], e[:, 1], ":", color="#7f3fbf", lw=1.2, label=f"believed ({run.localization})")
    sx, sy, _ = run.start
    gx, gy = run.goal
    ax.plot(sx, sy, "o", color="green", ms=7, label="start")
    ax.plot(gx, gy, "*", color="#c00000", ms=13, label=f"goal (tolerance {run.xy_tolerance:g} m)")
    ax.add_patch(Circle((gx, gy), run.xy_tolerance, fill=False, ec="#c00000", ls="--"))
    ax.plot(*run.end_point[:2], "x", color="#1f5fbf", ms=9, mew=2)
    pad = 1.0
    parts: list[ArrayLike] = [xy[:, :2], [[gx, gy]]]
    every = np.vstack(parts + ([np.asarray(planned)[:, :2]] if planned is not None else []))
    lo, hi = every.min(axis=0) - pad, every.max(axis=0) + pad
    ax.set_xlim(max(lo[0], grid.extent[0]), min(hi[0], grid.extent[1]))
    ax.set_ylim(max(lo[1], grid.extent[2]), min(hi[1], grid.extent[3]))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, color="#dddddd", lw=0.4)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{run.world}: {run.faults.describe()}", fontsize=10)

    expected = WheelSpeeds.per_side(run.wheels.commanded)
    actual = WheelSpeeds.per_side(run.wheels.actual)
    for row, (side, i) in enumerate((("left", 0), ("right", 1))):
        axw = fig.add_subplot(spec[row, 1])
        axw.plot(run.wheels.t, expected[:, i], color="#2ca02c", lw=1.4, label="expected (commanded)")
        axw.plot(run.wheels.t, actual[:, i], color="#1f5fbf", lw=1.2, label="actual")
        cap = run.faults.left_speed_cap if side == "left" else run.faults.right_speed_cap
        if cap is not None:
            axw.axhline(cap, color="#c00000", lw=0.8, ls=":", label=f"cap {cap:g} rad/s")
            axw.axhline(-cap, color="#c00000", lw=0.8, ls=":")
        axw.set_ylabel(f"{side} wheels (rad/s)")
        axw.grid(True, color="#dddddd", lw=0.4)
        axw.legend(fontsize=8, loc="upper right")
        if row == 1:
            axw.set_xlabel("time (s)")
    fig.suptitle(title or run.describe(), fontsize=9)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
    return Path(path)
