"""The statistics the benchmark reports: success rates with Wilson intervals and exact paired tests.

A success rate over n runs gets the Wilson score 95% interval (``scipy.stats.binomtest``'s), which keeps its
coverage at small n and at rates of 0 or 1, where the normal approximation collapses. Two arms run on the same
scenarios are compared pairwise with McNemar's exact test: only the scenarios where exactly one of them
succeeded carry information, and under "no difference" each such scenario is a fair coin.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

from scipy.stats import binomtest

CONFIDENCE = 0.95


@dataclass(frozen=True)
class Rate:
    successes: int
    runs: int
    low: float
    high: float
    """The Wilson interval's ends."""

    @property
    def rate(self) -> float:
        return self.successes / self.runs if self.runs else float("nan")

    def to_dict(self) -> dict[str, float]:
        return {**asdict(self), "rate": self.rate}

    def describe(self) -> str:
        if not self.runs:
            return "-"
        return f"{self.successes}/{self.runs} ({100 * self.rate:.0f}%, {100 * self.low:.0f} to {100 * self.high:.0f})"


def success_rate(outcomes: Sequence[bool]) -> Rate:
    """The share of successes and its Wilson 95% interval (0 to 1 when there are no runs)."""
    k, n = int(sum(outcomes)), len(outcomes)
    if n == 0:
        return Rate(0, 0, 0.0, 1.0)
    ci = binomtest(k, n).proportion_ci(confidence_level=CONFIDENCE, method="wilson")
    return Rate(k, n, float(ci.low), float(ci.high))


@dataclass(frozen=True)
class Paired:
    """Two arms on the same scenarios: how often only the first, only the second, both or neither succeeded."""

    only_first: int
    only_second: int
    both: int
    neither: int
    p_value: float
    """McNemar's exact test, two-sided (1.0 when no scenario tells them apart)."""

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def mcnemar(first: Sequence[bool], second: Sequence[bool]) -> Paired:
    """McNemar's exact test on paired outcomes (the same scenarios, in the same order)."""
    if len(first) != len(second):
        raise ValueError("paired outcomes must be of the same scenarios")
    pairs = list(zip(first, second, strict=True))
    b = sum(1 for x, y in pairs if x and not y)
    c = sum(1 for x, y in pairs if y and not x)
    both = sum(1 for x, y in pairs if x and y)
    p = float(binomtest(b, b + c, 0.5).pvalue) if b + c else 1.0
    return Paired(b, c, both, len(pairs) - b - c - both, p)
