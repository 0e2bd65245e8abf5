"""Ensemble statistics: the t quantile against scipy, chunked moments against numpy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st
from scipy import stats

from pwdsim.sim.metrics import convergence_epoch
from pwdsim.sim.stats import Moments, mean_interval, t_cdf, t_quantile


@pytest.mark.parametrize("df", [1, 2, 3, 4, 5, 7, 10, 29, 30, 99, 100, 999, 10_000, 99_999])
@pytest.mark.parametrize("p", [0.6, 0.9, 0.975, 0.995, 0.025])
def test_t_quantile_matches_scipy(df, p):
    assert t_quantile(p, df) == pytest.approx(stats.t.ppf(p, df), rel=1e-11, abs=1e-12)


@pytest.mark.parametrize("df", [1, 2, 3, 6, 11, 50])
@pytest.mark.parametrize("t", [-30.0, -2.0, -0.3, 0.0, 0.7, 2.5, 40.0])
def test_t_cdf_matches_scipy(df, t):
    assert t_cdf(t, df) == pytest.approx(stats.t.cdf(t, df), rel=1e-12, abs=1e-15)


def test_t_quantile_rejects_bad_arguments():
    with pytest.raises(ValueError):
        t_quantile(1.0, 3)
    with pytest.raises(ValueError):
        t_cdf(1.0, 0)


@hsettings(max_examples=50, deadline=None)
@given(
    st.integers(2, 60),
    st.lists(st.integers(1, 20), min_size=1, max_size=8),
    st.integers(0, 2**32),
    st.floats(-1e6, 1e6),
)
def test_chunked_moments_match_numpy(epochs, sizes, seed, offset):
    """Merging chunks in any sizes gives numpy's mean and variance of all rows."""
    values = offset + np.random.default_rng(seed).normal(size=(sum(sizes), epochs))
    moments = Moments.empty(epochs)
    start = 0
    for size in sizes:
        moments = moments.add(values[start : start + size])
        start += size
    assert moments.count == values.shape[0]
    np.testing.assert_allclose(moments.mean, values.mean(axis=0), rtol=1e-12, atol=1e-9)
    if values.shape[0] > 1:
        np.testing.assert_allclose(
            moments.m2 / (values.shape[0] - 1), values.var(axis=0, ddof=1), rtol=1e-9, atol=1e-9
        )


def test_interval_is_student_t():
    values = np.random.default_rng(1).normal(size=(12, 3))
    curve = mean_interval(values)
    half = stats.t.ppf(0.975, 11) * values.std(axis=0, ddof=1) / np.sqrt(12)
    np.testing.assert_allclose(curve.high - curve.mean, half, rtol=1e-10)
    np.testing.assert_allclose(curve.mean - curve.low, half, rtol=1e-10)


def test_one_replica_has_no_interval():
    curve = mean_interval(np.ones((1, 4)))
    assert (curve.mean == 1).all() and np.isnan(curve.low).all() and np.isnan(curve.high).all()


def test_convergence_epoch():
    greedy = np.array([[3, 3, 3, 3], [1, 2, 2, 2], [1, 2, 1, 1], [1, 1, 1, 2]])
    assert convergence_epoch(greedy).tolist() == [1, 2, 3, 4]
