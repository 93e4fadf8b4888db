"""The report's figures (PNG): what a person would rather look at than read.

Each function draws one figure into one file (written atomically) and returns its path. Units are
on every axis; every figure has a legend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from mplog.geometry import FloatArray
from mplog.grid import OCCUPIED, UNKNOWN, OccupancyGrid
from mplog.io.atomic import atomic_path
from mplog.primitives.library import Library
from mplog.report.degradation import SIDES, Fit
from mplog.timeseries import Trajectory, WheelSpeeds

DPI = 110
LOG_COLOUR, REF_COLOUR, CMD_COLOUR, MODEL_COLOUR, ENCODER_COLOUR = (
    "tab:blue",
    "tab:orange",
    "0.35",
    "tab:red",
    "tab:green",
)


def _save(fig: plt.Figure, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=DPI)
    plt.close(fig)
    return path


def twist_figure(fit: Fit, path: Path, title: str) -> Path:
    """Commanded against observed forward speed and yaw rate over time, with the fitted model's prediction."""
    r = fit.response
    commanded = r.commanded_twist(fit.robot)
    predicted = fit.predicted_twist()
    observed = np.stack([r.v_obs, r.w_obs], axis=-1)
    t = r.t - r.t[0]
    fig, axes = plt.subplots(2, 1, figsize=(12, 6), sharex=True, layout="constrained")
    for i, (ax, label, unit) in enumerate(zip(axes, ("forward speed v", "yaw rate w"), ("m/s", "rad/s"), strict=True)):
        ax.plot(t, commanded[:, i], color=CMD_COLOUR, lw=1.0, label="commanded (cmd_vel)")
        ax.plot(t, observed[:, i], color=LOG_COLOUR, lw=1.0, label="observed (trajectory)")
        ax.plot(t, predicted[:, i], color=MODEL_COLOUR, lw=0.8, ls="--", label="fitted model")
        ax.set_ylabel(f"{label} ({unit})")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", ncols=3, fontsize=9)
    axes[-1].set_xlabel("time since the start of the log (s)")
    axes[0].set_title(f"{title}: commanded and observed motion (command shifted by the {r.lag:.2f} s lag)")
    return _save(fig, path)


def wheels_figure(
    fit: Fit,
    path: Path,
    title: str,
    reference: Fit | None = None,
    encoders: WheelSpeeds | None = None,
) -> Path:
    """Commanded against achieved wheel speed per side: trajectory-derived points, the fitted response (and the
    reference's), and the joint states where the log has them."""
    r = fit.response
    commanded = fit.commanded_wheels()
    achieved = fit.achieved_wheels()
    used = fit.used & (np.abs(commanded).max(axis=1) > 0.2)
    encoder = r.filtered(encoders.at(r.fine_t)) if encoders is not None else None
    reach = max(float(np.nanmax(np.abs(commanded[used]))), 1.0) * 1.05
    x = np.linspace(-reach, reach, 400)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.5), sharey=True, layout="constrained")
    for s, (ax, name) in enumerate(zip(axes, SIDES, strict=True)):
        ax.scatter(
            commanded[used, s], achieved[used, s], s=3, alpha=0.35, color=LOG_COLOUR, label="from the trajectory"
        )
        if encoder is not None:
            ax.scatter(
                commanded[used, s],
                encoder[used, s],
                s=2,
                alpha=0.25,
                color=ENCODER_COLOUR,
                label="joint states (encoders)",
            )
        ax.plot(x, x, color=CMD_COLOUR, lw=1.0, ls=":", label="ideal (achieved = commanded)")
        ax.plot(x, fit.achieved_curve(x, s), color=MODEL_COLOUR, lw=1.8, label="fitted response")
        if reference is not None:
            ax.plot(
                x,
                reference.achieved_curve(x, s),
                color=REF_COLOUR,
                lw=1.4,
                ls="--",
                label="reference's fitted response",
            )
        cap = fit.caps[s]
        limit = f"saturates at {cap:.2f} rad/s" if np.isfinite(cap) else "no saturation"
        ax.set_title(f"{name} side: {limit}, rolls on a {1000 * fit.radii[s]:.1f} mm radius")
        ax.set_xlabel(f"commanded {name} wheel speed (rad/s)")
        ax.grid(alpha=0.3)
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-reach, reach)
        ax.set_aspect("equal")
    axes[0].set_ylabel("achieved wheel speed: ground speed / nominal radius (rad/s)")
    axes[1].legend(loc="lower right", fontsize=9, markerscale=4)
    fig.suptitle(f"{title}: commanded against achieved wheel speed")
    return _save(fig, path)


def library_figure(log: Library | None, reference: Library | None, path: Path, title: str) -> Path:
    """The exemplars' end poses (with headings) of the log's MP library against the reference's, relative to each
    MP's start; every member's end pose faint behind them."""
    fig, ax = plt.subplots(figsize=(7.5, 7), layout="constrained")
    for library, colour, name in ((reference, REF_COLOUR, "reference"), (log, LOG_COLOUR, "this log")):
        if library is None or not len(library):
            continue
        members = np.array([m.end_pose for c in library for m in c.members]).reshape(-1, 3)
        ax.scatter(members[:, 0], members[:, 1], s=6, alpha=0.25, color=colour, label=f"{name}: {len(members)} MPs")
        end = np.array([c.exemplar.end_pose for c in library])
        ax.scatter(
            end[:, 0],
            end[:, 1],
            s=36,
            color=colour,
            edgecolors="k",
            linewidths=0.5,
            label=f"{name}: {len(end)} exemplar{'s' if len(end) != 1 else ''} (end pose, heading)",
        )
        ax.quiver(
            end[:, 0],
            end[:, 1],
            np.cos(end[:, 2]),
            np.sin(end[:, 2]),
            color=colour,
            angles="xy",
            scale_units="xy",
            scale=12.0,
            width=0.004,
        )
    ax.scatter([0.0], [0.0], marker="s", color="k", s=30, label="MP start (facing +x)")
    ax.set_xlabel("end x, forward of the start pose (m)")
    ax.set_ylabel("end y, left of the start pose (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{title}: motion primitive library, end poses after 1 MP")
    return _save(fig, path)


def trajectory_figure(trajectory: Trajectory, grid: OccupancyGrid | None, path: Path, title: str) -> Path:
    """The trajectory on the log's map (occupied black, free white, unknown grey)."""
    fig, ax = plt.subplots(figsize=(8, 7), layout="constrained")
    if grid is not None:
        shade = np.full(grid.shape, 0.75)
        shade[grid.data == 0] = 1.0
        shade[grid.data >= OCCUPIED // 2] = 0.0
        shade[grid.data == UNKNOWN] = 0.75
        ax.imshow(shade, cmap="gray", vmin=0.0, vmax=1.0, origin="lower", extent=grid.extent, interpolation="nearest")
        ax.plot([], [], "s", color="k", label="occupied (map)")
        ax.plot([], [], "s", color="0.75", label="unknown (map)")
    xy = trajectory.poses[:, :2]
    ax.plot(xy[:, 0], xy[:, 1], color=LOG_COLOUR, lw=1.2, label=f"trajectory ({trajectory.path_length():.1f} m)")
    ax.plot(*xy[0], "o", color="tab:green", ms=8, label="start")
    ax.plot(*xy[-1], "X", color="tab:red", ms=9, label="end")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    if grid is None:
        _frame(ax, xy)
    ax.grid(alpha=0.3)
    # Beside the axes, never over the path (a straight drive leaves no empty corner for it).
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=9, borderaxespad=0.0)
    ax.set_title(f"{title}: trajectory on the map" if grid is not None else f"{title}: trajectory (no map)")
    return _save(fig, path)


def _frame(ax: Any, xy: FloatArray, least: float = 0.5, pad: float = 0.08) -> None:
    """Limits around ``xy`` whose shorter side is at least ``least`` times the longer: a straight drive does not
    collapse into a strip under the equal aspect."""
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    span = max(float((hi - lo).max()), 1.0)
    half = 0.5 * np.maximum(hi - lo, least * span) + pad * span
    centre = 0.5 * (lo + hi)
    ax.set_xlim(centre[0] - half[0], centre[0] + half[0])
    ax.set_ylim(centre[1] - half[1], centre[1] + half[1])
