"""Small statistics for benchmark summaries: Wilson intervals, quartiles, mean ± sd.

Kept here (numpy only, no scipy) so that the report, the `bench-plan` table and the plots
all compute the same numbers the same way.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

Z95 = 1.959964
"""Two-sided 95 % standard-normal quantile."""


def wilson_interval(successes: int, runs: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion `successes / runs`.

    Unlike the normal (Wald) interval it stays inside [0, 1] and is not degenerate at
    0 or `runs` successes, which is common in benchmarks (a method solving all or none).
    `runs == 0` carries no information: the interval is the whole range (0, 1).
    """
    if runs < 0 or not 0 <= successes <= runs:
        raise ValueError(f"need 0 <= successes <= runs, got {successes} of {runs}")
    if runs == 0:
        return 0.0, 1.0
    p = successes / runs
    z2n = z * z / runs
    centre = (p + z2n / 2) / (1 + z2n)
    half = z / (1 + z2n) * math.sqrt(p * (1 - p) / runs + z2n / (4 * runs))
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == runs else min(1.0, centre + half)
    return low, high


@dataclass(frozen=True)
class Quartiles:
    """Median and interquartile range of a sample (nan when the sample is empty)."""

    n: int
    median: float
    q1: float
    q3: float


@dataclass(frozen=True)
class MeanSd:
    """Mean and sample standard deviation (ddof = 1).

    The sd of a single sample is nan, not 0: one run says nothing about the spread, and
    0 would look like a perfectly repeatable method.  The mean of an empty sample is nan.
    """

    n: int
    mean: float
    sd: float


def _finite(values: Iterable[float | None]) -> np.ndarray:
    arr = np.array([v for v in values if v is not None], dtype=float)
    return arr[np.isfinite(arr)]


def quartiles(values: Iterable[float | None]) -> Quartiles:
    """Median, first and third quartile (linear interpolation); None and nan are dropped."""
    arr = _finite(values)
    if arr.size == 0:
        return Quartiles(0, math.nan, math.nan, math.nan)
    q1, med, q3 = np.percentile(arr, [25.0, 50.0, 75.0])
    return Quartiles(int(arr.size), float(med), float(q1), float(q3))


def mean_sd(values: Iterable[float | None]) -> MeanSd:
    """Mean and sample sd; None and nan are dropped (see `MeanSd` for n = 0 and n = 1)."""
    arr = _finite(values)
    if arr.size == 0:
        return MeanSd(0, math.nan, math.nan)
    sd = float(np.std(arr, ddof=1)) if arr.size > 1 else math.nan
    return MeanSd(int(arr.size), float(np.mean(arr)), sd)
