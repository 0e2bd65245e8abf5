"""Ensemble statistics: the t quantile against scipy, chunked moments against numpy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st
from scipy import stats

from pwdsim.sim.engine.metrics import convergence_epoch, wilson_interval
from pwdsim.sim.stats import CONFIDENCE, Moments, mean_interval, t_cdf, t_quantile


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


@pytest.mark.parametrize("n", [2, 3, 5, 30, 1000])
def test_curve_intervals_are_scipys_t_intervals(n):
    """Built chunk by chunk, each epoch's interval is scipy's Student t interval at
    ``CONFIDENCE`` with n - 1 degrees of freedom around the mean, of scale sd / sqrt(n)."""
    values = np.random.default_rng(n).lognormal(size=(n, 4)) * [1, 10, 1e-3, 1e3]
    moments = Moments.empty(4)
    for start in range(0, n, 7):
        moments = moments.add(values[start : start + 7])
    curve = moments.curve()
    low, high = stats.t.interval(CONFIDENCE, n - 1, loc=values.mean(axis=0),
                                 scale=stats.sem(values, axis=0))
    np.testing.assert_allclose(curve.low, low, rtol=1e-10)
    np.testing.assert_allclose(curve.high, high, rtol=1e-10)
    assert CONFIDENCE == 0.95


@pytest.mark.parametrize("confidence", [0.8, 0.95, 0.99])
@pytest.mark.parametrize("n", [1, 2, 9, 50, 333, 10_000])
def test_wilson_interval_is_scipys_at_every_count(n, confidence):
    """Against scipy's Wilson score interval (``binomtest(k, n).proportion_ci``) at 0 and n
    successes and at shares near 1%, 10%, 50% and 97%, at three confidence levels."""
    counts = sorted({0, 1, n - 1, n, *(round(p * n) for p in (0.01, 0.1, 0.5, 0.97))})
    z = stats.norm.ppf(1 - (1 - confidence) / 2)
    low, high = wilson_interval(np.array(counts), n, z)
    for k, lo, hi in zip(counts, low, high):
        expected = stats.binomtest(k, n).proportion_ci(confidence, method="wilson")
        assert (lo, hi) == pytest.approx((expected.low, expected.high), rel=1e-12, abs=1e-15), k
    assert low[0] == 0.0 and high[-1] == 1.0, "0 and n successes reach the ends exactly"


def test_a_runs_intervals_are_scipys():
    """A run's curves, from its replicas' values: every metric's interval is scipy's t
    interval, and the correct-policy share's is scipy's 95% Wilson interval of its count."""
    import pwdsim
    from pwdsim.sim.experiment import METRICS, train
    from pwdsim.sim.settings import Settings

    n = 40
    settings = Settings(seeds=n, epochs=8, episodes_per_epoch=15)
    level = train(pwdsim.load_profile("moderate"), settings, "high", keep_curves=True,
                  chunk_size=16).levels[0]
    spread = 0
    for metric in METRICS:
        if metric == "correct_policy":
            continue
        values, curve = level.per_replica[metric], level.curves[metric]
        sem = stats.sem(values, axis=0)
        varies = sem > 0  # an epoch where every replica agrees (V(Question) before any update)
        spread += int(varies.sum())
        low, high = stats.t.interval(0.95, n - 1, loc=values.mean(axis=0)[varies],
                                     scale=sem[varies])
        np.testing.assert_allclose(curve.low[varies], low, rtol=1e-9)
        np.testing.assert_allclose(curve.high[varies], high, rtol=1e-9)
        np.testing.assert_array_equal(curve.low[~varies], curve.high[~varies])
    assert spread >= 4 * settings.epochs - 1
    share = level.curves["correct_policy"]
    counts = level.per_replica["correct_policy"].sum(axis=0).astype(int)
    assert ((0 < counts) & (counts < n)).any(), "a share strictly between 0 and 1 is checked"
    np.testing.assert_array_equal(share.mean, counts / n)
    for k, lo, hi in zip(counts, share.low, share.high):
        expected = stats.binomtest(int(k), n).proportion_ci(0.95, method="wilson")
        assert (lo, hi) == pytest.approx((expected.low, expected.high), rel=1e-12, abs=1e-15), k


def test_one_replica_has_no_interval():
    curve = mean_interval(np.ones((1, 4)))
    assert (curve.mean == 1).all() and np.isnan(curve.low).all() and np.isnan(curve.high).all()


def test_convergence_epoch():
    greedy = np.array([[3, 3, 3, 3], [1, 2, 2, 2], [1, 2, 1, 1], [1, 1, 1, 2]])
    assert convergence_epoch(greedy).tolist() == [1, 2, 3, 4]


def test_merging_nothing_changes_nothing():
    """An empty chunk merged either way leaves the moments as they were (a survivor of the
    mutation check: no caller merges an empty chunk today)."""
    m = Moments.of(np.array([[1.0, 2.0], [3.0, 5.0]]))
    for merged in (m.merge(Moments.empty(2)), Moments.empty(2).merge(m)):
        assert merged.count == 2
        assert merged.mean.tolist() == [2.0, 3.5] and merged.m2.tolist() == [2.0, 4.5]
