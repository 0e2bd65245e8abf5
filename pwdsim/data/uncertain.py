"""Profiles drawn from uncertain numbers: uniform inside a profile's ranges, or from the posterior
of a fitted profile's counts, and in both cases keeping the paper's rules a and b.

A draw is a whole profile: every cell's (relevant, irrelevant, none). Two sources:

- **ranges** (``relevant: 0.6..0.8``): uniform on the set of (relevant, irrelevant) values of
  every cell that lie inside the ranges and keep the rules not waived (the polytope of
  ``pwdsim.profiles.ranges``; no response is the rest, so the density is uniform in the
  free (relevant, irrelevant) coordinates). Sampler: rejection from the box of the ranges,
  the rules as the acceptance test, which is exact and independent; when its acceptance
  would be under ``MIN_ACCEPTANCE``, hit-and-run inside the polytope instead (``CHAINS``
  Markov chains whose stationary law is the same uniform; ``THIN`` steps per coordinate
  between two kept draws).
- **posterior** (a profile with ``provenance.counts``): each cell's Dirichlet posterior,
  ``Dirichlet(counts + prior)``, independent across cells, truncated to the rules by
  rejection: the posterior under a Dirichlet prior restricted to the profiles that keep the
  rules. The ranges, if any, are then not used.

Cells with single numbers are fixed. Every draw keeps the rules (a test checks it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.profiles.ranges import Polytope, polytope
from pwdsim.vocab import DIFFICULTIES, OUTCOMES

#: Below this acceptance rejection sampling of ranges gives way to hit-and-run.
MIN_ACCEPTANCE = 0.02
#: Points tried in the pilot that measures the acceptance of rejection sampling.
PILOT = 20_000
#: Hit-and-run: chains run side by side; steps per kept draw, times the number of free
#: coordinates; and draws' worth of steps each chain takes before it keeps one.
CHAINS = 200
THIN = 10
BURN_IN = 20
#: A posterior whose rejection accepts fewer than this share is refused (see ``posterior``).
MIN_POSTERIOR_ACCEPTANCE = 1e-3


@dataclass(frozen=True, eq=False)
class Draws:
    """N profiles drawn from uncertain numbers. K cells.

    ``cells``: (level, difficulty) of each cell; ``tables``: (N, K, 3) relevant, irrelevant,
    none of each cell in each draw; ``source``: ``ranges``, ``posterior`` or ``point`` (no
    uncertainty: every draw is the profile); ``sampler``: how they were drawn, in words;
    ``acceptance``: the share of proposals the rejection sampler kept (1.0 for hit-and-run and
    points)."""

    cells: tuple[tuple[str, str], ...]
    tables: np.ndarray
    source: str
    sampler: str
    acceptance: float

    def level(self, engagement: str) -> np.ndarray:
        """The draws' tables at one level: (N, 3, 3), rows easy, moderate, difficult."""
        rows = [self.cells.index((engagement, d)) for d in DIFFICULTIES]
        return self.tables[:, rows, :]


def counts_of(profile: Any) -> np.ndarray | None:
    """A fitted profile's counts as (K, 3) over ``polytope(profile).cells`` and
    relevant/irrelevant/none (0 where a cell has none), or None without provenance counts."""
    provenance = getattr(profile, "provenance", None)
    if provenance is None or not provenance.counts:
        return None
    cells = [(lvl, d) for lvl in profile.levels for d in DIFFICULTIES]
    return np.array([[provenance.counts.get(lvl, {}).get(d, {}).get(o, 0) for o in OUTCOMES]
                     for lvl, d in cells], dtype=float)


def draw_profiles(profile: Any, n: int, rng: np.random.Generator) -> Draws:
    """``n`` profiles consistent with ``profile``'s uncertain numbers and its rules: from the
    posterior of its counts when it has them, else uniform inside its ranges."""
    if n < 1:
        raise SettingsError(f"--draws must be at least 1, not {n}")
    counts = counts_of(profile)
    poly = polytope(profile, profile.waivers)
    if counts is not None:
        return posterior(poly, counts, float(profile.provenance.prior), n, rng,
                         sessions=profile.provenance.sessions)
    return uniform(poly, n, rng)


def _tables(poly: Polytope, x: np.ndarray) -> np.ndarray:
    """Points (N, 2K) as tables (N, K, 3), none the rest (never below 0)."""
    pairs = x.reshape(len(x), len(poly.cells), 2)
    rest = np.clip(1.0 - pairs.sum(axis=2, keepdims=True), 0.0, None)
    return np.concatenate([pairs, rest], axis=2)


def uniform(poly: Polytope, n: int, rng: np.random.Generator) -> Draws:
    """``n`` points uniform on ``poly``: rejection from its box, else hit-and-run."""
    if not (poly.hi > poly.lo).any():
        return Draws(poly.cells, np.repeat(_tables(poly, poly.lo[None]), n, axis=0), "point",
                     "no ranges: every draw is the profile", 1.0)
    x, sampler, acceptance = uniform_points(poly, n, rng)
    return Draws(poly.cells, _tables(poly, x), "ranges", sampler, acceptance)


def uniform_points(poly: Polytope, n: int, rng: np.random.Generator
                   ) -> tuple[np.ndarray, str, float]:
    """``n`` points (n, dim) uniform on ``poly`` (some coordinate free: ``hi > lo``), how they
    were drawn in words, and the rejection sampler's acceptance (its pilot's, when hit-and-run
    was used instead). ``poly.cells`` is not read: any polytope of this form will do."""
    free = poly.hi > poly.lo
    pilot = _box(poly, free, PILOT, rng)
    accepted = poly.contains(pilot)
    acceptance = accepted.mean()
    if acceptance < MIN_ACCEPTANCE:
        x = hit_and_run(poly, n, rng)
        return (x, f"hit-and-run inside the rules (rejection would keep {acceptance:.2%})",
                float(acceptance))
    kept = [pilot[accepted]]
    tried, got = PILOT, int(accepted.sum())
    while got < n:
        batch = _box(poly, free, max(1024, int(1.2 * (n - got) / acceptance)), rng)
        ok = poly.contains(batch)
        kept.append(batch[ok])
        tried, got = tried + len(batch), got + int(ok.sum())
    return (np.concatenate(kept)[:n],
            f"rejection from the ranges, the rules as the test (kept {got / tried:.1%})",
            got / tried)


def _box(poly: Polytope, free: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points uniform on the box of the ranges: (n, 2K), fixed coordinates as written."""
    x = np.repeat(poly.lo[None], n, axis=0)
    x[:, free] = rng.uniform(poly.lo[free], poly.hi[free], size=(n, int(free.sum())))
    return x


def hit_and_run(poly: Polytope, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points (n, 2K) uniform on ``poly``'s free coordinates, from ``CHAINS`` hit-and-run
    chains run side by side (numpy over the chains).

    Hand-written: scipy has no polytope sampler. Every chain starts at the Chebyshev centre (a
    linear program); each step picks a uniform direction and a uniform point on the chord
    through the current point, and uniform is the chain's stationary law (Smith, 1984). Each
    chain first takes ``BURN_IN`` x ``THIN`` x dimension steps, then keeps one point every
    ``THIN`` x dimension steps."""
    from scipy.optimize import linprog

    free = poly.hi > poly.lo
    fixed = np.where(free, 0.0, poly.lo)
    d = int(free.sum())
    # every constraint on the free coordinates z: g z <= h
    eye = np.eye(d)
    g = np.vstack([poly.a[:, free], eye, -eye])
    h = np.concatenate([poly.b - poly.a @ fixed, poly.hi[free], -poly.lo[free]])
    keep = np.linalg.norm(g, axis=1) > 0
    g, h = g[keep], h[keep]
    norms = np.linalg.norm(g, axis=1)
    centre = linprog(np.r_[np.zeros(d), -1.0], A_ub=np.c_[g, norms], b_ub=h,
                     bounds=[(None, None)] * d + [(0, None)], method="highs")
    if centre.status != 0 or centre.x[-1] <= 0:
        raise SettingsError("the ranges leave no room to draw from (the rules pin them to a "
                            "point or a face); widen them, or write single numbers")
    chains = min(n, CHAINS)
    per_chain = -(-n // chains)
    z = np.repeat(centre.x[:d][None], chains, axis=0)  # (C, d)
    steps = THIN * d
    out = np.empty((per_chain, chains, d))
    for k in range(-BURN_IN, per_chain):
        for _ in range(steps):
            u = rng.normal(size=(chains, d))
            u /= np.linalg.norm(u, axis=1, keepdims=True)
            gu = u @ g.T  # (C, m)
            slack = h[None] - z @ g.T
            with np.errstate(divide="ignore", invalid="ignore"):
                t = slack / gu
            high = np.where(gu > 0, t, np.inf).min(axis=1)
            low = np.where(gu < 0, t, -np.inf).max(axis=1)
            z = z + rng.uniform(low, high)[:, None] * u
        if k >= 0:
            out[k] = z
    x = np.repeat(poly.lo[None], n, axis=0)
    x[:, free] = out.reshape(-1, d)[:n]
    return x


def posterior(poly: Polytope, counts: np.ndarray, prior: float, n: int,
              rng: np.random.Generator, sessions: int | None = None) -> Draws:
    """``n`` profiles from the cells' Dirichlet posteriors (``counts``: (K, 3)) truncated to
    the rules by rejection; refused if under ``MIN_POSTERIOR_ACCEPTANCE`` are kept, saying
    why (``refusal``): the counts too few, or against the rules. ``sessions``: how many
    sessions the log holds, for the message."""
    rules = Polytope(poly.cells, np.zeros_like(poly.lo), np.ones_like(poly.hi), poly.a, poly.b)
    kept, tried, got = [], 0, 0
    while got < n:
        batch = max(1024, 2 * (n - got))
        tables = dirichlet(counts + prior, batch, rng)
        ok = rules.contains(tables[:, :, :2].reshape(batch, -1))
        kept.append(tables[ok])
        tried, got = tried + batch, got + int(ok.sum())
        if tried >= 50 * n + 10_000 and got / tried < MIN_POSTERIOR_ACCEPTANCE:
            raise SettingsError(refusal(poly, counts, got / tried, sessions))
    return Draws(poly.cells, np.concatenate(kept)[:n], "posterior",
                 f"each cell's Dirichlet posterior (prior {prior:g} per response), the rules by "
                 f"rejection (kept {got / tried:.1%})", got / tried)


#: A cell with fewer observed responses than this is "few" in ``refusal``'s message.
FEW = 10


#: The likelihood-ratio test's level: counts against the rules at this level "point against"
#: them; otherwise they are only too few.
AGAINST_LEVEL = 0.01


def refusal(poly: Polytope, counts: np.ndarray, kept: float, sessions: int | None) -> str:
    """Why the posterior of ``counts`` (K, 3) cannot be drawn from, in plain words: the counts
    too few, or against the rules.

    A likelihood-ratio test tells the two apart: ``G = 2 sum c log(p_free / p_fit)`` over the
    observed responses, ``p_free`` each cell's observed shares and ``p_fit`` the fitted
    profile's numbers (``poly``'s point: the fit keeps the rules). Under the rules G is
    asymptotically a chi-bar-squared, a mixture of chi-squared laws of at most ``m`` degrees
    of freedom for the ``m`` rules the fit holds at equality, so ``chi2(m)``'s tail is a
    conservative p-value: below ``AGAINST_LEVEL`` the counts point against the rules; else
    they agree with them and are only too few, their uncertainty so wide that few draws keep
    every rule at once (a log of a few dozen sessions)."""
    from scipy.stats import chi2

    fit = _tables(poly, poly.lo[None])[0]  # (K, 3)
    observed = counts.sum(axis=1)
    free = counts / np.maximum(observed, 1)[:, None]
    seen = counts > 0
    with np.errstate(divide="ignore"):
        g = 2.0 * float((counts[seen] * np.log(free[seen] / fit[seen])).sum())
    active = int((np.abs(poly.a @ poly.lo - poly.b) < 1e-9).sum())
    p_value = float(chi2.sf(g, max(1, active))) if np.isfinite(g) else 0.0
    log = (f"the log's {sessions:,} sessions hold {int(observed.sum()):,} observed responses"
           if sessions else f"the log holds {int(observed.sum()):,} observed responses")
    few = int((observed < FEW).sum())
    cells = f", {few} of its {len(observed)} cells fewer than {FEW}" if few else ""
    if p_value >= AGAINST_LEVEL:
        return (f"too few observed responses to say how settled the advice is: {log}{cells}. "
                "They agree with the paper's rules, but leave the numbers so uncertain that "
                f"only {kept:.2%} of the profiles they allow keep every rule, too few to draw "
                "from. The fitted numbers keep the rules (pwdsim solve gives their advice); "
                "log more sessions to say how settled it is")
    return (f"the observed responses point against the paper's rules ({log}; a test of the "
            f"fitted numbers against the responses gives p = {p_value:.1g}), so only "
            f"{kept:.2%} of the profiles they allow keep the rules; check the log, or waive "
            "the rule the fit held (pwdsim fit names the numbers it moved)")


def dirichlet(alpha: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` draws of independent Dirichlet rows: ``alpha`` (K, 3) -> (n, K, 3), by normalised
    gamma variates (vectorised, unlike ``Generator.dirichlet``)."""
    g = rng.standard_gamma(np.broadcast_to(alpha, (n, *alpha.shape)))
    return g / g.sum(axis=-1, keepdims=True)
