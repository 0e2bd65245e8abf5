"""Confidence intervals and high-confidence lower bounds of a mean of i.i.d. sessions.

- ``normal_interval``: mean +- z sd / sqrt(N), the central limit theorem's two-sided interval
  (approximate; good when the weights are tame, poor when a few sessions carry the weight);
- ``bernstein_lower``: the empirical Bernstein bound (Maurer and Pontil 2009, theorem 4): for
  i.i.d. values in a known range [low, high] of width R, with probability at least 1 - delta,
  ``mean - sqrt(2 V ln(2/delta) / N) - 7 R ln(2/delta) / (3 (N - 1))`` is below the true
  mean, V the unbiased sample variance. No normality is assumed; the range must be known
  before seeing the data;
- ``truncated_lower``: Thomas, Theocharous and Ghavamzadeh (2015)'s device for values with a
  known floor and no useful ceiling (importance-weighted returns): ``min(X, c) <= X``, so a
  lower bound of the truncated mean is one of the mean, and ``min(X, c)`` has the known range
  [floor, c]. The thresholds ``c`` are a grid fixed before the data (``floor + scale 2^j``,
  j = 0..K-1, K from the largest weight the policies allow), each bound at delta / K (the
  union bound), and the best is kept: valid for the whole grid, no data split needed.
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np


def normal_interval(x: np.ndarray, level: float = 0.95, centre: float | None = None,
                    sd: float | None = None) -> tuple[float, float]:
    """(low, high): ``centre`` (default the mean of ``x`` (N,)) +- z sd / sqrt(N), ``sd``
    default the sample sd of ``x``."""
    n = len(x)
    centre = float(np.mean(x)) if centre is None else centre
    sd = float(np.std(x, ddof=1)) if sd is None else sd
    z = NormalDist().inv_cdf(0.5 + level / 2)
    half = z * sd / math.sqrt(n)
    return centre - half, centre + half


def bernstein_lower(x: np.ndarray, width: float, delta: float) -> float:
    """Maurer and Pontil's empirical Bernstein lower bound of the mean of ``x`` (N,), whose
    values lie in a known range of ``width``. -inf for N < 2."""
    n = len(x)
    if n < 2:
        return -math.inf
    log_term = math.log(2.0 / delta)
    variance = float(np.var(x, ddof=1))
    return (float(np.mean(x)) - math.sqrt(2.0 * variance * log_term / n)
            - 7.0 * width * log_term / (3.0 * (n - 1)))


def grid_size(max_ratio: float) -> int:
    """K, the thresholds of ``truncated_lower``: enough doublings of ``scale`` to reach the
    largest value the weights allow (``max_ratio`` times ``scale``), at most 64."""
    if not math.isfinite(max_ratio) or max_ratio <= 1:
        return 1 if math.isfinite(max_ratio) else 64
    return min(64, int(math.ceil(math.log2(max_ratio))) + 1)


def truncated_lower(x: np.ndarray, floor: float, scale: float, delta: float,
                    thresholds: int) -> tuple[float, float]:
    """A (1 - delta) lower bound of the mean of ``x`` (N,), every value at least ``floor``:
    the best of the empirical Bernstein bounds of ``min(x, floor + scale 2^j)``, j <
    ``thresholds``, each at delta / thresholds. Returns (bound, the threshold used)."""
    y = np.asarray(x, dtype=float) - floor
    best, best_c = -math.inf, math.nan
    for j in range(thresholds):
        c = scale * 2.0**j
        bound = bernstein_lower(np.minimum(y, c), c, delta / thresholds)
        if bound > best:
            best, best_c = bound, c
        if c >= y.max(initial=0.0):
            break  # larger thresholds truncate nothing and widen the range
    return floor + best, floor + best_c


def bootstrap_lower(x: np.ndarray, delta: float, resamples: int, rng: np.random.Generator,
                    chunk: int = 100) -> float:
    """The percentile bootstrap's (1 - delta) lower bound of the mean of ``x`` (N,): the
    delta quantile of ``resamples`` means of N draws with replacement. Assumes the sample
    mean's distribution is near its bootstrap distribution, which fails where a few sessions
    carry the weight (it then over-claims); drawn from ``rng``, in chunks of resamples."""
    n = len(x)
    means = []
    for begin in range(0, resamples, chunk):
        k = min(chunk, resamples - begin)
        idx = rng.integers(n, size=(k, n))
        means.append(x[idx].mean(axis=1))
    return float(np.quantile(np.concatenate(means), delta))
