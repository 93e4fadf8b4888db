"""The experiments' figures: wheel speeds and paths per condition (the paper's Figures 8 to 11), the suite's plot.

Colours follow the paper: the wheel speed the planner expected (what the robot's controller commanded) in
green, the speed the wheels really turned in blue. Paths and bars: one colour per arm (``ARM_COLOURS``; ours
blue, move_base with the DWA orange as in the paper), named by the arm's label.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mplog.experiments.arms import ARMS
from mplog.io.atomic import atomic_path
from mplog.sim.run_result import RunResult, WheelSpeeds
from mplog.world import World

EXPECTED, ACTUAL, CAP = "#2ca02c", "#1f5fbf", "#c00000"
ARM_COLOURS = {
    "ours": "#1f5fbf",
    "ours-no-adapt": "#7fa7e0",
    "ours-paper": "#3b9c9c",
    "ours-predict": "#5f8f3f",
    "ours-designed": "#8e5fbf",
    "ours-kept": "#123a75",
    "dwa": "#e07000",
    "mppi": "#b03030",
}
DPI = 80

Case = tuple[Sequence[float], Mapping[str, RunResult]]
"""A goal and its runs by arm, in the experiment's order of arms."""


def arm_colour(arm: str) -> str:
    return ARM_COLOURS.get(arm, "grey")


def arm_label(arm: str) -> str:
    return ARMS[arm].label if arm in ARMS else arm


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: str | Path) -> Path:
    plt = _pyplot()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return Path(path)


def _goal(goal: Sequence[float]) -> str:
    return f"({goal[0]:g}, {goal[1]:g})"


def plot_condition_wheels(path: str | Path, title: str, cases: Sequence[Case]) -> Path:
    """Per goal and method one row, per side one column: expected against actual wheel speed over time."""
    plt = _pyplot()
    from matplotlib.lines import Line2D

    rows = [(goal, method, run) for goal, runs in cases for method, run in runs.items()]
    fig, axes = plt.subplots(len(rows), 2, figsize=(12, 2.1 * len(rows) + 1.2), squeeze=False, sharey=True)
    handles = [
        Line2D([], [], color=EXPECTED, lw=1.6, label="expected (what the controller commanded)"),
        Line2D([], [], color=ACTUAL, lw=1.6, label="actual"),
    ]
    caps = set()
    for r, (goal, method, run) in enumerate(rows):
        expected = WheelSpeeds.per_side(run.wheels.commanded)
        actual = WheelSpeeds.per_side(run.wheels.actual)
        for c, side in enumerate(("left", "right")):
            ax = axes[r, c]
            ax.plot(run.wheels.t, expected[:, c], color=EXPECTED, lw=1.3)
            ax.plot(run.wheels.t, actual[:, c], color=ACTUAL, lw=1.1)
            cap = run.faults.left_speed_cap if side == "left" else run.faults.right_speed_cap
            if cap is not None:
                caps.add(cap)
                ax.axhline(cap, color=CAP, lw=0.9, ls=":")
                ax.axhline(-cap, color=CAP, lw=0.9, ls=":")
            verdict = "reached" if run.success else "missed"
            ax.set_title(
                f"{arm_label(method)} to {_goal(goal)}, {side} wheels ({verdict}, {run.distance_to_goal:.3f} m)",
                fontsize=10,
            )
            ax.set_ylabel("wheel speed (rad/s)")
            ax.grid(True, color="#dddddd", lw=0.4)
            ax.set_xlim(0, max(run.run_time, 1.0))
            if r == len(rows) - 1:
                ax.set_xlabel("time (s)")
    handles += [Line2D([], [], color=CAP, lw=1.2, ls=":", label=f"speed cap {cap:g} rad/s") for cap in sorted(caps)]
    fig.suptitle(f"{title}: expected and actual wheel speed", fontsize=12)
    fig.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.965), ncol=len(handles), fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return _save(fig, path)


def _draw_world(ax: Any, world: World) -> None:
    grid = world.occupancy_grid(0.05)
    ax.imshow(grid.data > 50, origin="lower", extent=grid.extent, cmap="Greys", vmin=0, vmax=1.4)


def plot_condition_paths(path: str | Path, title: str, world: World, cases: Sequence[Case]) -> Path:
    """One map per goal with every arm's path, the start, the goal and its tolerance circle; one scale."""
    plt = _pyplot()
    from matplotlib.patches import Circle

    every = np.vstack(
        [run.trajectory.poses[:, :2] for _, runs in cases for run in runs.values()]
        + [[list(goal), list(next(iter(runs.values())).start[:2])] for goal, runs in cases]
    )
    xmin, xmax, ymin, ymax = world.bounds
    lo, hi = every.min(axis=0) - 0.8, every.max(axis=0) + 0.8
    limits = (max(lo[0], xmin), min(hi[0], xmax)), (max(lo[1], ymin), min(hi[1], ymax))
    fig, axes = plt.subplots(1, len(cases), figsize=(6.0 * len(cases), 7.0), squeeze=False)
    for ax, (goal, runs) in zip(axes[0], cases, strict=True):
        _draw_world(ax, world)
        first = next(iter(runs.values()))
        sx, sy, _ = first.start
        gx, gy = goal
        for method, run in runs.items():
            xy = run.trajectory.poses
            verdict = "reached" if run.success else "missed"
            label = f"{arm_label(method)} ({verdict}, {run.distance_to_goal:.3f} m)"
            ax.plot(xy[:, 0], xy[:, 1], color=arm_colour(method), lw=1.8, label=label)
            ax.plot(*run.end_point[:2], "x", color=arm_colour(method), ms=10, mew=2)
        ax.plot(sx, sy, "o", color="green", ms=8, label="start")
        ax.plot(gx, gy, "*", color=CAP, ms=14, label=f"goal, {first.xy_tolerance:g} m tolerance")
        ax.add_patch(Circle((gx, gy), first.xy_tolerance, fill=False, ec=CAP, ls="--", lw=1.2))
        ax.set_xlim(*limits[0])
        ax.set_ylim(*limits[1])
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(True, color="#dddddd", lw=0.4)
        ax.legend(fontsize=9, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2)
        ax.set_title(f"goal {_goal(goal)}", fontsize=11)
    fig.suptitle(f"{title}: paths (x = where each run ended; grey: obstacles)", fontsize=12)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return _save(fig, path)


def plot_suite(
    path: str | Path,
    rows: Sequence[Mapping[str, Any]],
    arms: Sequence[str],
    families: Sequence[str],
    tolerance: float,
) -> Path:
    """Success rate per fault family and arm (bars), and the distance to goal of every run (points, log)."""
    plt = _pyplot()
    from matplotlib.artist import Artist
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, (ax_rate, ax_dist) = plt.subplots(1, 2, figsize=(13, 5.6), gridspec_kw={"width_ratios": [1.0, 1.3]})
    x = np.arange(len(families))
    ticks = [f.replace(" ", "\n", 1) for f in families]
    width = 0.76 / len(arms)
    rng = np.random.default_rng(0)  # jitter of the points only
    every = [tolerance, *(max(float(r["distance_to_goal"]), 1e-3) for r in rows)]
    for k, method in enumerate(arms):
        offset = (k - 0.5 * (len(arms) - 1)) * width
        for j, family in enumerate(families):
            mine = [r for r in rows if r["family"] == family and r["method"] == method]
            hits = sum(bool(r["success"]) for r in mine)
            rate = 100.0 * hits / len(mine) if mine else 0.0
            ax_rate.bar(j + offset, rate, width, color=arm_colour(method))
            ax_rate.text(j + offset, rate + 1.5, f"{hits}/{len(mine)}", ha="center", va="bottom", fontsize=9)
            d = np.array([max(float(r["distance_to_goal"]), 1e-3) for r in mine])
            jitter = rng.uniform(-0.3 * width, 0.3 * width, d.size)
            ax_dist.scatter(j + offset + jitter, d, s=22, color=arm_colour(method), alpha=0.75)
            if d.size:
                ax_dist.plot([j + offset - 0.4 * width, j + offset + 0.4 * width], [np.median(d)] * 2, "k", lw=1.6)
    ax_rate.set_xticks(x, ticks, fontsize=9)
    ax_rate.set_ylabel(f"success rate (%, ending within {tolerance:g} m)")
    ax_rate.set_ylim(0, 118)
    ax_rate.set_title("success rate per fault family", fontsize=11)
    ax_dist.axhline(tolerance, color=CAP, ls="--", lw=1.0)
    ax_dist.set_yscale("log")
    ax_dist.set_ylim(min(every) / 1.5, max(every) * 1.5)
    ax_dist.set_xticks(x, ticks, fontsize=9)
    ax_dist.set_ylabel("distance to goal at the end (m, log scale)")
    ax_dist.set_title("distance to goal of every run (black bar: median)", fontsize=11)
    ax_dist.grid(True, axis="y", color="#dddddd", lw=0.4, which="both")
    handles: list[Artist] = [Patch(color=arm_colour(m), label=arm_label(m)) for m in arms]
    handles.append(Line2D([], [], color=CAP, ls="--", label=f"success tolerance {tolerance:g} m"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return _save(fig, path)
