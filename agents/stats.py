"""Summary statistics of a metric over episodes: mean and 95 % confidence interval."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["MetricSummary", "format_value"]


@dataclass(frozen=True)
class MetricSummary:
    """Mean and 95 % confidence interval (Student t) of one metric over the episodes.

    Attributes:
        n: episodes.
        mean: their mean.
        std: sample standard deviation (NaN for n = 1).
        half_width: the interval's half-width (NaN for n = 1: undefined).
    """

    n: int
    mean: float
    std: float
    half_width: float

    @property
    def low(self) -> float:
        """Lower end of the interval."""
        return self.mean - self.half_width

    @property
    def high(self) -> float:
        """Upper end of the interval."""
        return self.mean + self.half_width

    @classmethod
    def of(cls, values: Sequence[float]) -> MetricSummary:
        """Summary of the values."""
        from scipy import stats  # noqa: PLC0415

        x = np.asarray(values, dtype=np.float64)
        n = x.size
        mean = float(np.mean(x))
        if n < 2:
            return cls(n, mean, math.nan, math.nan)
        std = 0.0 if np.all(x == x[0]) else float(np.std(x, ddof=1))  # no rounding noise
        half = float(stats.t.ppf(0.975, n - 1) * std / math.sqrt(n))
        return cls(n, mean, std, half)

    def text(self, fmt: str = "{:.3g}") -> str:
        """``mean ± half-width``, or ``mean (n=1, no CI)`` where the interval is undefined."""
        if self.n < 2 or not math.isfinite(self.half_width):
            return f"{fmt.format(self.mean)} (n={self.n}, no CI)"
        return f"{fmt.format(self.mean)} ± {fmt.format(self.half_width)}"


def format_value(value: float) -> str:
    """A number with about four significant digits (``–`` for NaN / inf)."""
    if not math.isfinite(value):
        return "–"
    if value == 0.0:
        return "0"
    mag = abs(value)
    if mag >= 1e6 or mag < 1e-3:
        return f"{value:.3e}"
    return f"{value:.{max(0, 3 - math.floor(math.log10(mag)))}f}"
