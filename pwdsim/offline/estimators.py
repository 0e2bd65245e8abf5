"""Off-policy estimators of a candidate policy's expected session return, on arrays.

Shapes: N logged sessions, T turns, A actions. Every estimator here is a pure function of
the logged rewards ``reward`` (N, T), the mask of turns that happened ``mask`` (N, T) and the
per-turn importance ratios ``ratio`` (N, T) (candidate's probability over the logging
policy's, of what was logged); the doubly robust one also of a model's values at the logged
turns. Per-session values are returned where the estimate is their mean, so that the bounds
(``pwdsim.offline.bounds``) can be taken over i.i.d. sessions.

Two kinds of ratio (``ratios``):

- **plain**: ``pi(a_t | h_t) / mu(a_t | h_t)`` of the logged action (needs only the
  propensity the log recorded);
- **pooled**: the action's follow-up rate is a known coin, and what the person does depends
  on the difficulty and their level, not on the rate that chose to ask. So the ratio can be
  taken of what the person met, ``x_t``: a follow-up of difficulty d (probability
  ``sum_{a: d(a)=d} p(a) rate(a)``) or no follow-up (``sum_a p(a) (1 - rate(a))``, over all
  difficulties when nothing the robot did not ask can matter). The estimate is unbiased as
  the plain one is (the next state and reward given x_t do not depend on the action behind
  it), and every follow-up of d counts for every rate: the weights are far smaller. It needs
  the logging policy's whole distribution at each logged turn, not only the propensity.
"""

from __future__ import annotations

import numpy as np


def parts_matrix(rates: np.ndarray, difficulty: np.ndarray, pool_no_follow_up: bool
                 ) -> np.ndarray:
    """(A, 2D) the map from action probabilities to what the person meets: column d is a
    follow-up of difficulty d (``rate`` of each action of d), column D + d no follow-up after
    choosing d (``1 - rate``), or, pooled, every one of those columns no follow-up at all."""
    n_d = int(difficulty.max()) + 1
    same = difficulty[:, None] == np.arange(n_d)[None, :]  # (A, D)
    asked = rates[:, None] * same
    not_asked = (1 - rates)[:, None] * (np.ones_like(same) if pool_no_follow_up else same)
    return np.concatenate([asked, not_asked], axis=1)


def effective_all(p: np.ndarray, rates: np.ndarray, difficulty: np.ndarray,
                  pool_no_follow_up: bool) -> np.ndarray:
    """(N, T, 2D) the probability of each thing the person can meet (``parts_matrix``'s
    columns) under distributions ``p`` (N, T, A): one matrix product."""
    return p @ parts_matrix(rates, difficulty, pool_no_follow_up)


def met(followed: np.ndarray, difficulty_taken: np.ndarray, n_d: int) -> np.ndarray:
    """(N, T) the column of ``parts_matrix`` each logged turn met."""
    return np.where(followed, difficulty_taken, n_d + difficulty_taken)


def effective(p: np.ndarray, followed: np.ndarray, difficulty_taken: np.ndarray,
              rates: np.ndarray, difficulty: np.ndarray, pool_no_follow_up: bool) -> np.ndarray:
    """The probability, under distributions ``p`` (N, T, A), of what the person met at each
    logged turn: a follow-up of the logged difficulty, or no follow-up. (N, T)."""
    n_d = int(difficulty.max()) + 1
    every = effective_all(p, rates, difficulty, pool_no_follow_up)
    return np.take_along_axis(every, met(followed, difficulty_taken, n_d)[..., None],
                              axis=-1)[..., 0]


def ratios(logged, pi: np.ndarray, mu: np.ndarray | None = None,
           pool_no_follow_up: bool = True) -> np.ndarray:
    """(N, T) per-turn ratios, 1 on masked turns. ``pi`` (N, T, A) the candidate's
    distributions at the logged turns; ``mu`` (N, T, A) the logging policy's, for the pooled
    ratio, or None for the plain one (from ``logged.propensity``)."""
    n, t = logged.action.shape
    if mu is None:
        taken = np.take_along_axis(pi, logged.action[..., None], axis=-1)[..., 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = taken / logged.propensity
    else:
        d_taken = logged.difficulty[logged.action]
        num = effective(pi, logged.followed, d_taken, logged.rates, logged.difficulty,
                        pool_no_follow_up)
        den = effective(mu, logged.followed, d_taken, logged.rates, logged.difficulty,
                        pool_no_follow_up)
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = num / den
    return np.where(logged.mask, rho, 1.0)


def discounts(turns: int, gamma: float) -> np.ndarray:
    """(T,) gamma^t."""
    return gamma ** np.arange(turns)


def pdis(reward: np.ndarray, ratio: np.ndarray, mask: np.ndarray, gamma: float) -> np.ndarray:
    """Per-decision importance sampling (Precup, Sutton and Singh 2000): per session
    ``sum_t gamma^t w_t r_t`` with ``w_t`` the product of the ratios up to and including t.
    (N,); their mean is the estimate, unbiased when the ratios are right."""
    w = np.cumprod(ratio, axis=1)
    return (discounts(reward.shape[1], gamma) * w * np.where(mask, reward, 0.0)).sum(axis=1)


def wis(reward: np.ndarray, ratio: np.ndarray, mask: np.ndarray, gamma: float
        ) -> tuple[float, np.ndarray]:
    """Weighted per-decision importance sampling: ``sum_t gamma^t (sum_i w_it r_it) /
    (sum_i w_it)`` over the sessions that reached turn t. Returns the estimate and its
    influence values (N,) (their mean is 0; their sd over sqrt(N) is the delta method's
    standard error). Biased, consistent, and never outside the rewards' range per turn."""
    w = np.cumprod(ratio, axis=1) * mask
    r = np.where(mask, reward, 0.0)
    total = w.sum(axis=0)  # (T,)
    n = reward.shape[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        turn_mean = np.where(total > 0, (w * r).sum(axis=0) / total, 0.0)
        scale = np.where(total > 0, n / total, 0.0)
    g = discounts(reward.shape[1], gamma)
    influence = (g * scale * w * (r - turn_mean)).sum(axis=1)
    return float((g * turn_mean).sum()), influence


def doubly_robust(reward: np.ndarray, ratio: np.ndarray, mask: np.ndarray, gamma: float,
                  q_taken: np.ndarray, v_expected: np.ndarray) -> np.ndarray:
    """Doubly robust (Jiang and Li 2016), per session:
    ``sum_t gamma^t (w_t (r_t - q_t) + w_{t-1} v_t)``, with ``q_t`` (N, T) a model's value of
    what was done at turn t then following the candidate, and ``v_t`` (N, T) the model's
    value of the candidate's own choice there (``sum_a pi(a | h_t) Q(h_t, a)``). (N,).
    Unbiased for any model when the ratios are right; low variance when the model is."""
    w = np.cumprod(ratio, axis=1)
    before = np.concatenate([np.ones((w.shape[0], 1)), w[:, :-1]], axis=1)
    term = w * (reward - q_taken) + before * v_expected
    return (discounts(reward.shape[1], gamma) * np.where(mask, term, 0.0)).sum(axis=1)


def effective_sample_size(ratio: np.ndarray, mask: np.ndarray) -> float:
    """Kish's effective sample size of the whole-session weights, ``(sum w)^2 / sum w^2``:
    how many on-policy sessions the log is worth to the candidate (N when it is the logging
    policy; 1 when one session carries all the weight)."""
    w = np.prod(np.where(mask, ratio, 1.0), axis=1)
    s2 = float((w * w).sum())
    return float(w.sum() ** 2 / s2) if s2 > 0 else 0.0


def on_policy(reward: np.ndarray, mask: np.ndarray, gamma: float) -> np.ndarray:
    """(N,) each session's own discounted return: the logging policy's value is their mean."""
    return (discounts(reward.shape[1], gamma) * np.where(mask, reward, 0.0)).sum(axis=1)


def weighted_doubly_robust(reward: np.ndarray, ratio: np.ndarray, mask: np.ndarray,
                           gamma: float, q_taken: np.ndarray, v_expected: np.ndarray
                           ) -> tuple[float, np.ndarray]:
    """Weighted doubly robust (Thomas and Brunskill 2016): DR with each turn's weights
    normalised over the sessions, ``sum_t gamma^t sum_i (~w_it (r_it - q_it) + ~w_i,t-1
    v_it)``, ``~w_t = w_t / sum_i w_it`` (``~w_-1 = 1/N``). Biased like WIS, consistent, and
    far less variable than DR where the weights are large. Returns the estimate and each
    session's share times N (N,), whose sd over sqrt(N) is the interval's approximate
    standard error (the normalisation's own randomness left out)."""
    n = reward.shape[0]
    w = np.cumprod(ratio, axis=1) * mask
    total = w.sum(axis=0)
    wn = np.where(total > 0, w / np.where(total > 0, total, 1.0), 0.0)
    before = np.concatenate([np.full((n, 1), 1.0 / n), wn[:, :-1]], axis=1)
    term = wn * (reward - q_taken) + before * v_expected
    share = (discounts(reward.shape[1], gamma) * np.where(mask, term, 0.0)).sum(axis=1)
    return float(share.sum()), share * n
