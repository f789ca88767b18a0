"""The statistical tests behind every verdict of a study: confidence intervals and one-sided tests (SciPy).

A verdict of the reproduction report names its test and its tolerance; these are the tests.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

CONFIDENCE = 0.95
SIGNIFICANCE = 0.05  # one-sided tests


def _stats() -> Any:
    """scipy.stats, imported when a test runs: it takes most of a second, which every command would pay at start-up
    (the command line lists the studies, which import this module)."""
    from scipy import stats

    return stats


def wilson_interval(successes: int, trials: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a success rate; (0, 1) when there are no trials."""
    if trials == 0:
        return (0.0, 1.0)
    z = float(_stats().norm.ppf(0.5 + confidence / 2.0))
    rate = successes / trials
    centre = (rate + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(rate * (1 - rate) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return (max(0.0, centre - half), min(1.0, centre + half))


def mean_interval(values: Sequence[float], confidence: float = CONFIDENCE) -> tuple[float, float, float]:
    """(mean, low, high): the mean and its Student-t confidence interval; NaN bounds for fewer than two values."""
    array = np.asarray(values, dtype=float)
    if len(array) == 0:
        return (math.nan, math.nan, math.nan)
    mean = float(array.mean())
    if len(array) < 2:
        return (mean, math.nan, math.nan)
    half = float(_stats().t.ppf(0.5 + confidence / 2.0, len(array) - 1) * array.std(ddof=1) / math.sqrt(len(array)))
    return (mean, mean - half, mean + half)


def increasing_trend(x: Sequence[float], y: Sequence[float]) -> tuple[float, float]:
    """Spearman's rank correlation of y with x and the one-sided p-value that y increases with x."""
    if len(x) < 3:
        return (math.nan, 1.0)
    result = _stats().spearmanr(x, y, alternative="greater")
    return (float(result.statistic), float(result.pvalue))


def more_often(successes_a: int, trials_a: int, successes_b: int, trials_b: int) -> float:
    """One-sided p-value (Fisher's exact test) that group a succeeds more often than group b."""
    table = [[successes_a, trials_a - successes_a], [successes_b, trials_b - successes_b]]
    return float(_stats().fisher_exact(table, alternative="greater").pvalue)
