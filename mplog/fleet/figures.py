"""The fleet report's figures: a timeline per robot and the fleet overview."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from mplog.io.atomic import atomic_path

if TYPE_CHECKING:
    from mplog.fleet.report import RobotHistory


def timeline_figure(history: RobotHistory, path: Path) -> Path:
    """Each quantity's change against the reference over the days, its threshold band, alert and onset."""
    fig, axes = plt.subplots(len(history.series), 1, figsize=(7, 1.6 * len(history.series)), sharex=True)
    for ax, s in zip(np.atleast_1d(axes), history.series, strict=True):
        ax.errorbar(s.days, 100 * s.change, yerr=196 * s.change_std, fmt="o-", ms=3, lw=1)
        ax.axhspan(-100 * s.threshold, 100 * s.threshold, color="0.9")
        if s.alert_index is not None:
            ax.plot(s.days[s.alert_index], 100 * s.change[s.alert_index], "r*", ms=10)
        if s.onset is not None:
            ax.axvline(s.onset.day, color="r", ls="--", lw=1)
        ax.set_ylabel(f"{s.quantity}\n%", fontsize=7)
    np.atleast_1d(axes)[-1].set_xlabel("days since the fleet's first log")
    fig.suptitle(f"{history.robot}: change against its first logs (95% intervals, threshold band grey)")
    return _save(fig, path)


def overview_figure(histories: list[RobotHistory], path: Path) -> Path:
    """One row per robot, one cell per log, coloured by the largest change over its threshold."""
    fig, ax = plt.subplots(figsize=(7, 0.5 + 0.4 * len(histories)))
    for row, h in enumerate(histories):
        if not h.series:
            continue
        worst = np.nanmax(np.stack([np.abs(s.change) / s.threshold for s in h.series]), axis=0)
        ax.scatter(
            h.series[0].days,
            np.full(len(worst), row),
            c=np.minimum(worst, 3),
            cmap="RdYlGn_r",
            vmin=0,
            vmax=3,
            s=80,
            marker="s",
        )
    ax.set_yticks(range(len(histories)), [h.robot for h in histories])
    ax.set_xlabel("days since the fleet's first log")
    ax.set_title("Worst change per log, in thresholds (green under 1, red 3 or more)")
    return _save(fig, path)


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)
    return path
