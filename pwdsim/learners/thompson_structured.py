"""Thompson sampling that uses the dialogue's structure: responses depend on the difficulty.

Assumes (the paper's model, ``pwdsim.mdp``): after a follow-up question of difficulty d the
person responds relevantly, irrelevantly or not at all with probabilities ``theta_d`` that
depend on d only, not on how often the robot follows up; a follow-up happens with the chosen
rate, which the robot knows (it decides it). So the value of action (rate, d) is ``(1 - rate)
R_NF + rate * sum_o theta_d[o] R_o(d)``, and every response to a question of difficulty d
informs all the actions of that difficulty, whatever their rate: three unknown distributions
instead of twelve.

**It fails when responses depend on the rate** (a person who tires of frequent questions, or
warms to them): it keeps learning one ``theta_d`` from responses at different rates, and can
never recommend an intermediate rate, since its value model is linear in the rate (the best
rate is always the highest or the lowest). A test builds such a person and shows it settle on
the wrong action in every seed, where ``thompson`` finds the right one. Use ``thompson`` when
this assumption is in doubt.

Prior: ``theta_d ~ Dirichlet(alpha0, alpha0, alpha0)`` over (relevant, irrelevant, none),
``alpha0 = thompson_prior`` (default 1). Posterior: ``Dirichlet(alpha0 + counts_d)``, the
responses seen to questions of difficulty d; a step without a follow-up teaches nothing.

Behaviour: draw ``theta_d`` for each difficulty (3 gamma variates each, in difficulty order),
take the action maximising its value under the draw, the first of any ties. ``Q[Question,
a]`` holds the posterior mean value of every action (the prior mean before any data); the
engine reports the recommended action from it.

Only the paper's one-step dialogue (``pwdsim.mdp.compile_model``, actions rate-major) has
this structure: ``params`` refuses any other model with a ``SettingsError``.

Memory: besides the posterior, ``stats[Question, a]`` carries what the robot knows of action
a (its rate, and the reward of each outcome), so that the compiled loop reads no array out of
``Params``, which holds numbers only (an array in it costs two atomic reference counts per
call: measured, they took a decision from about 210 to 390 ns).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from pwdsim.errors import SettingsError
from pwdsim.learners.posterior import gamma_constants, gamma_prepared
from pwdsim.mdp import IRRELEVANT, NO_FOLLOW_UP, NO_RESPONSE, QUESTION, RELEVANT, STATES

#: The responses to a follow-up, in the order of ``theta_d``.
RESPONSES = (RELEVANT, IRRELEVANT, NO_RESPONSE)

#: ``stats[Question, a, :]``: the Dirichlet parameters of the responses to a's difficulty (kept
#: equal across the actions of one difficulty), then a's rate, its reward without a follow-up,
#: the reward of each response, and each response's gamma constants ``(d, c)``
#: (``pwdsim.learners.posterior.gamma_constants``), which change only when its count does.
N_STATS = 14
_RATE, _REWARD_NONE, _REWARD, _D, _C = 3, 4, 5, 8, 11


class Params(NamedTuple):
    """The prior, and the shape of the action grid (actions rate-major: action ``i_rate *
    n_difficulties + i_difficulty``)."""

    prior: float
    n_rates: int
    n_difficulties: int


def params(settings, model=None) -> Params:
    """The prior from the settings (``thompson_prior``) and the grid of ``model``, which must
    be the paper's one-step dialogue with its actions rate-major (``SettingsError``
    otherwise)."""
    if model is None or tuple(model.states) != STATES or model.start_state != QUESTION:
        raise SettingsError(
            "thompson-structured assumes the paper's one-step dialogue (states "
            f"{', '.join(STATES)}); use thompson for other models"
        )
    rates = list(dict.fromkeys(rate for rate, _ in model.actions))
    difficulties = list(dict.fromkeys(d for _, d in model.actions))
    if list(model.actions) != [(r, d) for r in rates for d in difficulties]:
        raise SettingsError("thompson-structured needs the actions as a rate-major grid of "
                            "(rate, difficulty) pairs, as pwdsim.mdp.compile_model makes them")
    return Params(float(settings.thompson_prior), len(rates), len(difficulties))


def memory(params: Params, model) -> tuple[np.ndarray, np.ndarray]:
    """The prior: ``stats`` (S, A, 8) with ``prior`` for every response of every action and
    the actions' known rates and rewards (from ``model``); ``q`` (S, A) the prior mean value
    of each action in Question (0 elsewhere)."""
    stats = np.zeros((model.n_states, model.n_actions, N_STATS))
    row = stats[QUESTION]
    row[:, : len(RESPONSES)] = params.prior
    row[:, _RATE] = [rate for rate, _ in model.actions]
    reward = np.asarray(model.reward)[QUESTION]
    row[:, _REWARD_NONE] = reward[:, NO_FOLLOW_UP]
    row[:, _REWARD:_D] = reward[:, list(RESPONSES)]
    d = np.maximum(params.prior, 1.0) - 1.0 / 3.0
    row[:, _D:_C] = d
    row[:, _C:] = 1.0 / np.sqrt(9.0 * d)
    q = np.zeros((model.n_states, model.n_actions))
    q[QUESTION] = _value(row, row[:, : len(RESPONSES)])
    return q, stats


def _value(row: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """``(1 - rate) R_NF + rate * sum_o w_o R_o / sum_o w_o`` per action; ``row`` (A, 8),
    ``weights`` (A, 3)."""
    response = (weights * row[:, _REWARD:_D]).sum(axis=1) / weights.sum(axis=1)
    return (1 - row[:, _RATE]) * row[:, _REWARD_NONE] + row[:, _RATE] * response


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """The action of one posterior draw. ``q``: (S, A), ``stats``: (S, A, 8)."""
    best = -math.inf
    choice = 0
    n_d = params.n_difficulties
    for d in range(n_d):
        x0 = gamma_prepared(rng, stats[s, d, 0], stats[s, d, _D], stats[s, d, _C])
        x1 = gamma_prepared(rng, stats[s, d, 1], stats[s, d, _D + 1], stats[s, d, _C + 1])
        x2 = gamma_prepared(rng, stats[s, d, 2], stats[s, d, _D + 2], stats[s, d, _C + 2])
        total = x0 + x1 + x2
        t0 = x0 / total
        t1 = x1 / total
        t2 = x2 / total
        for k in range(params.n_rates):
            a = k * n_d + d
            rate = stats[s, a, _RATE]
            response = (t0 * stats[s, a, _REWARD] + t1 * stats[s, a, _REWARD + 1]
                        + t2 * stats[s, a, _REWARD + 2])
            v = (1.0 - rate) * stats[s, a, _REWARD_NONE] + rate * response
            if v > best:
                best = v
                choice = a
    return choice


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """Count the response ``s2`` (if there was a follow-up) for every action of a's
    difficulty and set their ``q`` to the posterior mean; returns the sum of the changes."""
    if s2 == RELEVANT:
        o = 0
    elif s2 == IRRELEVANT:
        o = 1
    elif s2 == NO_RESPONSE:
        o = 2
    else:
        return 0.0
    total = 0.0
    n_d = params.n_difficulties
    d = a % n_d
    shape_d, shape_c = gamma_constants(stats[s, a, o] + 1.0)
    for k in range(params.n_rates):
        b = k * n_d + d
        stats[s, b, o] += 1.0
        stats[s, b, _D + o] = shape_d
        stats[s, b, _C + o] = shape_c
        c0 = stats[s, b, 0]
        c1 = stats[s, b, 1]
        c2 = stats[s, b, 2]
        response = (c0 * stats[s, b, _REWARD] + c1 * stats[s, b, _REWARD + 1]
                    + c2 * stats[s, b, _REWARD + 2]) / (c0 + c1 + c2)
        rate = stats[s, b, _RATE]
        value = (1.0 - rate) * stats[s, b, _REWARD_NONE] + rate * response
        total += value - q[s, b]
        q[s, b] = value
    return total
