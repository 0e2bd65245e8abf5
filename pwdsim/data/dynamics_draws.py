"""Dynamics rows drawn inside their ranges: uniform on the rows that sum to 1.

A session profile's dynamics row (the next engagement after one outcome, docs/sessions.md) may
give ranges (``high: 0.8..0.95``), as a response row does. The rows a set of ranges allows are
the points of ``lo <= x <= hi, sum(x) = 1`` for each row, independently of the other rows (no
rule compares two rows). Each row is drawn uniformly on that set (uniform for the surface
measure of the plane ``sum(x) = 1``), which is the law of its other coordinates drawn uniformly
on their projection with the dropped coordinate the rest, since the projection is linear.

So each ranged row becomes, in its coordinates but one (the widest, which keeps rejection's
acceptance high), a box and two inequalities ``lo_d <= 1 - sum(x) <= hi_d``: a
``pwdsim.profiles.ranges.Polytope``, sampled by ``pwdsim.data.uncertain.uniform_points`` (the
same rejection or hit-and-run the responses' ranges use). The ranges are first cut to what the
sum allows (``low_i >= 1 - sum of the other highs``, ``high_i <= 1 - sum of the other lows``,
each coordinate's exact range on the set), so a row pinned to a point is fixed, not sampled.

Shapes: N draws, R ranged rows, L_r levels written in row r.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pwdsim.data.uncertain import uniform_points
from pwdsim.profiles.ranges import Polytope
from pwdsim.vocab import DIFFICULTIES, ENGAGEMENT_LEVELS

#: A cut range narrower than this is a point.
PINNED = 1e-12
#: The outcome rows of each level, as the format names them.
OUTCOMES = ("no_follow_up", "relevant", "irrelevant", "none")


@dataclass(frozen=True, eq=False)
class DynamicsDraws:
    """N draws of a profile's ranged dynamics rows.

    ``rows``: (level, outcome, difficulty or None) of each ranged row; ``levels``: the levels
    each row writes; ``values``: per row, (N, L_r) the drawn probabilities (each sums to 1);
    ``sampler``: how they were drawn, in words ("" when no row has a range)."""

    rows: tuple[tuple[str, str, str | None], ...]
    levels: tuple[tuple[str, ...], ...]
    values: tuple[np.ndarray, ...]
    sampler: str

    def draw(self, k: int) -> dict[tuple[str, str, str | None], dict[str, float]]:
        """Draw ``k``'s rows: (level, outcome, difficulty) -> {next level: probability}."""
        return {row: dict(zip(levels, (float(v) for v in values[k]), strict=True))
                for row, levels, values in zip(self.rows, self.levels, self.values, strict=True)}


def ranged_rows(profile: Any) -> list[tuple[tuple[str, str, str | None], Any]]:
    """Every dynamics row of ``profile`` with a range, as ((level, outcome, difficulty), the
    row's ``RangeDistribution``), in the file's order of levels, outcomes and difficulties."""
    dynamics = getattr(profile, "dynamics", None)
    if dynamics is None:
        return []
    found = []
    for level in ENGAGEMENT_LEVELS:
        rows = getattr(dynamics.engagement, level)
        if rows is None:
            continue
        for outcome in OUTCOMES:
            row = getattr(rows, outcome)
            forms = ([(None, row)] if row.easy is None else
                     [(d, getattr(row, d)) for d in DIFFICULTIES])
            found += [((level, outcome, d), dist) for d, dist in forms
                      if any(r.width > 0 for r in dist.ranges().values())]
    return found


def has_dynamics_ranges(profile: Any) -> bool:
    """Whether any dynamics row of ``profile`` gives a range of width above 0."""
    return bool(ranged_rows(profile))


def _cut(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each coordinate's exact range on ``lo <= x <= hi, sum(x) = 1`` (L,)."""
    lo_sum, hi_sum = lo.sum(), hi.sum()
    return np.maximum(lo, 1.0 - (hi_sum - hi)), np.minimum(hi, 1.0 - (lo_sum - lo))


def row_polytope(lo: np.ndarray, hi: np.ndarray) -> tuple[int, Polytope]:
    """One row's set in its coordinates but one: the dropped coordinate's index, and the
    ``Polytope`` of the others (L - 1 coordinates): their cut box and ``lo_d <= 1 - sum <=
    hi_d`` on the dropped one ``d``."""
    lo, hi = _cut(lo, hi)
    hi = np.where(hi - lo < PINNED, lo, hi)
    d = int(np.argmax(hi - lo))
    keep = np.arange(lo.size) != d
    ones = np.ones((1, int(keep.sum())))
    return d, Polytope((), lo[keep], hi[keep], np.vstack([ones, -ones]),
                       np.array([1.0 - lo[d], hi[d] - 1.0]))


def draw_dynamics(profile: Any, n: int, rng: np.random.Generator) -> DynamicsDraws:
    """``n`` draws of every ranged dynamics row of ``profile``, each uniform on its set (see
    the module), all rows in one polytope (one sampler, one generator)."""
    found = ranged_rows(profile)
    if not found:
        return DynamicsDraws((), (), (), "")
    parts, levels = [], []
    for _, dist in found:
        ranges = dist.ranges()
        levels.append(tuple(ranges))
        lo = np.array([float(r.low) for r in ranges.values()])
        hi = np.array([float(r.high) for r in ranges.values()])
        parts.append(row_polytope(lo, hi))
    sizes = [p.lo.size for _, p in parts]
    lo = np.concatenate([p.lo for _, p in parts])
    hi = np.concatenate([p.hi for _, p in parts])
    a = np.zeros((2 * len(parts), lo.size))
    start = 0
    for r, size in enumerate(sizes):
        a[2 * r:2 * r + 2, start:start + size] = parts[r][1].a
        start += size
    whole = Polytope((), lo, hi, a, np.concatenate([p.b for _, p in parts]))
    if (hi > lo).any():
        x, sampler, _ = uniform_points(whole, n, rng)
    else:
        x, sampler = np.repeat(lo[None], n, axis=0), "the ranges' sums pin every row to a point"
    values = []
    start = 0
    for (d, _), size in zip(parts, sizes, strict=True):
        kept = x[:, start:start + size]
        start += size
        rest = np.clip(1.0 - kept.sum(axis=1, keepdims=True), 0.0, 1.0)
        values.append(np.insert(kept, d, rest[:, 0], axis=1))
    return DynamicsDraws(tuple(row for row, _ in found), tuple(levels), tuple(values),
                         sampler.replace("the rules as the test", "each row summing to 1 as "
                                         "the test"))
