"""Boxplot statistics the way R's `boxplot.stats` computes them.

R's boxplot draws the box between Tukey's hinges (`fivenum`), not between the
type-7 quantiles `numpy.percentile` gives, so the hinges are implemented here
to keep figures and the report's outlier counts identical to the R original.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

COEF = 1.5
"""Whisker reach in IQRs (section 5.2.1: the 1.5 x IQR criterion)."""


@dataclass(frozen=True)
class BoxStats:
    """One box: Tukey hinges, whisker ends, outliers and the number of values."""

    lower_whisker: float
    lower_hinge: float
    median: float
    upper_hinge: float
    upper_whisker: float
    outliers: tuple[float, ...]
    n: int

    @property
    def iqr(self) -> float:
        """Spread between the hinges (R's `boxplot.stats` uses the hinge spread)."""
        return self.upper_hinge - self.lower_hinge


def fivenum(values: ArrayLike) -> tuple[float, float, float, float, float]:
    """Tukey's five-number summary, a port of R's `stats::fivenum` (NaNs dropped)."""
    x = np.sort(_finite(values))
    n = x.size
    if n == 0:
        raise ValueError("fivenum needs at least one finite value")
    n4 = math.floor((n + 3) / 2) / 2
    # 1-based depths as in R; each is averaged between floor and ceiling.
    depths = (1.0, n4, (n + 1) / 2, n + 1 - n4, float(n))
    out = [0.5 * (x[math.floor(d) - 1] + x[math.ceil(d) - 1]) for d in depths]
    return (float(out[0]), float(out[1]), float(out[2]), float(out[3]), float(out[4]))


def boxplot_stats(values: ArrayLike, coef: float = COEF) -> BoxStats:
    """Box, whiskers and outliers of `values` as R's `boxplot.stats(x, coef)`.

    Outliers are values more than `coef` hinge-spreads below the lower hinge or
    above the upper hinge; whiskers end at the most extreme non-outlying values.
    """
    x = _finite(values)
    _, lo, med, hi, _ = fivenum(x)
    reach = coef * (hi - lo)
    out_mask = (x < lo - reach) | (x > hi + reach)
    inside = x[~out_mask]
    return BoxStats(
        lower_whisker=float(inside.min()),
        lower_hinge=lo,
        median=med,
        upper_hinge=hi,
        upper_whisker=float(inside.max()),
        outliers=tuple(float(v) for v in x[out_mask]),
        n=int(x.size),
    )


def _finite(values: ArrayLike | Sequence[float]) -> np.ndarray:
    x: np.ndarray = np.asarray(values, dtype=float).ravel()
    finite: np.ndarray = x[np.isfinite(x)]
    return finite
