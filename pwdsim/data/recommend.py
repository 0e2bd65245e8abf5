"""How settled a recommendation is: solve every drawn profile exactly, and count.

For each engagement level, over N profiles drawn from the uncertain numbers
(``pwdsim.data.uncertain``): the share of draws in which each action is optimal, each action's
expected regret ``E[V* - Q*(a)]``, and the recommendation: the action of least expected regret
(the Bayes action: the best on average over what the numbers allow). It is *settled* when it
is optimal in at least ``SETTLED_SHARE`` of the draws. When it is not, what would settle it:

- a ranking of the uncertain numbers by their expected value of partial perfect information
  (EVPPI): what knowing that one number exactly would gain on average, in points per
  question, ``E_x[max_a E(Q_a | x)] - max_a E(Q_a)``. It is in the decision's own units, is 0
  for a number that however uncertain cannot change the choice, and, unlike a correlation with
  the optimal action, weighs how much a wrong choice costs. Estimated by grouping the draws
  into ``EVPPI_BINS`` equal-count bins of the number (the nonparametric estimator of Strong
  and Oakley, 2013, with bins for the regression); with few draws a bin's noise biases it up
  by about the standard error of a bin's mean Q, which the ranking shares across numbers;
- for a fitted profile, how many more observed responses (in the log's mix of cells) would
  settle it: a preposterior analysis. Draw a true profile from the posterior, simulate that
  many new responses from it, update the posterior, and ask whether the recommendation of the
  updated posterior is settled; the share of ``PREPOSTERIOR_OUTER`` such futures that are,
  for more and more data (``PREPOSTERIOR_FACTORS`` times the responses observed so far).

Q* is linear in the probabilities on the paper's one-step model (``q_values``), so all draws
are solved at once with numpy; a test checks it equals ``pwdsim.sim.exact.solve`` draw by draw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pwdsim.data.uncertain import Draws, counts_of, dirichlet, draw_profiles
from pwdsim.errors import SettingsError
from pwdsim.profiles.ranges import Polytope, polytope
from pwdsim.sim.defaults import DEFAULTS
from pwdsim.sim.model.mdp import (
    IRRELEVANT,
    NO_FOLLOW_UP,
    NO_RESPONSE,
    QUESTION,
    RELEVANT,
    compile_model,
)
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.vocab import DIFFICULTIES, ENGAGEMENT_LEVELS

#: Profiles drawn by default (``pwdsim.sim.defaults``).
DRAWS = DEFAULTS["draws"]
#: A recommendation optimal in fewer than this share of the draws is not settled.
SETTLED_SHARE = DEFAULTS["settled"]
#: Bins of one number's drawn values for its EVPPI.
EVPPI_BINS = 20
#: Preposterior analysis: futures simulated, profiles drawn from each updated posterior, and the
#: amounts of new data tried (times the responses observed so far).
PREPOSTERIOR_OUTER = 200
PREPOSTERIOR_INNER = 400
PREPOSTERIOR_FACTORS = (0.25, 0.5, 1, 2, 4, 8, 16, 32)
#: A future amount of data settles it when this share of simulated futures is settled.
PREPOSTERIOR_SURE = 0.5


def q_values(tables: np.ndarray, model: Any) -> np.ndarray:
    """``Q*(Question, a)`` of N profiles at once: ``tables`` (N, 3, 3) (rows easy, moderate,
    difficult; columns relevant, irrelevant, none) under the rewards and actions of ``model``
    (a compiled one-step model at any probabilities: only its rewards are read). (N, A).

    ``Q*(a) = (1 - rate) R_NF + rate (r R_RR + i R_IR + n R_NR)`` for a's rate and difficulty:
    the one-step model's value iteration, which ends after one sweep."""
    rates = np.array([rate for rate, _ in model.actions])
    rows = np.array([DIFFICULTIES.index(d) for _, d in model.actions])
    reward = model.reward[QUESTION]  # (A, S)
    outcomes = reward[:, [RELEVANT, IRRELEVANT, NO_RESPONSE]]  # (A, 3)
    answered = (tables[:, rows, :] * outcomes[None]).sum(axis=2)  # (N, A)
    return (1.0 - rates) * reward[:, NO_FOLLOW_UP] + rates * answered


@dataclass(frozen=True, eq=False)
class Verdict:
    """The recommendation at one engagement level. A actions, N draws.

    ``share``: (A,) share of draws in which each action is optimal; ``regret``: (A,) its
    expected regret (points per question); ``best``: the recommended action; ``settled``:
    ``share[best] >= threshold``; ``runner_up``: the action optimal most often when ``best`` is
    not (None if it always is); ``cost``: ``best``'s mean regret in those draws;
    ``sensitivity``: (number, EVPPI, share of the margin's variance), most telling first; ``evpi``: the value of knowing every
    number exactly; ``more_data``: the preposterior analysis (fitted profiles, unsettled only):
    (factor, new responses, share of futures settled, futures left out) rows; ``settles_at``: the first row's
    new responses whose share reaches ``PREPOSTERIOR_SURE``, or None; ``settles_at_sessions``:
    the same as sessions (that factor times the log's sessions), when the profile records how
    many the log holds."""

    engagement: str
    labels: tuple[str, ...]
    actions: tuple[tuple[float, str], ...]
    draws: int
    share: np.ndarray
    regret: np.ndarray
    best: int
    threshold: float
    runner_up: int | None
    cost: float
    sensitivity: list[tuple[str, float, float]]
    evpi: float
    more_data: list[tuple[float, int, float, int]] = field(default_factory=list)
    settles_at: int | None = None
    settles_at_sessions: int | None = None

    @property
    def settled(self) -> bool:
        return bool(self.share[self.best] >= self.threshold)


@dataclass(frozen=True, eq=False)
class Recommendation:
    """``recommend``'s answer: one ``Verdict`` per engagement level, and how the draws were made."""

    profile: Any
    verdicts: list[Verdict]
    draws: Draws
    seed: int
    observed: int | None  # responses counted in a fitted profile's provenance


def recommend(profile: Any, settings: Any, engagement: str | None = None, *, draws: int = DRAWS,
              seed: int = 0, threshold: float = SETTLED_SHARE) -> Recommendation:
    """The recommendation at ``engagement`` (every level of the profile when None), with how
    settled it is over ``draws`` profiles drawn with root ``seed``. Refuses a profile with
    sessions (``dynamics``): Q* is then not linear in the probabilities."""
    if profile.dynamics is not None:
        raise SettingsError("this profile has dynamics (sessions), whose values are not "
                            "linear in its numbers: its advice per draw is "
                            "pwdsim.data.recommend_sessions' (pwdsim recommend prints it)")
    if not 0 < threshold <= 1:
        raise SettingsError(f"--settled must be more than 0 and at most 1, not {threshold:g}")
    levels = list(profile.levels) if engagement is None else [engagement]
    models = {lvl: compile_model(profile, lvl, settings) for lvl in levels}
    drawn = draw_profiles(profile, draws, replica_generator(seed, 0))
    counts = counts_of(profile)
    verdicts = []
    for lvl in levels:
        q = q_values(drawn.level(lvl), models[lvl])
        verdict = _verdict(lvl, models[lvl], q, drawn, threshold)
        if counts is not None and not verdict.settled:
            # stream 1 + the level's index: the same futures whichever levels are asked for
            stream = 1 + ENGAGEMENT_LEVELS.index(lvl)
            verdict = _with_more_data(verdict, profile, models[lvl], counts, threshold,
                                      replica_generator(seed, stream))
        verdicts.append(verdict)
    observed = int(counts.sum()) if counts is not None else None
    return Recommendation(profile, verdicts, drawn, seed, observed)


def _verdict(lvl: str, model: Any, q: np.ndarray, drawn: Draws, threshold: float) -> Verdict:
    n, n_actions = q.shape
    optimal = q.argmax(axis=1)
    share = np.bincount(optimal, minlength=n_actions) / n
    v_star = q.max(axis=1)
    regret = (v_star[:, None] - q).mean(axis=0)
    best = int(regret.argmin())
    others = optimal != best
    runner_up = cost = None
    if others.any():
        runner_up = int(np.bincount(optimal[others], minlength=n_actions).argmax())
        cost = float((v_star - q[:, best])[others].mean())
    return Verdict(lvl, tuple(model.action_label(a) for a in range(n_actions)), model.actions,
                   n, share, regret, best, threshold, runner_up, cost or 0.0,
                   _sensitivity(lvl, q, drawn, best, runner_up),
                   float(v_star.mean() - q.mean(axis=0).max()))


def _sensitivity(lvl: str, q: np.ndarray, drawn: Draws, best: int,
                 runner_up: int | None) -> list[tuple[str, float, float]]:
    """(``high.difficult.relevant``, EVPPI, share) for each number of ``lvl`` that varies,
    largest EVPPI first, then largest share: the squared correlation of the number with the
    margin ``Q*(best) - Q*(runner_up)``, the share of that margin's variance the number
    explains (it orders the numbers none of which alone can change the choice, whose EVPPI is
    0). Binned EVPPI estimator (see the module); values under ``1e-12`` are 0."""
    tables = drawn.level(lvl)  # (N, 3, 3)
    n = len(q)
    base = q.mean(axis=0).max()
    margin = q[:, best] - q[:, runner_up] if runner_up is not None else None
    found = []
    for row, d in enumerate(DIFFICULTIES):
        for col, outcome in enumerate(("relevant", "irrelevant")):
            x = tables[:, row, col]
            if np.ptp(x) == 0:
                continue
            order = np.argsort(x, kind="stable")
            bins = np.empty(n, dtype=int)
            bins[order] = np.arange(n) * EVPPI_BINS // n
            sums = np.zeros((EVPPI_BINS, q.shape[1]))
            np.add.at(sums, bins, q)
            sizes = np.bincount(bins, minlength=EVPPI_BINS)[:, None]
            means = sums / np.maximum(sizes, 1)
            value = float((means.max(axis=1) * sizes[:, 0]).sum() / n - base)
            share = 0.0
            if margin is not None and np.ptp(margin) > 0:
                share = float(np.corrcoef(x, margin)[0, 1] ** 2)
            found.append((f"{lvl}.{d}.{outcome}", value if value > 1e-12 else 0.0, share))
    return sorted(found, key=lambda item: (-item[1], -item[2]))


def _with_more_data(verdict: Verdict, profile: Any, model: Any, counts: np.ndarray,
                    threshold: float, rng: np.random.Generator) -> Verdict:
    """``verdict`` with the preposterior analysis of more data in the log's mix of cells.

    Only the level's own three cells and its difficulty order are drawn here (the engagement
    order, which ties them to other levels, is left out: an approximation that keeps
    rejection's acceptance workable when new data pile up against a rule); a simulated future
    whose posterior keeps that rule too rarely to give ``PREPOSTERIOR_INNER`` draws is left out
    of the share, and counted in the row's fourth number."""
    poly = polytope(profile, {*profile.waivers, "engagement-order"})
    rows = [poly.cells.index((verdict.engagement, d)) for d in DIFFICULTIES]
    coords = np.ravel([[2 * k, 2 * k + 1] for k in rows])
    used = (poly.a[:, coords] != 0).any(axis=1) & (np.delete(poly.a, coords, axis=1) == 0).all(axis=1)
    rules = Polytope(tuple(poly.cells[k] for k in rows), np.zeros(6), np.ones(6),
                     poly.a[used][:, coords], poly.b[used])
    prior = float(profile.provenance.prior)
    mine = counts[rows]
    truths = _truncated(rules, mine + prior, PREPOSTERIOR_OUTER, rng)  # (M, 3, 3)
    table = []
    settles_at = sessions_at = None
    for factor in PREPOSTERIOR_FACTORS:
        new_n = np.rint(counts.sum(axis=1) * factor).astype(int)  # (K,): every cell's share
        settled = skipped = 0
        for truth in truths:
            new = np.stack([rng.multinomial(m, p) for m, p in zip(new_n[rows], truth)])
            inner = _truncated(rules, mine + new + prior, PREPOSTERIOR_INNER, rng, strict=False)
            if inner is None:
                skipped += 1
                continue
            q = q_values(inner, model)
            settled += np.bincount(q.argmax(axis=1), minlength=q.shape[1]).max() \
                >= threshold * len(q)
        share = settled / max(1, len(truths) - skipped)
        table.append((float(factor), int(new_n.sum()), share, skipped))
        if settles_at is None and share >= PREPOSTERIOR_SURE:
            settles_at = int(new_n.sum())
            if profile.provenance.sessions:
                sessions_at = math.ceil(factor * profile.provenance.sessions)
            break
    return Verdict(**{**verdict.__dict__, "more_data": table, "settles_at": settles_at,
                      "settles_at_sessions": sessions_at})


def _truncated(rules: Polytope, alpha: np.ndarray, n: int, rng: np.random.Generator,
               strict: bool = True) -> np.ndarray | None:
    """``n`` draws (n, K, 3) of the Dirichlet rows ``alpha`` (K, 3) that keep the rules; when
    fewer than 1 in 1000 do, an error (``strict``) or None."""
    kept, got, tried = [], 0, 0
    while got < n:
        batch = max(256, 2 * (n - got))
        tables = dirichlet(alpha, batch, rng)
        ok = rules.contains(tables[:, :, :2].reshape(batch, -1))
        kept.append(tables[ok])
        got, tried = got + int(ok.sum()), tried + batch
        if tried > 1000 * n and got < n:
            if not strict:
                return None
            raise SettingsError("the counts' posterior keeps the rules too rarely to draw from")
    return np.concatenate(kept)[:n]
