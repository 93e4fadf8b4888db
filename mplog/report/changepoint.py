"""When the behaviour changed: a change-point estimate of the onset of a fault that starts mid-log.

Averaging a whole log over a fault that started half-way gives a robot that never existed (a cap that
holds half the time). So before the averages are trusted, each side's response is tested for one
change. Per side, the wheel speed the trajectory says the side achieved (``Fit.achieved_wheels``) is
modelled as ``gain * sat(commanded, cap)`` through the observation filter, the same hinge the
degradation fit uses. A split of the log at time ``tau`` fits that model (gain by least squares, cap on a
grid, or none) to each side before and after ``tau``; the sum of squared residuals over both sides,
profiled over every ``tau`` with at least ``min_segment`` seconds on either side, is least at the
estimated onset. Prefix sums make the profile one pass over the samples per candidate cap.

Whether there is a change at all is a likelihood ratio against the unsplit model, with its null
distribution from a block bootstrap: residuals of the unsplit fit in one-second windows (neighbouring
samples share a filter window, whole windows do not) are resampled onto its prediction and the largest
ratio over every split recomputed. A change is reported where that is significant and the model after
the split differs from the model before by at least ``min_effect`` of the side's achieved speed (a
statistically sure but negligible change is not a fault). The onset's uncertainty is a likelihood-profile
interval calibrated by a block bootstrap: every onset whose cost exceeds the best one's by no more than
the 95th percentile of that excess in replicates made with the change at the best onset (the split
model's prediction plus its resampled residuals). A cap only shows
while the side is commanded past it, so the interval spans the stretch of driving around the onset in
which it could not be seen.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from mplog.geometry import FloatArray
from mplog.report.degradation import SIDES, Fit
from mplog.text import markdown_table


@dataclass(frozen=True)
class ChangePointConfig:
    min_segment: float = 5.0
    """Seconds of log each side of a split must keep."""
    bootstrap: int = 200
    """Replicates of each bootstrap (the test's null distribution, the onset's interval)."""
    significance: float = 0.01
    """Bootstrap p-value at or below which the likelihood ratio says there is a change."""
    min_effect: float = 0.05
    """Smallest change (RMS difference of the two models' achieved speeds over the log's commands, over the
    RMS achieved speed) that counts as a change of behaviour."""
    cap_step: float = 0.25
    """rad/s between the candidate caps."""
    guard: float = 0.5
    """Seconds of samples left out either side of a split: an observation is a derivative over poses half the
    observation filter's window either side of it (``ResponseConfig.smoothing_window``), so those samples
    mix both behaviours."""
    block_seconds: float = 1.0
    """Length of the resampled windows (one motion primitive, as the degradation bootstrap)."""


@dataclass(frozen=True)
class SegmentModel:
    """One side's response on one side of the split: achieved = gain * sat(commanded, cap)."""

    gain: float
    cap: float | None
    """rad/s, None where no cap fits better than none."""


@dataclass(frozen=True)
class SideChange:
    side: str
    before: SegmentModel
    after: SegmentModel
    effect: float
    """RMS difference of the two models' achieved speeds over the log's commands, over the RMS achieved."""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class ChangePoint:
    """The change-point test of one log; times in seconds since ``origin`` (the log's first command)."""

    detected: bool
    onset: float
    """The best split (seconds since ``origin``), also where nothing was detected."""
    interval: tuple[float, float] | None
    """95% bootstrap interval of the onset where a change was detected."""
    p_value: float
    statistic: float
    """The likelihood ratio of the best split against none."""
    sides: tuple[SideChange, SideChange]
    origin: float
    searched: tuple[float, float]
    """The span of onsets searched (seconds since ``origin``)."""

    @property
    def effect(self) -> float:
        return max(side.effect for side in self.sides)

    def describe_onset(self) -> str:
        low, high = self.interval or (self.onset, self.onset)
        return f"{self.onset:.1f} s (95% interval {low:.1f} to {high:.1f} s)"

    def markdown(self) -> list[str]:
        """The report's section: whether the behaviour changed, when, and how each side differs."""
        span = f"onsets from {self.searched[0]:.1f} to {self.searched[1]:.1f} s after the first command were tried"
        if not self.detected:
            return [
                f"No change of behaviour during the log ({span}; the best split gives p = {self.p_value:.2f} and "
                f"changes the achieved wheel speeds by {100 * self.effect:.1f}%), so the estimates above describe "
                "the whole log."
            ]

        def model(m: SegmentModel) -> str:
            cap = "no cap" if m.cap is None else f"cap {m.cap:.2f} rad/s"
            return f"gain {m.gain:.3f}, {cap}"

        lines = [
            f"The behaviour changed at **{self.describe_onset()}** after the first command ({span}; p = "
            f"{self.p_value:.3f}). The estimates above average over both sides of the change; the response on "
            "each side of it:",
            "",
        ]
        rows = [[s.side, model(s.before), model(s.after), f"{100 * s.effect:.1f}%"] for s in self.sides]
        return lines + markdown_table(("side", "before", "after", "change"), rows)

    def to_dict(self) -> dict[str, Any]:
        return {
            "detected": self.detected,
            "onset": self.onset,
            "interval": None if self.interval is None else list(self.interval),
            "p_value": self.p_value,
            "statistic": self.statistic,
            "effect": self.effect,
            "sides": [side.to_dict() for side in self.sides],
            "origin": self.origin,
            "searched": list(self.searched),
        }


class _Profile:
    """Both sides' features (filtered saturated commands, one column per candidate cap) and the split costs."""

    def __init__(self, fit: Fit, config: ChangePointConfig) -> None:
        r = fit.response
        self.used = np.nonzero(fit.used)[0]
        self.t = r.t[self.used]
        self.y = fit.achieved_wheels()[self.used]
        self.features = []
        self.caps = []
        for side in range(2):
            fine = r.fine_wheels[:, side]
            caps = np.append(
                np.arange(1.0, max(float(np.abs(fine).max()), 1.0) + config.cap_step, config.cap_step), np.inf
            )
            self.caps.append(caps)
            self.features.append(r.filtered(np.clip(fine[:, None], -caps, caps))[self.used])
        self.guard = max(0, round(config.guard / r.sample_step))
        self.splits = np.nonzero(
            (self.t - self.t[0] >= max(config.min_segment, config.guard + r.sample_step))
            & (self.t[-1] - self.t >= max(config.min_segment, config.guard + r.sample_step))
        )[0]

    def costs(self, y: FloatArray) -> tuple[FloatArray, float]:
        """Sum of squared residuals of the split model at every split (before = samples < split), and unsplit."""
        split_cost = np.zeros(len(self.splits))
        whole = 0.0
        for side in range(2):
            sse_prefix, sse_suffix, sse_all = self._side_costs(y[:, side], self.features[side])
            before, after = sse_prefix[self.splits - self.guard - 1], sse_suffix[self.splits + self.guard]
            split_cost += before.min(axis=1) + after.min(axis=1)
            whole += float(sse_all.min())
        return split_cost, whole

    @staticmethod
    def _side_costs(y: FloatArray, f: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """SSE of ``y ~ gain * f[:, c]`` for every cap c over every prefix [0, i], suffix [i, n) and the whole."""
        yy, yf, ff = np.cumsum(y * y), np.cumsum(y[:, None] * f, axis=0), np.cumsum(f * f, axis=0)

        def sse(a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
            return a[..., None] - np.divide(b * b, c, out=np.zeros_like(b), where=c > 1e-12)

        prefix = sse(yy, yf, ff)
        suffix = sse(yy[-1] - np.concatenate([[0.0], yy[:-1]]), yf[-1] - _shifted(yf), ff[-1] - _shifted(ff))
        return prefix, suffix, sse(yy[-1:], yf[-1:], ff[-1:])[0]

    def models(self, y: FloatArray, split: int | None) -> tuple[list[tuple[SegmentModel, ...]], FloatArray]:
        """Per side the fitted models of each segment (one without a split; fitted without the guard samples),
        and their prediction (n, 2)."""
        n, g = len(self.t), self.guard
        if split is None:
            segments = [(slice(0, n), slice(0, n))]
        else:
            segments = [(slice(0, split - g), slice(0, split)), (slice(split + g, n), slice(split, n))]
        out, prediction = [], np.zeros_like(y)
        for side in range(2):
            f, ys, models = self.features[side], y[:, side], []
            for seg, predicted in segments:
                b, c = ys[seg] @ f[seg], np.einsum("ij,ij->j", f[seg], f[seg])
                gain = np.divide(b, c, out=np.zeros_like(b), where=c > 1e-12)
                sse = ys[seg] @ ys[seg] - gain * b
                best = int(np.argmin(sse))
                cap = float(self.caps[side][best])
                models.append(SegmentModel(float(gain[best]), cap if np.isfinite(cap) else None))
                prediction[predicted, side] = gain[best] * f[predicted, best]
            out.append(tuple(models))
        return out, prediction

    def effect(self, side: int, before: SegmentModel, after: SegmentModel) -> float:
        caps = self.caps[side]

        def achieved(m: SegmentModel) -> FloatArray:
            column = len(caps) - 1 if m.cap is None else int(np.searchsorted(caps, m.cap))
            return m.gain * self.features[side][:, column]

        a, b = achieved(before), achieved(after)
        scale = float(np.sqrt(np.mean(a * a)))
        return float(np.sqrt(np.mean((b - a) ** 2)) / scale) if scale > 0 else 0.0


def _shifted(a: FloatArray) -> FloatArray:
    """``a`` moved down one row with a zero row on top: sums over [0, i) from sums over [0, i]."""
    return np.concatenate([np.zeros_like(a[:1]), a[:-1]])


def estimate_change_point(
    fit: Fit, origin: float, config: ChangePointConfig | None = None, seed: int = 0
) -> ChangePoint | None:
    """The change-point test of the fitted log (``estimate_degradation``'s fit); ``origin`` is the log time
    reported as 0. None where the log is too short to split (two ``min_segment`` stretches)."""
    config = config or ChangePointConfig()
    p = _Profile(fit, config)
    if len(p.splits) == 0:
        return None
    n = len(p.t)
    split_cost, whole = p.costs(p.y)
    best = int(np.argmin(split_cost))
    statistic = _ratio(n, whole, float(split_cost[best]))
    rng = np.random.default_rng(seed)
    blocks = _Blocks(n, max(1, round(config.block_seconds / fit.response.sample_step)))

    _, null_prediction = p.models(p.y, None)
    null_residual = p.y - null_prediction
    exceed = 0
    for _ in range(config.bootstrap):
        cost, whole_star = p.costs(null_prediction + null_residual[blocks.draw(rng)])
        exceed += _ratio(n, whole_star, float(cost.min())) >= statistic
    p_value = (1 + exceed) / (1 + config.bootstrap)

    split = int(p.splits[best])
    models, prediction = p.models(p.y, split)
    sides = tuple(
        SideChange(name, before, after, p.effect(s, before, after))
        for s, (name, (before, after)) in enumerate(zip(SIDES, models, strict=True))
    )
    detected = p_value <= config.significance and max(side.effect for side in sides) >= config.min_effect
    interval = _onset_interval(p, split_cost, best, prediction, blocks, config, rng) if detected else None
    if interval is not None:
        interval = (interval[0] - origin, interval[1] - origin)
    return ChangePoint(
        detected=bool(detected),
        onset=float(p.t[split] - origin),
        interval=interval,
        p_value=float(p_value),
        statistic=statistic,
        sides=sides,  # type: ignore[arg-type]
        origin=float(origin),
        searched=(float(p.t[p.splits[0]] - origin), float(p.t[p.splits[-1]] - origin)),
    )


def _onset_interval(
    p: _Profile,
    split_cost: FloatArray,
    best: int,
    prediction: FloatArray,
    blocks: _Blocks,
    config: ChangePointConfig,
    rng: np.random.Generator,
) -> tuple[float, float]:
    """The onsets the data cannot tell from the best one (log times): every split whose cost exceeds the best
    by no more than the 95th percentile of that excess in replicates with the change at the best split (the
    split model plus block-resampled residuals), each excess in units of its own residual variance."""
    n = len(p.t)
    residual = p.y - prediction
    excess = []
    for _ in range(config.bootstrap):
        cost, _ = p.costs(prediction + residual[blocks.draw(rng)])
        excess.append((cost[best] - cost.min()) / (cost.min() / n))
    threshold = float(np.percentile(excess, 95.0))
    inside = p.splits[(split_cost - split_cost[best]) / (split_cost[best] / n) <= threshold]
    return float(p.t[inside.min()]), float(p.t[inside.max()])


def _ratio(n: int, whole: float, split: float) -> float:
    """The Gaussian likelihood ratio statistic of a split model's SSE against the unsplit one's."""
    return float(n * np.log(max(whole, 1e-300) / max(split, 1e-300)))


class _Blocks:
    """Circular block bootstrap indices: ``n`` samples as consecutive runs of ``length`` from random starts."""

    def __init__(self, n: int, length: int) -> None:
        self.n, self.length = n, min(length, n)

    def draw(self, rng: np.random.Generator) -> np.ndarray:
        count = -(-self.n // self.length)
        starts = rng.integers(0, self.n, count)
        return ((starts[:, None] + np.arange(self.length)[None, :]) % self.n).ravel()[: self.n]
