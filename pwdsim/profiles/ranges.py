"""Profiles with ranges: the paper's rules a and b as linear constraints on the probabilities.

A cell's ``relevant`` and ``irrelevant`` may be ranges (``0.6..0.8``); no response is the rest.
Every rule the checker applies to single numbers is linear in the probabilities, so the
profiles a set of ranges allows, and that keep the rules, are the points of a polytope

    x = (r, i) for each (level, difficulty) cell, in ``cells`` order: x[2k] relevant, x[2k+1]
    irrelevant of cell k;  lo <= x <= hi (the ranges),  A x <= b (the rules and r + i <= 1).

A range profile is valid when that polytope is not empty: some point inside the ranges keeps
the rules. ``range_rules`` tells which pair of cells makes it empty where one pair does (a
message at that cell, as for single numbers), and checks the whole with a linear program
(scipy's HiGHS) where only several pairs together do. ``pwdsim.data.uncertain`` samples the
same polytope.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pwdsim.vocab import DIFFICULTIES, ENGAGEMENT_LEVELS

if TYPE_CHECKING:
    import numpy as np

#: Bounds are compared with this slack, as single numbers are (``check.ORDER_TOLERANCE``).
TOLERANCE = 1e-9


def has_ranges(profile: Any) -> bool:
    """Whether any cell of ``profile`` gives a range of width above 0."""
    return any(profile.level(lvl).rates(d).is_range for lvl in profile.levels for d in DIFFICULTIES)


@dataclass(frozen=True)
class Polytope:
    """The profiles the ranges allow that keep the rules. K cells, n = 2K coordinates.

    ``cells``: (level, difficulty) of each cell, levels most engaged first; ``lo``, ``hi``:
    (n,) the ranges (equal for a single number); ``a``: (m, n), ``b``: (m,): ``a @ x <= b``
    holds for the points that keep the rules (and r + i <= 1 in every cell)."""

    cells: tuple[tuple[str, str], ...]
    lo: np.ndarray
    hi: np.ndarray
    a: np.ndarray
    b: np.ndarray

    def contains(self, x: np.ndarray, tolerance: float = TOLERANCE) -> np.ndarray:
        """For points ``x`` (N, n): whether each is inside the ranges and keeps the rules (N,)."""
        inside = ((x >= self.lo - tolerance) & (x <= self.hi + tolerance)).all(axis=1)
        return inside & (x @ self.a.T <= self.b + tolerance).all(axis=1)


def polytope(profile: Any, waived: Iterable[str] = ()) -> Polytope:
    """The ``Polytope`` of ``profile``'s ranges and the rules it does not waive."""
    import numpy as np  # here, so that checking a profile of single numbers needs no numpy

    waived = set(waived)
    cells = tuple((lvl, d) for lvl in profile.levels for d in DIFFICULTIES)
    index = {cell: k for k, cell in enumerate(cells)}
    n = 2 * len(cells)
    lo, hi = np.zeros(n), np.zeros(n)
    for k, (lvl, d) in enumerate(cells):
        rates = profile.level(lvl).rates(d)
        for j, written in enumerate((rates.relevant_range, rates.irrelevant_range)):
            lo[2 * k + j], hi[2 * k + j] = float(written.low), float(written.high)
    rows: list[np.ndarray] = []

    def row(plus: list[tuple[int, int]], minus: list[tuple[int, int]]) -> None:
        """``sum x[plus] - sum x[minus] <= 0``-style rows; (cell, coordinate) pairs."""
        vector = np.zeros(n)
        for k, j in plus:
            vector[2 * k + j] += 1
        for k, j in minus:
            vector[2 * k + j] -= 1
        rows.append(vector)

    bounds = []
    for k in range(len(cells)):
        row([(k, 0), (k, 1)], [])  # r + i <= 1
        bounds.append(1.0)
    for lvl in profile.levels:
        if "difficulty-order" in waived:
            break
        for easier, harder in zip(DIFFICULTIES, DIFFICULTIES[1:]):
            e, h = index[(lvl, easier)], index[(lvl, harder)]
            row([(h, 0)], [(e, 0)])  # relevant falls
            row([(h, 0), (h, 1)], [(e, 0), (e, 1)])  # no response rises: r + i falls
            bounds += [0.0, 0.0]
    present = [lvl for lvl in ENGAGEMENT_LEVELS if lvl in profile.levels]
    if "engagement-order" not in waived:
        for d in DIFFICULTIES:
            for more, less in zip(present, present[1:]):
                m, s = index[(more, d)], index[(less, d)]
                row([(s, 0), (s, 1)], [(m, 0), (m, 1)])  # response rate falls
                bounds.append(0.0)
    return Polytope(cells, lo, hi, np.array(rows).reshape(-1, n), np.array(bounds))


def _implied(profile: Any, lvl: str, d: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """The ranges of the relevant rate r and the response rate r + i that one cell allows on its
    own (r + i <= 1 cuts both)."""
    rates = profile.level(lvl).rates(d)
    r, i = rates.relevant_range, rates.irrelevant_range
    r_range = (float(r.low), min(float(r.high), 1 - float(i.low)))
    s_range = (float(r.low) + float(i.low), min(1.0, float(r.high) + float(i.high)))
    return r_range, s_range


def range_rules(profile: Any, waived: set[str]) -> Iterator[tuple[tuple[str, ...], str | None,
                                                               str]]:
    """``(path, rule, message)`` for each pair of cells whose ranges cannot keep a rule (rule
    a's two halves and rule b, every pair, not only neighbours; waived rules too, for the
    checker to note as waived); then, when no pair breaks a rule that is not ``waived``, one
    ``(("responses",), None, message)`` if the ranges still cannot keep every such rule at once
    (a linear program over the whole ``Polytope`` decides)."""
    pairs = list(_pair_findings(profile))
    yield from pairs
    if all(rule in waived for _, rule, _ in pairs) and not feasible(polytope(profile, waived)):
        yield (("responses",), None,
               "each pair of cells can keep the rules, but no single choice of numbers inside "
               "all these ranges keeps them all at once; widen or move some ranges (pwdsim "
               "validate on the midpoints, written as single numbers, shows where they clash)")


def _pair_findings(profile: Any) -> Iterator[tuple[tuple[str, ...], str, str]]:
    """Every pair of cells whose ranges, each cut by r + i <= 1, cannot keep a rule."""
    for lvl in profile.levels:
        for x, easier in enumerate(DIFFICULTIES):
            for harder in DIFFICULTIES[x + 1:]:
                (er, es), (hr, hs) = _implied(profile, lvl, easier), _implied(profile, lvl, harder)
                if hr[0] > er[1] + TOLERANCE:
                    yield (("responses", lvl, harder, "relevant"), "difficulty-order",
                           f"the relevant rate is at least {hr[0]:g} here but at most "
                           f"{er[1]:g} for {easier} questions, so no numbers in these ranges "
                           "keep a harder question from being answered relevantly more often; "
                           "lower this range or raise that one")
                if hs[0] > es[1] + TOLERANCE:
                    yield (("responses", lvl, harder), "difficulty-order",
                           f"the no-response rate is at most {1 - hs[0]:g} here but at least "
                           f"{1 - es[1]:g} for {easier} questions, so no numbers in these "
                           "ranges keep a harder question from going unanswered less often; "
                           "lower the relevant or irrelevant range here, or raise them there")
    present = [lvl for lvl in ENGAGEMENT_LEVELS if lvl in profile.levels]
    for d in DIFFICULTIES:
        for x, more in enumerate(present):
            for less in present[x + 1:]:
                (_, ms), (_, ls) = _implied(profile, more, d), _implied(profile, less, d)
                if ls[0] > ms[1] + TOLERANCE:
                    yield (("responses", less, d), "engagement-order",
                           f"the response rate (relevant + irrelevant) is at least {ls[0]:g} "
                           f"here but at most {ms[1]:g} at {more} engagement, so no numbers "
                           "in these ranges keep lower engagement from bringing more "
                           "responses; lower the ranges here or raise them there")


def feasible(poly: Polytope) -> bool:
    """Whether ``poly`` has a point: a linear program (scipy's HiGHS) with no objective."""
    import numpy as np
    from scipy.optimize import linprog

    result = linprog(np.zeros(poly.lo.size), A_ub=poly.a, b_ub=poly.b + TOLERANCE,
                     bounds=list(zip(poly.lo, poly.hi)), method="highs")
    return bool(result.status == 0)
