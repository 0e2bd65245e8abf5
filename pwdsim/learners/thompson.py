"""Thompson sampling with a Dirichlet posterior over each action's outcomes.

Assumes: nothing about how the outcomes' probabilities depend on the action; it knows the
reward of each outcome (the robot's designer wrote the reward function) and which states can
follow a state (after a question: no follow-up, relevant, irrelevant or no response).

Prior: for each (state s, action a), the outcome probabilities ``theta[s, a, :]`` over the
states that can follow s are ``Dirichlet(alpha0, ..., alpha0)``, ``alpha0 = thompson_prior``
(default 1: uniform on the simplex). Posterior: ``Dirichlet(alpha0 + counts)``, the counts of
each outcome seen after a in s (``stats[s, a, s']``).

Behaviour: in state s, draw ``theta[s, a] ~ Dirichlet(alpha[s, a])`` for every action
(normalised gamma variates, ``pwdsim.learners.posterior.gamma_variate``, in action then
outcome order), and take the action maximising ``sum_s' theta[s, a, s'] (R[s, a, s'] + gamma
V(s'))``, where ``V(s') = max Q[s']`` (0 at a terminal s'), the first of any ties. On the
paper's one-step episodes every s' is terminal, so this is exact Thompson sampling of the
12-armed bandit; on longer dialogues it bootstraps on the posterior means of the next state.

``Q[s, a]`` holds the posterior mean of that value (the prior mean before any data), from
which the engine reports the recommended action. Each decision draws one gamma variate per
action and outcome (48 on the paper's model), which makes it the slowest learner here.

Memory: ``stats[s, a]`` holds, for each next state s', the Dirichlet parameter (0 for a state
that cannot follow s), then the reward ``R[s, a, s']``, then 1 where s' is not terminal, then
the parameter's gamma constants ``(d, c)`` (``pwdsim.learners.posterior.gamma_constants``,
recomputed when its count changes rather than at each of the many draws): so
``Params`` holds numbers only (an array in it costs two atomic reference counts per call;
see ``thompson_structured``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from pwdsim.learners.posterior import gamma_constants, gamma_prepared

#: Not fixed: ``stats`` is (S, A, 5 S), made by ``memory``.
N_STATS = None


class Params(NamedTuple):
    """Thompson sampling's prior (the Dirichlet concentration per outcome) and discount."""

    prior: float
    gamma: float


def params(settings, model=None) -> Params:
    """The prior from the settings (``thompson_prior``, ``gamma``)."""
    return Params(float(settings.thompson_prior), float(settings.gamma))


def memory(params: Params, model) -> tuple[np.ndarray, np.ndarray]:
    """The prior and the known parts of ``model``: ``stats`` (S, A, 5 S) as the module says,
    with ``prior`` on each state that some action can lead to from s (not each action's
    probabilities); ``q`` (S, A) the prior mean of each action's value (by S backward
    sweeps, exact for an acyclic model; one suffices on one step)."""
    n = model.n_states
    terminal = np.asarray(model.terminal, dtype=bool)
    reward = np.asarray(model.reward, dtype=np.float64)
    follows = (np.asarray(model.transition) > 0).any(axis=1) & ~terminal[:, None]
    stats = np.zeros((n, model.n_actions, 5 * n))
    stats[:, :, :n] = np.where(follows[:, None, :], params.prior, 0.0)
    stats[:, :, n : 2 * n] = reward
    stats[:, :, 2 * n : 3 * n] = ~terminal
    refresh_constants(stats)
    alpha = stats[:, :, :n]
    weights = alpha / np.maximum(alpha.sum(axis=2, keepdims=True), 1e-300)
    q = np.zeros((n, model.n_actions))
    for _ in range(n):
        v = np.where(terminal, 0.0, q.max(axis=1))
        q = (weights * (reward + params.gamma * v[None, None, :])).sum(axis=2)
    return q, stats


def refresh_constants(stats: np.ndarray) -> None:
    """Recompute, in place, the gamma constants of every Dirichlet parameter of ``stats``
    (S, A, 5 S): after setting parameters by hand."""
    n = stats.shape[0]
    d = np.maximum(stats[:, :, :n], 1.0) - 1.0 / 3.0
    stats[:, :, 3 * n : 4 * n] = d
    stats[:, :, 4 * n :] = 1.0 / np.sqrt(9.0 * d)


@njit(cache=True, inline="always")
def _outcome_value(q, stats, s, a, j, gamma):
    """``R[s, a, j] + gamma V(j)``, ``V(j) = max q[j]``, 0 at a terminal ``j``."""
    n = q.shape[0]
    value = stats[s, a, n + j]
    if stats[s, a, 2 * n + j] > 0.0:
        best = q[j, 0]
        for b in range(1, q.shape[1]):
            if q[j, b] > best:
                best = q[j, b]
        value += gamma * best
    return value


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """The action of one posterior draw in ``s``. ``q``: (S, A), ``stats``: (S, A, 5 S)."""
    best = -math.inf
    choice = 0
    n = q.shape[0]
    for a in range(q.shape[1]):
        total = 0.0
        weighted = 0.0
        for j in range(n):
            alpha = stats[s, a, j]
            if alpha > 0.0:
                x = gamma_prepared(rng, alpha, stats[s, a, 3 * n + j], stats[s, a, 4 * n + j])
                total += x
                weighted += x * _outcome_value(q, stats, s, a, j, params.gamma)
        v = weighted / total
        if v > best:
            best = v
            choice = a
    return choice


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """Count outcome ``s2`` of (s, a) and set ``q[s, a]`` to its posterior mean value;
    returns the change to ``q[s, a]``."""
    stats[s, a, s2] += 1.0
    n = q.shape[0]
    d, c = gamma_constants(stats[s, a, s2])
    stats[s, a, 3 * n + s2] = d
    stats[s, a, 4 * n + s2] = c
    total = 0.0
    weighted = 0.0
    for j in range(q.shape[0]):
        alpha = stats[s, a, j]
        if alpha > 0.0:
            total += alpha
            weighted += alpha * _outcome_value(q, stats, s, a, j, params.gamma)
    change = weighted / total - q[s, a]
    q[s, a] += change
    return change
