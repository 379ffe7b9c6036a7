"""95 % intervals: Wilson for a fraction, bootstrap for a mean or a median."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["wilson_interval", "bootstrap_mean_interval", "bootstrap_median_interval"]

_Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile


def wilson_interval(successes: int, n: int, z: float = _Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial fraction (95 % by default).

    Examples
    --------
    >>> lo, hi = wilson_interval(18, 20)
    >>> round(lo, 4), round(hi, 4)
    (0.699, 0.9721)
    >>> wilson_interval(0, 0)
    (nan, nan)
    """
    if n <= 0:
        return math.nan, math.nan
    p = successes / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def bootstrap_mean_interval(x, seed: int = 0, n_resamples: int = 2000,
                            confidence: float = 0.95) -> tuple[float, float]:
    """Bootstrap (BCa, :func:`scipy.stats.bootstrap`) interval of the mean of the finite ``x``.

    Fewer than two finite values, or all equal, give a degenerate interval.

    Examples
    --------
    >>> lo, hi = bootstrap_mean_interval([1.0, 2.0, 3.0, 4.0, 5.0], seed=1)
    >>> 1.0 < lo < 3.0 < hi < 5.0
    True
    """
    a = np.asarray(x, float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return math.nan, math.nan
    if a.size < 2 or np.all(a == a[0]):
        m = float(a.mean())
        return m, m
    from scipy.stats import bootstrap

    res = bootstrap((a,), np.mean, n_resamples=n_resamples, confidence_level=confidence,
                    method="BCa", rng=np.random.default_rng(seed))
    lo, hi = res.confidence_interval
    return float(lo), float(hi)


def bootstrap_median_interval(x, seed: int = 0, n_resamples: int = 2000,
                              confidence: float = 0.95) -> tuple[float, float]:
    """Bootstrap (percentile, :func:`scipy.stats.bootstrap`) interval of the median of the
    finite ``x``.

    The percentile method, not BCa: the median's jackknife, on which BCa's
    acceleration rests, is degenerate for small samples with ties. Fewer than two
    finite values, or all equal, give a degenerate interval.

    Examples
    --------
    >>> lo, hi = bootstrap_median_interval([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], seed=1)
    >>> 1.0 <= lo <= 4.0 <= hi <= 7.0
    True
    """
    a = np.asarray(x, float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return math.nan, math.nan
    if a.size < 2 or np.all(a == a[0]):
        m = float(np.median(a))
        return m, m
    from scipy.stats import bootstrap

    res = bootstrap((a,), np.median, n_resamples=n_resamples, confidence_level=confidence,
                    method="percentile", rng=np.random.default_rng(seed))
    lo, hi = res.confidence_interval
    return float(lo), float(hi)
