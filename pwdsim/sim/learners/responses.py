"""The posterior over a person's responses per difficulty, shared by the structured samplers.

``thompson_structured`` and ``thompson_ordered`` both learn, for each difficulty d, the
probabilities ``theta_d`` of a relevant, irrelevant and no response to a follow-up of that
difficulty, with a Dirichlet posterior, and value action (rate, d) as ``(1 - rate) R_NF + rate
* sum_o theta_d[o] R_o(d)``. This module holds what they share: the memory layout, the draw of
``theta_d``, the choice of an action under a draw, the count of a response and, for the
ordered sampler, the weighted isotonic regression that imposes the paper's difficulty order.

Draws. A posterior with fewer than ``exact_below`` pseudo-counts (prior plus responses) is
drawn exactly, as normalised gamma variates (``pwdsim.sim.learners.posterior``); from that many on,
from the normal distribution with the Dirichlet's moments, which the posterior approaches as
its counts grow (Bernstein-von Mises). The unordered sampler's choice depends on a draw only
through what a response is worth, ``rho_d = sum_o theta_d[o] R_o(d)``, so it draws ``rho_d``
(one standard normal, ``refresh_response``); the ordered one needs the pair ``(theta_R,
theta_N)`` for its order check and draws it (two, ``refresh_normal``). The exact draws are
kept for small counts because there a normal's thin tails under-explore (measured: with
normal draws throughout, the correct-policy rate of the two close cells, mci/low and
moderate/high, fell to 97-98% over 300 seeds).

One draw per response. A step without a follow-up leaves the posterior as it was; the learner
then keeps the action of its last draw (``stats[s, 0, COMMIT]``) until a response arrives, so
that it draws once per response, not once per episode: Thompson sampling over what it learns
from. At a low rate this spends fewer episodes on the high rates a draw proposes (measured in
severe/high with exact draws, 300 seeds: a regret of 41 against 54 with a fresh draw every
episode) and draws 1/rate times less often.

Memory, ``stats[Question, a, :]`` (the kernel's (S, A, N_STATS) array; only row Question is
used):

- ``0:3``: in row d (the action of the first rate and difficulty d), the Dirichlet
  parameters of difficulty d over (relevant, irrelevant, none), and ``GAMMA_D``, ``GAMMA_C``
  their gamma constants; in every row a, a's rate, its reward without a follow-up and each
  response's reward;
- in the first ``n_difficulties`` rows (row d for difficulty d): ``NORMAL``, the five
  constants of d's normal approximation (``refresh_normal``, recomputed when d's counts
  change rather than at every draw); ``CEILING``, the highest value any action of d can have
  (at its best rate, every response the best-rewarded one); scratch ``THETA_R``, ``THETA_N``
  and ``DRAWN`` (the draw of d, and whether it was drawn), and ``ESTIMATE`` (the
  ``(theta_R, theta_N)`` behind d's ``q``, so that an update recomputes only the difficulties
  it moved); ``HIGH`` and ``LOW``, the actions of d at its highest and its lowest rate;
  ``RESPONSE``, the mean and sd of ``rho_d`` (``refresh_response``);
- ``stats[Question, 0, COMMIT]``: 1 + the action of the last draw, 0 when a new draw is due.
"""

from __future__ import annotations

import math

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.jit import njit
from pwdsim.sim.learners.posterior import gamma_constants, gamma_prepared
from pwdsim.sim.model.mdp import (
    IRRELEVANT,
    NO_FOLLOW_UP,
    NO_RESPONSE,
    QUESTION,
    RELEVANT,
    STATES,
)
from pwdsim.vocab import DIFFICULTIES

#: The responses to a follow-up, in the order of ``theta_d``.
RESPONSES = (RELEVANT, IRRELEVANT, NO_RESPONSE)

N_STATS = 30
RATE, REWARD_NONE, REWARD, GAMMA_D, GAMMA_C = 3, 4, 5, 8, 11
COMMIT, THETA_R, THETA_N, NORMAL, CEILING, DRAWN, ESTIMATE = 14, 15, 16, 17, 22, 23, 24
HIGH, LOW, RESPONSE = 26, 27, 28

#: How many joint draws the ordered sampler tries before projecting one onto the order (>= 2).
ORDER_TRIES = 8


def grid(model) -> tuple[int, int, list[str]]:
    """``(n_rates, n_difficulties, difficulties)`` of ``model``, which must be the paper's
    one-step dialogue with its actions a rate-major grid of (rate, difficulty) pairs
    (``SettingsError`` otherwise, naming ``thompson`` as the learner for other models)."""
    if model is None or tuple(model.states) != STATES or model.start_state != QUESTION:
        raise SettingsError(
            "the structured Thompson samplers assume the paper's one-step dialogue (states "
            f"{', '.join(STATES)}); use thompson for other models"
        )
    rates = list(dict.fromkeys(rate for rate, _ in model.actions))
    difficulties = list(dict.fromkeys(d for _, d in model.actions))
    if list(model.actions) != [(r, d) for r in rates for d in difficulties]:
        raise SettingsError("the structured Thompson samplers need the actions as a rate-major "
                            "grid of (rate, difficulty) pairs, as pwdsim.sim.model.mdp.compile_model "
                            "makes them")
    return len(rates), len(difficulties), difficulties


def check_difficulty_order(difficulties) -> None:
    """Raise ``SettingsError`` unless ``difficulties`` run from easier to harder."""
    ranks = [DIFFICULTIES.index(d) for d in difficulties]
    if ranks != sorted(ranks):
        raise SettingsError("thompson-ordered needs the difficulties listed from easier to "
                            f"harder ({', '.join(DIFFICULTIES)}); the settings list "
                            f"{', '.join(difficulties)}")


def memory(prior: float, model) -> tuple[np.ndarray, np.ndarray]:
    """The prior: ``stats`` (S, A, N_STATS) with ``prior`` for every response of every
    difficulty (in row d) and the actions' known rates and rewards (from ``model``); ``q``
    (S, A) the prior mean value of each action in Question (0 elsewhere)."""
    stats = np.zeros((model.n_states, model.n_actions, N_STATS))
    n_d = len(dict.fromkeys(d for _, d in model.actions))
    row = stats[QUESTION]
    row[:n_d, : len(RESPONSES)] = prior
    row[:, RATE] = [rate for rate, _ in model.actions]
    reward = np.asarray(model.reward)[QUESTION]
    outcomes = reward[:, [NO_FOLLOW_UP, *RESPONSES]].reshape(-1, n_d, 1 + len(RESPONSES))
    if (outcomes != outcomes[:1]).any():
        raise SettingsError("the structured Thompson samplers need each outcome's reward to "
                            "depend on the question's difficulty only, not on the rate")
    rates = row[:, RATE].reshape(-1, n_d)  # (rates, difficulties)
    row[:n_d, HIGH] = rates.argmax(axis=0) * n_d + np.arange(n_d)
    row[:n_d, LOW] = rates.argmin(axis=0) * n_d + np.arange(n_d)
    row[:, REWARD_NONE] = reward[:, NO_FOLLOW_UP]
    row[:, REWARD:GAMMA_D] = reward[:, list(RESPONSES)]
    refresh_constants(stats)
    best_response = row[:, REWARD:GAMMA_D].max(axis=1)
    ceiling = np.maximum(row[:, REWARD_NONE], best_response)  # linear in the rate: an end wins
    for d in range(n_d):
        row[d, CEILING] = ceiling[d::n_d].max()
    row[:n_d, ESTIMATE] = row[:n_d, NORMAL]  # the posterior means (refresh_constants)
    row[:n_d, ESTIMATE + 1] = row[:n_d, NORMAL + 2]
    q = np.zeros((model.n_states, model.n_actions))
    difficulty = np.arange(model.n_actions) % n_d
    estimate = row[difficulty, ESTIMATE], row[difficulty, ESTIMATE + 1]
    response = (estimate[0] * row[:, REWARD] + (1 - estimate[0] - estimate[1]) * row[:, REWARD + 1]
                + estimate[1] * row[:, REWARD + 2])
    q[QUESTION] = row[:, REWARD_NONE] + row[:, RATE] * (response - row[:, REWARD_NONE])
    return q, stats


def refresh_constants(stats: np.ndarray) -> None:
    """Recompute, in place, the gamma constants of every Dirichlet parameter in ``stats`` and
    the normal constants of every row (after setting parameters by hand)."""
    d = np.maximum(stats[..., : len(RESPONSES)], 1.0) - 1.0 / 3.0
    stats[..., GAMMA_D:GAMMA_C] = d
    stats[..., GAMMA_C:COMMIT] = 1.0 / np.sqrt(9.0 * d)
    for s in range(stats.shape[0]):
        for row in range(stats.shape[1]):
            if stats[s, row, : len(RESPONSES)].sum() > 0:
                refresh_normal(stats, s, row)
                refresh_response(stats, s, row)


@njit(cache=True, inline="always")
def refresh_means(stats, s, d):
    """Recompute difficulty ``d``'s posterior means of ``theta_R`` and ``theta_N`` (the first
    and third ``NORMAL`` constants) from its Dirichlet parameters; returns ``(alpha_0, m_r,
    m_n)``."""
    a_r = stats[s, d, 0]
    a_n = stats[s, d, 2]
    total = a_r + stats[s, d, 1] + a_n
    m_r = a_r / total
    m_n = a_n / total
    stats[s, d, NORMAL] = m_r
    stats[s, d, NORMAL + 2] = m_n
    return total, m_r, m_n


@njit(cache=True, inline="always")
def refresh_normal(stats, s, d):
    """Recompute difficulty ``d``'s normal approximation from its Dirichlet parameters: the
    means of ``theta_R`` and ``theta_N``, the sd of ``theta_R``, and the regression slope and
    residual sd of ``theta_N`` on it, from the Dirichlet's covariance ``(diag(m) - m m^T) /
    (alpha_0 + 1)``."""
    total, m_r, m_n = refresh_means(stats, s, d)
    scale = 1.0 / (total + 1.0)
    var_r = m_r * (1.0 - m_r) * scale
    var_n = m_n * (1.0 - m_n) * scale
    sd_r = math.sqrt(var_r)
    slope = -m_r * m_n * scale / sd_r if sd_r > 0.0 else 0.0  # cov / sd_r
    stats[s, d, NORMAL + 1] = sd_r
    stats[s, d, NORMAL + 3] = slope
    stats[s, d, NORMAL + 4] = math.sqrt(max(var_n - slope * slope, 0.0))


@njit(cache=True, inline="always")
def refresh_response(stats, s, d):
    """Recompute the mean and sd of what a response to difficulty ``d`` is worth, ``rho_d =
    sum_o theta_d[o] R_o(d)``, under d's posterior (``RESPONSE``, ``RESPONSE + 1``), from its
    means: ``sum_o m_o R_o`` and ``(sum_o m_o R_o^2 - mean^2) / (alpha_0 + 1)``,
    the moments of a linear function of a Dirichlet vector. The unordered sampler's choice
    depends on a draw through ``rho_d`` only, so it draws ``rho_d`` from this normal: one
    standard normal where the pair ``(theta_R, theta_N)`` takes two, with the same law (a
    linear function of that pair's normal). Refreshes the means too (``refresh_means``)."""
    total, m_r, m_n = refresh_means(stats, s, d)
    m_i = 1.0 - m_r - m_n
    r_r = stats[s, d, REWARD]
    r_i = stats[s, d, REWARD + 1]
    r_n = stats[s, d, REWARD + 2]
    mean = m_r * r_r + m_i * r_i + m_n * r_n
    second = m_r * r_r * r_r + m_i * r_i * r_i + m_n * r_n * r_n
    stats[s, d, RESPONSE] = mean
    stats[s, d, RESPONSE + 1] = math.sqrt(max(second - mean * mean, 0.0) / (total + 1.0))


@njit(cache=True, inline="always")
def is_exact(stats, s, d, exact_below):
    """Whether difficulty ``d``'s posterior has fewer than ``exact_below`` pseudo-counts."""
    return stats[s, d, 0] + stats[s, d, 1] + stats[s, d, 2] < exact_below


@njit(cache=True, inline="always")
def draw_normal(stats, s, d, rng):
    """A draw of difficulty ``d``'s ``(theta_R, theta_N)`` from the normal with its
    Dirichlet's mean and covariance (two standard normals)."""
    z_r = rng.standard_normal()
    z_n = rng.standard_normal()
    theta_r = stats[s, d, NORMAL] + stats[s, d, NORMAL + 1] * z_r
    return theta_r, (stats[s, d, NORMAL + 2] + stats[s, d, NORMAL + 3] * z_r
                     + stats[s, d, NORMAL + 4] * z_n)


@njit(cache=True)
def draw_exact(stats, s, d, rng):
    """An exact draw of difficulty ``d``'s ``(theta_R, theta_N)``: three normalised gamma
    variates. A function of its own, not inlined: inlined, its
    acceptance loops made the normal draws beside them four times slower (measured: 110
    against 27 ns for three normal draws)."""
    x_r = gamma_prepared(rng, stats[s, d, 0], stats[s, d, GAMMA_D], stats[s, d, GAMMA_C])
    x_i = gamma_prepared(rng, stats[s, d, 1], stats[s, d, GAMMA_D + 1], stats[s, d, GAMMA_C + 1])
    x_n = gamma_prepared(rng, stats[s, d, 2], stats[s, d, GAMMA_D + 2], stats[s, d, GAMMA_C + 2])
    x = x_r + x_i + x_n
    return x_r / x, x_n / x


@njit(cache=True, inline="always")
def is_ordered(stats, s, n_d):
    """Whether, among the difficulties drawn (``DRAWN``), ``theta_R`` never rises and
    ``theta_N`` never falls with difficulty."""
    previous = -1
    for d in range(n_d):
        if stats[s, d, DRAWN] == 0.0:
            continue
        if previous >= 0 and (stats[s, d, THETA_R] > stats[s, previous, THETA_R]
                              or stats[s, d, THETA_N] < stats[s, previous, THETA_N]):
            return False
        previous = d
    return True


@njit(cache=True)
def pooled(x0, x1, x2, w0, w1, w2, n_d):
    """Weighted isotonic regression of ``(x0, x1, x2)`` (the first ``n_d``; ``n_d <= 3``, as
    ``pwdsim.vocab.DIFFICULTIES``), non-decreasing, with weights ``(w0, w1, w2)``: by pooling
    adjacent violators, written out for three points. It runs only when the pooling changes,
    so it is kept out of line, and it takes numbers only: an out-of-line function taking the
    memory arrays slowed the update around it from 104 to 185 ns (measured)."""
    if n_d < 3:
        x2 = math.inf
    if n_d < 2 or x0 <= x1 <= x2:
        return x0, x1, x2
    if x0 > x1:
        x0 = x1 = (w0 * x0 + w1 * x1) / (w0 + w1)
        if x1 > x2:
            x0 = x1 = x2 = (w0 * x0 + w1 * x1 + w2 * x2) / (w0 + w1 + w2)
    else:  # x1 > x2
        x1 = x2 = (w1 * x1 + w2 * x2) / (w1 + w2)
        if x0 > x1:
            x0 = x1 = x2 = (w0 * x0 + (w1 + w2) * x1) / (w0 + w1 + w2)
    return x0, x1, x2


@njit(cache=True, inline="always")
def isotonic(stats, s, n_d, col):
    """Impose the difficulty order on the pairs ``(stats[s, d, col], stats[s, d, col + 1])``
    = ``(theta_R, theta_N)`` of every difficulty, in place: ``theta_R`` non-increasing and
    ``theta_N`` non-decreasing in d, each the weighted isotonic regression (``pooled``) with
    each difficulty weighing its pseudo-counts (its posterior's precision, up to a constant).
    """
    w0 = stats[s, 0, 0] + stats[s, 0, 1] + stats[s, 0, 2]
    w1 = stats[s, 1, 0] + stats[s, 1, 1] + stats[s, 1, 2] if n_d > 1 else 0.0
    w2 = stats[s, 2, 0] + stats[s, 2, 1] + stats[s, 2, 2] if n_d > 2 else 0.0
    for k in range(2):
        sign = -1.0 if k == 0 else 1.0
        x0 = sign * stats[s, 0, col + k]
        x1 = sign * stats[s, 1, col + k] if n_d > 1 else 0.0
        x2 = sign * stats[s, 2, col + k] if n_d > 2 else 0.0
        x0, x1, x2 = pooled(x0, x1, x2, w0, w1, w2, n_d)
        stats[s, 0, col + k] = sign * x0
        if n_d > 1:
            stats[s, 1, col + k] = sign * x1
        if n_d > 2:
            stats[s, 2, col + k] = sign * x2


@njit(cache=True, inline="always")
def stays_alone(stats, s, n_d, d):
    """Whether difficulty ``d``'s new posterior means (``NORMAL``) are in order with its
    neighbours' estimates (``ESTIMATE``): then, if d was a block of its own in both isotonic
    regressions before its count changed, it is one after, every other block keeps its
    inputs and so its value, and d's estimate is its mean (the unique solution: each block
    is the weighted mean of its members, and the blocks are in order)."""
    m_r = stats[s, d, NORMAL]
    m_n = stats[s, d, NORMAL + 2]
    if d > 0 and (stats[s, d - 1, ESTIMATE] < m_r or stats[s, d - 1, ESTIMATE + 1] > m_n):
        return False
    if d < n_d - 1 and (m_r < stats[s, d + 1, ESTIMATE] or m_n > stats[s, d + 1, ESTIMATE + 1]):
        return False
    return True


@njit(cache=True, inline="always")
def response_value(stats, s, d, theta_r, theta_n):
    """The expected reward of a response to a question of difficulty ``d`` under ``(theta_R,
    theta_N)``: ``theta_R R_R + theta_I R_I + theta_N R_N``, ``theta_I = 1 - theta_R -
    theta_N``. (A response's reward depends on the difficulty only: row d's serve every rate.)"""
    return (theta_r * stats[s, d, REWARD] + (1.0 - theta_r - theta_n) * stats[s, d, REWARD + 1]
            + theta_n * stats[s, d, REWARD + 2])


@njit(cache=True, inline="always")
def action_value(stats, s, a, response):
    """Action a's value when a response is worth ``response``: ``(1 - rate) R_NF + rate *
    response``."""
    none = stats[s, a, REWARD_NONE]
    return none + stats[s, a, RATE] * (response - none)


@njit(cache=True, inline="always")
def best_of(stats, s, n_d, d, response, best, choice):
    """``(best, choice)`` after considering every rate of difficulty ``d`` when a response to
    it is worth ``response``: the highest value, and the lowest action index of any tie. An
    action's value is linear in its rate (``action_value``), so the best rate of d is its
    highest when a response is worth more than no follow-up, its lowest when less, and any
    when the same (then the first, action d); only that action is valued."""
    none = stats[s, d, REWARD_NONE]
    if response > none:
        a = int(stats[s, d, HIGH])
    elif response < none:
        a = int(stats[s, d, LOW])
    else:
        a = d
    v = action_value(stats, s, a, response)
    if v > best or (v == best and a < choice):
        return v, a
    return best, choice


@njit(cache=True, inline="always")
def draw(stats, s, n_d, exact_below, ordered, every, rng):
    """One draw: ``(best, choice)``, the highest value under it and its action (the lowest
    index of any ties). The difficulties drawn from their normal approximation come first;
    one drawn exactly is drawn only if its ``CEILING`` reaches the best value so far (or
    ``every``). ``ordered``: each difficulty's draw is kept in ``THETA_R``, ``THETA_N``, and
    ``DRAWN`` says which were drawn, for the order check."""
    best = -math.inf
    choice = 0
    for d in range(n_d):
        if ordered:
            stats[s, d, DRAWN] = 0.0
        if not is_exact(stats, s, d, exact_below):
            if ordered:
                theta_r, theta_n = draw_normal(stats, s, d, rng)
                stats[s, d, THETA_R] = theta_r
                stats[s, d, THETA_N] = theta_n
                stats[s, d, DRAWN] = 1.0
                response = response_value(stats, s, d, theta_r, theta_n)
            else:
                z = rng.standard_normal()
                response = stats[s, d, RESPONSE] + stats[s, d, RESPONSE + 1] * z
            best, choice = best_of(stats, s, n_d, d, response, best, choice)
    for d in range(n_d):
        if is_exact(stats, s, d, exact_below) and (every or stats[s, d, CEILING] >= best):
            theta_r, theta_n = draw_exact(stats, s, d, rng)
            if ordered:
                stats[s, d, THETA_R] = theta_r
                stats[s, d, THETA_N] = theta_n
                stats[s, d, DRAWN] = 1.0
            best, choice = best_of(stats, s, n_d, d, response_value(stats, s, d, theta_r, theta_n),
                                   best, choice)
    return best, choice


@njit(cache=True)
def redraw_in_order(stats, s, n_d, exact_below, rng):
    """The choice of tries 2 to ``ORDER_TRIES`` of the ordered sampler's joint draw, after a
    first try out of order: the first in order, else the last (which draws every difficulty)
    projected onto the order. Not inlined: it is the rare case (1.5% of decisions on the
    benchmark's person, counted over 3 replicas)."""
    for attempt in range(1, ORDER_TRIES):
        _, choice = draw(stats, s, n_d, exact_below, True, attempt == ORDER_TRIES - 1, rng)
        if is_ordered(stats, s, n_d):
            return choice
    isotonic(stats, s, n_d, THETA_R)
    best = -math.inf
    for d in range(n_d):
        best, choice = best_of(stats, s, n_d, d, response_value(stats, s, d, stats[s, d, THETA_R],
                                                                stats[s, d, THETA_N]), best, choice)
    return choice


@njit(cache=True, inline="always")
def select(stats, s, n_d, exact_below, ordered, rng):
    """The action of the last draw if no response has come since, else of a new draw: the
    action of highest value under it, the lowest index of any ties.

    Unordered, the difficulties drawn from their normal approximation come first; one whose
    posterior is drawn exactly is drawn only if its ``CEILING`` (its best value under any
    response probabilities) exceeds the best value so far, since otherwise it cannot be
    chosen: the same choice, without its three gamma variates (a rarely asked difficulty,
    whose small posterior is drawn exactly, is often out of reach).

    ``ordered``: a joint draw, accepted when in the difficulty order, by up to
    ``ORDER_TRIES`` tries, the last drawing every difficulty and projected onto the order if
    it is not. Difficulties out of reach of the normal draws are skipped as above and the
    order is checked among those drawn. This is an approximation: it leaves out how a skipped
    difficulty's order constraint would have reweighted the others, and since skipping
    depends on how good the other draws are, it leans slightly towards optimistic draws (in a
    case built to stress it, a wide easy posterior of which only 7% of draws were in order,
    a choice share of 0.9982 against 0.9945 for drawing everything). It saves the many tries
    a wide posterior takes to land in order: on moderate/high, without it, the sampler took
    about 20 times Q-learning's time per episode, with it about 4.
    """
    kept = stats[s, 0, COMMIT]
    if kept > 0.0:
        return int(kept) - 1
    _, choice = draw(stats, s, n_d, exact_below, ordered, False, rng)
    if ordered and not is_ordered(stats, s, n_d):
        choice = redraw_in_order(stats, s, n_d, exact_below, rng)
    stats[s, 0, COMMIT] = choice + 1.0
    return choice


@njit(cache=True, inline="always")
def update(q, stats, s, a, s2, n_rates, n_d, exact_below, ordered):
    """Count the response ``s2`` (if there was a follow-up) in the posterior of a's difficulty,
    call for a new draw, and set ``q`` to the posterior mean values (``ordered``: of the
    isotonic regression of the means, for every difficulty); returns the sum of the changes
    to ``q``."""
    if s2 == RELEVANT:
        o = 0
    elif s2 == IRRELEVANT:
        o = 1
    elif s2 == NO_RESPONSE:
        o = 2
    else:
        return 0.0
    stats[s, 0, COMMIT] = 0.0
    d = a % n_d
    was_alone = (stats[s, d, ESTIMATE] == stats[s, d, NORMAL]
                 and stats[s, d, ESTIMATE + 1] == stats[s, d, NORMAL + 2])
    stats[s, d, o] += 1.0
    if is_exact(stats, s, d, exact_below):
        stats[s, d, GAMMA_D + o], stats[s, d, GAMMA_C + o] = gamma_constants(stats[s, d, o])
        refresh_means(stats, s, d)
    elif ordered:  # (the gamma constants are only read below exact_below, never recrossed)
        refresh_normal(stats, s, d)
    else:
        refresh_response(stats, s, d)
    first, stop = d, d + 1  # the difficulties whose estimate may have moved
    if ordered and not (was_alone and stays_alone(stats, s, n_d, d)):
        for e in range(n_d):
            stats[s, e, THETA_R] = stats[s, e, NORMAL]
            stats[s, e, THETA_N] = stats[s, e, NORMAL + 2]
        isotonic(stats, s, n_d, THETA_R)
        first, stop = 0, n_d
    else:
        stats[s, d, THETA_R] = stats[s, d, NORMAL]
        stats[s, d, THETA_N] = stats[s, d, NORMAL + 2]
    change = 0.0
    for e in range(first, stop):
        theta_r = stats[s, e, THETA_R]
        theta_n = stats[s, e, THETA_N]
        if theta_r != stats[s, e, ESTIMATE] or theta_n != stats[s, e, ESTIMATE + 1]:
            change += set_estimate(q, stats, s, n_rates, n_d, e, theta_r, theta_n)
    return change


@njit(cache=True, inline="always")
def set_estimate(q, stats, s, n_rates, n_d, d, theta_r, theta_n):
    """Set difficulty ``d``'s estimate to ``(theta_r, theta_n)`` and its actions' ``q`` to
    their values under it; returns the sum of the changes to ``q``."""
    stats[s, d, ESTIMATE] = theta_r
    stats[s, d, ESTIMATE + 1] = theta_n
    response = response_value(stats, s, d, theta_r, theta_n)
    change = 0.0
    for k in range(n_rates):
        b = k * n_d + d
        value = action_value(stats, s, b, response)
        change += value - q[s, b]
        q[s, b] = value
    return change
