"""The terminal sparkline beside each metric of ``pwdsim train``: plain text, so these tests
need no matplotlib and run without the plot extra."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from pwdsim.report.runs import SPARK_BARS, SPARK_WIDTH, sparkline


def test_a_rising_curve_rises_from_the_lowest_bar_to_the_highest():
    line = sparkline(np.linspace(0.0, 1.0, 100))
    assert len(line) == SPARK_WIDTH
    assert line[0] == SPARK_BARS[0] and line[-1] == SPARK_BARS[-1]
    assert [SPARK_BARS.index(c) for c in line] == sorted(SPARK_BARS.index(c) for c in line)


def test_a_short_curve_gets_one_bar_per_epoch_and_a_flat_one_the_middle_bar():
    assert len(sparkline(np.arange(5.0))) == 5
    assert set(sparkline(np.full(40, 2.5))) == {SPARK_BARS[(len(SPARK_BARS) - 1) // 2]}
    assert sparkline(np.array([])) == "" and sparkline(np.full(3, np.nan)) == ""


@hsettings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(5, 300))
def test_a_curve_wandering_inside_its_interval_draws_nearly_flat(seed, epochs):
    """Noise within the curve's own 95% interval spans at most half the bars' range.

    The scale spans at least ``SPARK_NOISE_SPAN`` = 2 interval widths w. Values uniform in a
    band of width w (inside the interval) keep every bin mean within that band, so the
    drawn range is at most w / 2w = half the scale: at most 4 of the 7 steps, after rounding.
    """
    rng = np.random.default_rng(seed)
    width = 0.2
    mean = 1.0 + rng.uniform(-width / 2, width / 2, epochs)
    line = sparkline(mean, mean - width / 2, mean + width / 2)
    levels = [SPARK_BARS.index(c) for c in line]
    assert max(levels) - min(levels) <= 4


def test_train_shows_a_sparkline_beside_each_metric(run):
    result = run("train", "unimpaired", "-e", "high", "--seeds", "3", "--epochs", "30",
                 "--episodes-per-epoch", "20", "--quiet")
    assert result.exit_code == 0
    assert "epochs 1-30" in result.stdout
    row = next(line for line in result.stdout.splitlines() if "average return" in line)
    assert sum(c in SPARK_BARS for c in row) == 20
