"""Summary statistics of an ensemble of replicas, built up chunk by chunk.

``Moments`` keeps, per epoch, the count, mean and sum of squared deviations of a metric and
merges chunks with Chan et al.'s parallel update (numerically stable, no sum of squares). The
Student t quantile is computed here (exact t distribution function for integer degrees of
freedom, inverted by bisection), so that pwdsim needs no scipy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

#: Two-sided coverage of the confidence intervals reported.
CONFIDENCE = 0.95

#: Bisection steps of ``t_quantile``: each halves the bracket, 200 reach float resolution.
_BISECTION_STEPS = 200


def t_cdf(t: float, df: int) -> float:
    """P(T <= t) for Student's t with integer ``df >= 1`` degrees of freedom, exactly.

    Uses the finite series of Abramowitz & Stegun 26.7.3-4 in ``theta = atan(t / sqrt(df))``:
    for odd ``df`` ``A = (2/pi) (theta + sin(theta) (cos(theta) + 2/3 cos^3 + ...))``, for even
    ``df`` ``A = sin(theta) (1 + 1/2 cos^2 + 3/8 cos^4 + ...)``, with ``df // 2`` terms of
    ratio ``k / (k + 1) cos^2``; then ``P = (1 + sign(t) A) / 2``.
    """
    if df < 1 or int(df) != df:
        raise ValueError(f"df must be a positive integer, not {df!r}")
    df = int(df)
    theta = math.atan(abs(t) / math.sqrt(df))
    c2 = math.cos(theta) ** 2
    s = math.sin(theta)
    if df % 2 == 1:
        n_terms = (df - 1) // 2  # cos, cos^3, ..., cos^(df-2)
        first = math.cos(theta)
        ratios = (2 * np.arange(1, n_terms) / (2 * np.arange(1, n_terms) + 1)) * c2
        series = first * _sum_of_products(ratios) if n_terms else 0.0
        a = 2 / math.pi * (theta + s * series)
    else:
        n_terms = df // 2  # 1, cos^2 / 2, ..., up to cos^(df-2)
        ratios = ((2 * np.arange(1, n_terms) - 1) / (2 * np.arange(1, n_terms))) * c2
        a = s * _sum_of_products(ratios)
    a = min(a, 1.0)
    return 0.5 + math.copysign(a, t) / 2


def _sum_of_products(ratios: np.ndarray) -> float:
    """``1 + r0 + r0 r1 + r0 r1 r2 + ...`` for ``ratios`` (n,), all in [0, 1)."""
    return float(1.0 + np.cumprod(ratios).sum()) if ratios.size else 1.0


@lru_cache(maxsize=256)
def t_quantile(p: float, df: int) -> float:
    """The ``p`` quantile of Student's t with integer ``df`` degrees of freedom, by bisection
    of ``t_cdf``. ``p`` in (0, 1)."""
    if not 0 < p < 1:
        raise ValueError(f"p must be in (0, 1), not {p!r}")
    if p < 0.5:
        return -t_quantile(1 - p, df)
    lo, hi = 0.0, 1.0
    while t_cdf(hi, df) < p:
        lo, hi = hi, 2 * hi
    for _ in range(_BISECTION_STEPS):
        mid = (lo + hi) / 2
        if mid in (lo, hi):
            break
        if t_cdf(mid, df) < p:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2


@dataclass
class Moments:
    """Running count, mean and sum of squared deviations (m2) of per-epoch values.

    ``mean`` and ``m2``: (E,). Start empty with ``Moments.empty(E)``, add chunks with
    ``add(values)``, values (n, E).
    """

    count: int
    mean: np.ndarray
    m2: np.ndarray

    @classmethod
    def empty(cls, epochs: int) -> Moments:
        return cls(0, np.zeros(epochs), np.zeros(epochs))

    @classmethod
    def of(cls, values: np.ndarray) -> Moments:
        """The moments of one chunk, values (n, E), by two passes."""
        mean = values.mean(axis=0)
        return cls(values.shape[0], mean, ((values - mean) ** 2).sum(axis=0))

    def merge(self, other: Moments) -> Moments:
        """The moments of both (Chan, Golub & LeVeque's pairwise update)."""
        n = self.count + other.count
        if other.count == 0:
            return self
        if self.count == 0:
            return other
        delta = other.mean - self.mean
        mean = self.mean + delta * (other.count / n)
        m2 = self.m2 + other.m2 + delta**2 * (self.count * other.count / n)
        return Moments(n, mean, m2)

    def add(self, values: np.ndarray) -> Moments:
        return self.merge(Moments.of(values))

    def curve(self) -> Curve:
        """Mean and Student-t confidence interval (``CONFIDENCE``) per epoch. With one replica
        the interval is undefined and ``low`` and ``high`` are NaN."""
        if self.count < 2:
            nan = np.full_like(self.mean, np.nan)
            return Curve(self.mean.copy(), nan, nan.copy())
        sd = np.sqrt(self.m2 / (self.count - 1))
        half = t_quantile(1 - (1 - CONFIDENCE) / 2, self.count - 1) * sd / math.sqrt(self.count)
        return Curve(self.mean.copy(), self.mean - half, self.mean + half)


@dataclass(frozen=True, eq=False)
class Curve:
    """A metric per epoch over replicas: ``mean``, ``low`` and ``high`` (the confidence
    interval's ends), each (E,)."""

    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray


def mean_interval(values: np.ndarray) -> Curve:
    """The mean and confidence interval of ``values`` (n, E) over the first axis."""
    return Moments.of(np.asarray(values, dtype=np.float64)).curve()
