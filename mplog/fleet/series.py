"""One robot's estimates over its logs: change against its healthy reference, alerts, onset and trend.

Each log's estimate is stated as a relative change against the robot's reference (the mean of its first
logs): ``value / reference - 1``. An alert is raised at the first log whose change passes the quantity's
threshold (the report's ``Thresholds``) and stays past it in the next log, so one noisy log raises none.
Where there is an alert, the onset is the time ``tau`` of the better of two one-change models fitted by
weighted least squares over every log after the reference: a step (``c`` from ``tau`` on: a motor that
failed; ``tau`` the first log showing it) or a ramp (``s * (t - tau)`` after ``tau``: a tyre deflating;
``tau`` on a grid of days).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mplog.geometry import FloatArray

ONSET_GRID_DAYS = 0.05


@dataclass(frozen=True)
class Onset:
    model: str
    """``step`` or ``ramp``."""
    day: float
    """Days since the fleet's first log at which the change starts."""
    size: float
    """The step's relative change, or the ramp's change per day."""


@dataclass(frozen=True)
class QuantitySeries:
    """A quantity of one robot over its logs."""

    quantity: str
    days: FloatArray
    change: FloatArray
    """Relative change against the reference, per log."""
    change_std: FloatArray
    threshold: float
    alert_index: int | None
    """The first log whose change passes the threshold (and stays past it), or None."""
    onset: Onset | None


def track(
    quantity: str, days: FloatArray, values: FloatArray, stds: FloatArray, threshold: float, reference_logs: int
) -> QuantitySeries:
    """The series of ``values`` (one per log, in time order) against the mean of the first ``reference_logs``."""
    days, values, stds = (np.asarray(a, dtype=float) for a in (days, values, stds))
    reference = float(np.nanmean(values[:reference_logs]))
    change = values / reference - 1.0
    change_std = stds / abs(reference)
    alert = _first_alert(change, threshold, reference_logs)
    onset = _onset(days, change, change_std, reference_logs) if alert is not None else None
    return QuantitySeries(quantity, days, change, change_std, threshold, alert, onset)


def _first_alert(change: FloatArray, threshold: float, start: int) -> int | None:
    past = np.abs(change) > threshold
    for i in range(start, len(change)):
        if past[i] and (i == len(change) - 1 or past[i + 1]):
            return i
    return None


def _onset(days: FloatArray, change: FloatArray, std: FloatArray, reference_logs: int) -> Onset | None:
    """The one-change model (step or ramp) that fits the logs best, zero before its onset."""
    ok = np.isfinite(change)
    t, y = days[ok], change[ok]
    w = 1.0 / (np.nan_to_num(std[ok], nan=1.0) ** 2 + 1e-4)
    first = days[min(reference_logs, len(days)) - 1]
    candidates = [("step", tau, (t >= tau).astype(float)) for tau in days[days > first]]
    grid = np.arange(first, days[-1] + 1e-9, ONSET_GRID_DAYS)
    candidates += [("ramp", tau, np.maximum(t - tau, 0.0)) for tau in grid]
    best: tuple[float, Onset] | None = None
    for model, tau, x in candidates:
        denom = float(np.sum(w * x * x))
        if denom <= 0:
            continue
        size = float(np.sum(w * x * y) / denom)
        cost = float(np.sum(w * (y - size * x) ** 2))
        if best is None or cost < best[0] - 1e-12:
            best = (cost, Onset(model, float(tau), size))
    return None if best is None else best[1]
