"""A candidate policy's value from logged sessions: every estimator, its interval and bound,
the logging policy's own value beside it, and a verdict in plain words.

``evaluate_arrays`` works on arrays (``pwdsim.offline.logged.Logged`` and the policies'
distributions at the logged turns), so it depends on no file format; ``pwdsim.offline.
from_log`` reads logs and policy files into those arrays.

The headline bound, chosen before the data: the lower bound of the pooled per-decision
importance sampling estimate when the logging policy's distributions are known (its
propensities alone allow only the plain one). The other estimators' bounds are reported
beside it, each valid on its own at 1 - delta, but only the headline's is the verdict's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pwdsim.errors import PwdsimError
from pwdsim.offline import estimators as est
from pwdsim.offline.bounds import (
    bernstein_lower,
    grid_size,
    normal_interval,
    truncated_lower,
)

#: The default 1 - confidence of the lower bounds.
DEFAULT_DELTA = 0.05
#: Mass of a candidate's choice below which it does not count as taken (rounding).
SUPPORT_TOLERANCE = 1e-12
#: The intervals' level.
LEVEL = 0.95


class EvaluationError(PwdsimError):
    """A log cannot answer the question asked of it; the message says why and what to do."""


@dataclass(frozen=True)
class Estimate:
    """One estimator's ``value``, its two-sided 95% interval (``low``, ``high``: the normal
    approximation), and ``lower``, a (1 - delta) lower bound that assumes no normality (NaN
    where the estimator has none); ``method`` names the bound."""

    name: str
    value: float
    low: float
    high: float
    lower: float
    method: str


@dataclass
class Evaluation:
    """What ``evaluate_arrays`` found. ``estimates`` by name; ``headline`` the name whose
    bound is the verdict's; ``gain`` the candidate's gain over the logging policy (its value,
    95% interval and (1 - delta) lower bound, from the headline's ratios); ``logged`` the
    logging policy's on-policy value and interval; ``ess`` the effective sample size;
    ``sessions``, ``turns``, ``delta``; ``notes`` warnings for the reader."""

    estimates: dict[str, Estimate]
    headline: str
    gain: Estimate
    logged: Estimate
    ess: float
    sessions: int
    turns: int
    delta: float
    pooled: bool
    notes: list[str] = field(default_factory=list)
    candidate: str = "the candidate"
    bootstrap: dict | None = None

    @property
    def certified(self) -> bool:
        """Whether the (1 - delta) lower bound of the gain is above 0."""
        return self.gain.lower > 0

    def verdict(self) -> str:
        """The result in plain words."""
        h = self.estimates[self.headline]
        conf = f"{100 * (1 - self.delta):g}%"
        said = (f"With these {self.sessions:,} sessions, {self.candidate} earns at least "
                f"{h.lower:.3g} a session with {conf} confidence (estimate {h.value:.3g}), "
                f"against {self.logged.value:.3g} (95% interval {self.logged.low:.3g} to "
                f"{self.logged.high:.3g}) for the policy in use. ")
        if self.certified:
            said += (f"Its gain over the policy in use is at least {self.gain.lower:.3g} a "
                     f"session with {conf} confidence: certified.")
        else:
            said += (f"A gain over the policy in use is not certified (its {conf} lower bound "
                     f"is {self.gain.lower:.3g}; estimate {self.gain.value:.3g}).")
        if self.ess < 0.1 * self.sessions:
            said += (f" The log is worth only {self.ess:.1f} sessions to this candidate "
                     "(effective sample size): its actions differ from the logged ones too "
                     "often for a tight answer.")
        return said


def minimum_sessions(delta: float, thresholds: int = 1) -> int:
    """The fewest sessions for which a lower bound can say anything: the empirical Bernstein
    bound's range term ``7 ln(2K/delta) / (3 (N - 1))`` alone must be below the whole range
    (1), else the bound is below the least possible value whatever the data."""
    return int(math.floor(1 + 7 * math.log(2 * thresholds / delta) / 3)) + 1


def evaluate_arrays(logged, pi: np.ndarray, *, mu: np.ndarray | None = None,
                    reward_range: tuple[float, float], gamma: float = 1.0,
                    delta: float = DEFAULT_DELTA, model_values=None,
                    folds: np.ndarray | None = None, dr_widths=None, bound_values=None,
                    pool_no_follow_up: bool = True, candidate: str = "the candidate",
                    action_names=None, bootstrap: int = 0,
                    rng: np.random.Generator | None = None) -> Evaluation:
    """Evaluate the candidate whose distributions at the logged turns are ``pi`` (N, T, A).

    ``mu`` (N, T, A): the logging policy's distributions, for the pooled ratios and the
    support check (else only the logged propensities are used); ``reward_range`` the least
    and largest reward of one turn. ``model_values``: (q, v, q_mu, v_mu), each (N, T), a
    model's values at the logged turns (``pwdsim.offline.values.logged_model_values``) for
    the candidate and for the logging policy, for the doubly robust estimates; ``folds`` (N,)
    each session's cross-fitting fold (its values from a model fitted on the other folds), or
    None for a model fixed beforehand; ``dr_widths`` per fold (in fold order) the widths of
    the ranges of a session's DR value and DR gain, fixed by the fold's model before its data
    (``pwdsim.offline.from_log`` enumerates them for one-step logs), or None for the general
    widths (valid, wide: ``_dr_widths``). ``bound_values``: (sessions, values, widths) for
    bounds from a split instead of the folds: the mask (N,) of the sessions the bound uses,
    the model's four arrays on them (from a model fitted on the other sessions), and the
    two widths under that model; one bound at delta over more sessions is tighter than K
    fold-wise bounds at delta / K.

    The headline, fixed before the data: doubly robust when a model is given, else per-
    decision importance sampling; pooled ratios when ``mu`` is given. Its bound is the
    verdict's, and the gain over the logging policy is the same estimator's difference.

    ``bootstrap`` resamples (with ``rng``) add the percentile bootstrap's (1 - delta) lower
    bounds of the headline's value and gain, beside the others: tighter, and valid only as
    far as the bootstrap distribution of the mean is near its sampling distribution (not where
    a few sessions carry the weight).

    ``EvaluationError``: no propensities and no ``mu``; a candidate that chooses, at a logged
    turn, what the logging policy never does there (the first such turn named); fewer
    sessions than any bound needs.
    """
    n, t_ = logged.action.shape
    if not 0 < delta < 1:
        raise EvaluationError(f"--delta must be between 0 and 1, not {delta}")
    finite = bool(np.all(np.isfinite(logged.propensity[logged.mask])))
    if mu is None and not finite:
        raise EvaluationError(
            "the log has no propensities (the probability each logged action had under the "
            "policy that chose it), so no estimator can reweight it; log with the robot "
            "runtime or `pwdsim simulate --policy POLICY.policy.json`, which record them")
    if mu is not None:
        _check_support(logged, pi, mu, pool_no_follow_up, action_names)
    rho_plain = None
    if finite:
        bad = logged.mask & (logged.propensity <= 0)
        if bad.any():
            i, t = np.argwhere(bad)[0]
            raise EvaluationError(f"session {logged.session_name(i)} turn {t + 1}: the logged "
                                  "propensity is 0, but the action was taken: the log and its "
                                  "policy disagree")
        rho_plain = est.ratios(logged, pi)
    rho = est.ratios(logged, pi, mu, pool_no_follow_up) if mu is not None else rho_plain
    r_lo, r_hi = reward_range
    g = est.discounts(t_, gamma)
    span = float(g.sum()) * (r_hi - r_lo)
    max_ratio = _max_ratio(logged, pi, mu, rho, pool_no_follow_up)
    k = grid_size(float(np.prod(np.maximum(max_ratio, 1.0))))
    need = minimum_sessions(delta, k)
    if n < need:
        raise EvaluationError(
            f"{n} sessions are too few for any bound at delta {delta:g}: at least {need} are "
            "needed before a bound can rise above the least possible value, and many more "
            "for a useful one (docs/evaluate.md, 'How many sessions')")
    reward = np.where(logged.mask, logged.reward, 0.0)
    shifted = reward - r_lo * logged.mask  # >= 0
    shift = float((g * r_lo * logged.mask).sum(axis=1).mean())
    own = est.on_policy(reward, logged.mask, gamma)
    estimates: dict[str, Estimate] = {}
    ratio_sets = ([("", rho_plain)] if rho_plain is not None else []) + (
        [(" (pooled)", rho)] if mu is not None else [])
    gains = {}
    headline_sessions: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for suffix, r_ in ratio_sets:
        x = est.pdis(reward, r_, logged.mask, gamma)
        xs = est.pdis(shifted, r_, logged.mask, gamma)
        lower, _ = truncated_lower(xs, 0.0, span, delta, k)
        estimates["PDIS" + suffix] = Estimate("PDIS" + suffix, float(x.mean()),
                                              *normal_interval(x), lower + shift,
                                              "empirical Bernstein, truncated")
        d = xs - (own - shift)  # the gain per session, >= -span
        gl, _ = truncated_lower(d, -span, span, delta, k)
        gains["PDIS" + suffix] = Estimate("gain", float(d.mean()), *normal_interval(d), gl,
                                          "empirical Bernstein, truncated")
        headline_sessions["PDIS" + suffix] = (x, d)
        value, influence = est.wis(reward, r_, logged.mask, gamma)
        estimates["WIS" + suffix] = Estimate("WIS" + suffix, value,
                                             *normal_interval(influence, centre=value),
                                             math.nan, "none (biased)")
    suffix = " (pooled)" if mu is not None else ""
    headline = "PDIS" + suffix
    if model_values is not None:
        q, v, q_mu, v_mu = model_values
        x = est.doubly_robust(reward, rho, logged.mask, gamma, q, v)
        x_mu = est.doubly_robust(reward, np.ones_like(rho), logged.mask, gamma, q_mu, v_mu)
        general = _dr_widths(max_ratio, g, r_lo, r_hi)
        method = "empirical Bernstein" + (" per fold" if folds is not None else "")
        if bound_values is None:
            labels = np.zeros(n, dtype=int) if folds is None else np.asarray(folds)
            widths = dr_widths or [general] * len(np.unique(labels))
            lower = _fold_lower(x, labels, [w[0] for w in widths], delta)
            gl = _fold_lower(x - x_mu, labels, [w[1] for w in widths], delta)
        else:
            used, (bq, bv, bq_mu, bv_mu), bw = bound_values
            bw = bw or general
            part = logged.subset(used)
            bx = est.doubly_robust(reward[used], rho[used], part.mask, gamma, bq, bv)
            bx_mu = est.doubly_robust(reward[used], np.ones_like(rho[used]), part.mask, gamma,
                                      bq_mu, bv_mu)
            lower = bernstein_lower(bx, bw[0], delta)
            gl = bernstein_lower(bx - bx_mu, bw[1], delta)
            method = "empirical Bernstein, on the sessions the split model did not see"
        estimates["DR" + suffix] = Estimate("DR" + suffix, float(x.mean()),
                                            *normal_interval(x), lower, method)
        headline_sessions["DR" + suffix] = (x, x - x_mu)
        gains["DR" + suffix] = Estimate("gain", float((x - x_mu).mean()),
                                        *normal_interval(x - x_mu), gl, method)
        value, share = est.weighted_doubly_robust(reward, rho, logged.mask, gamma, q, v)
        estimates["WDR" + suffix] = Estimate("WDR" + suffix, value,
                                             *normal_interval(share, centre=value),
                                             math.nan, "none (biased)")
        headline = "DR" + suffix
    boot = None
    if bootstrap:
        from pwdsim.offline.bounds import bootstrap_lower

        if rng is None:
            raise EvaluationError("a bootstrap needs a generator from a recorded seed")
        per_session = headline_sessions.get(headline)
        boot = {"resamples": int(bootstrap),
                "value_lower": bootstrap_lower(per_session[0], delta, bootstrap, rng),
                "gain_lower": bootstrap_lower(per_session[1], delta, bootstrap, rng)}
    logged_est = Estimate("logged", float(own.mean()), *normal_interval(own),
                          bernstein_lower(own, span, delta), "empirical Bernstein")
    ess = est.effective_sample_size(rho, logged.mask)
    notes = []
    if ess < 0.1 * n:
        notes.append(f"effective sample size {ess:.1f} of {n}: a few sessions carry the "
                     "weight; the normal intervals are not to be trusted, the bounds are "
                     "valid but wide")
    return Evaluation(estimates, headline, gains[headline], logged_est, ess, n, t_, delta,
                      mu is not None, notes, candidate, boot)


def _dr_widths(max_ratio, g, r_lo, r_hi) -> tuple[float, float]:
    """General widths of a session's DR value and DR gain, from the largest weights and the
    rewards' range alone: each turn's ``w_t (r_t - q_t) + w_{t-1} v_t`` with ``w`` up to the
    product of the largest ratios and ``q``, ``v`` within the remaining turns' range; the
    logging policy's own DR (all ratios 1) likewise."""
    t_ = len(g)
    to_go = np.array([g[t:].sum() / g[t] for t in range(t_)])

    def width(cap):
        before = np.concatenate([[1.0], cap[:-1]])
        lo = np.minimum(0, cap * (r_lo - to_go * r_hi)) + np.minimum(0, before * to_go * r_lo)
        hi = np.maximum(0, cap * (r_hi - to_go * r_lo)) + np.maximum(0, before * to_go * r_hi)
        return float((g * (hi - lo)).sum())

    w_pi = width(np.cumprod(np.maximum(max_ratio, 1.0)))
    w_mu = width(np.ones(t_))
    return w_pi, w_pi + w_mu


def _fold_lower(x, labels, widths, delta) -> float:
    """A (1 - delta) lower bound of the mean of ``x`` (N,) whose sessions in each fold are
    i.i.d. given that fold's model: the empirical Bernstein bound in each fold at delta / K
    (all K hold together with probability 1 - delta), averaged with the folds' sizes; each
    fold's mean is the candidate's value, DR being unbiased for any model."""
    folds = np.unique(labels)
    total = 0.0
    for f, w in zip(folds, widths, strict=True):
        part = x[labels == f]
        total += len(part) * bernstein_lower(part, w, delta / len(folds))
    return total / len(x)


def _max_ratio(logged, pi, mu, rho, pool_no_follow_up) -> np.ndarray:
    """(T,) the largest ratio each turn allows: over every outcome the person could meet at
    the logged turns when ``mu`` is known (fixed by the two policies, not by what happened),
    else the largest ratio seen (then an assumption: say so in the docs)."""
    if mu is None:
        return np.where(logged.mask, rho, 0.0).max(axis=0)
    n, t_, a = pi.shape
    best = np.zeros(t_)
    for followed in (False, True):
        for d in np.unique(logged.difficulty):
            f = np.full((n, t_), followed)
            dd = np.full((n, t_), d)
            num = est.effective(pi, f, dd, logged.rates, logged.difficulty, pool_no_follow_up)
            den = est.effective(mu, f, dd, logged.rates, logged.difficulty, pool_no_follow_up)
            with np.errstate(divide="ignore", invalid="ignore"):
                r = np.where(num > 0, num / den, 0.0)
            best = np.maximum(best, np.where(logged.mask, r, 0.0).max(axis=0))
    return best


def _check_support(logged, pi, mu, pool, action_names) -> None:
    """``EvaluationError`` at the first logged turn where the candidate gives positive
    probability to an action whose outcome the logging policy could never produce there."""
    num = est.effective_all(pi, logged.rates, logged.difficulty, pool)
    den = est.effective_all(mu, logged.rates, logged.difficulty, pool)
    bad = logged.mask[..., None] & (num > SUPPORT_TOLERANCE) & (den <= SUPPORT_TOLERANCE)
    if not bad.any():
        return
    i, t, column = np.argwhere(bad)[0]
    n_d = int(logged.difficulty.max()) + 1
    followed, d = column < n_d, column % n_d
    weight = pi[i, t] * (logged.rates if followed else 1 - logged.rates)
    same = logged.difficulty == d
    if not followed and pool:
        same = np.ones_like(same)
    acts = [int(x) for x in np.flatnonzero(same & (weight > SUPPORT_TOLERANCE))]
    named = ", ".join(action_names[x] if action_names else str(x) for x in acts)
    what = "a follow-up of this difficulty" if followed else "no follow-up"
    raise EvaluationError(
        f"the candidate is not supported by the log: at session {logged.session_name(i)} turn "
        f"{t + 1} it takes {named} ({what}), which the logging policy never does there "
        f"({int(bad[..., column].sum())} logged turns like it); no estimator can say what that "
        "would have earned. Log with exploration (every action a positive probability), or "
        "evaluate a candidate that stays where the log has been")
