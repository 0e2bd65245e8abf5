"""Thompson sampling with a Dirichlet posterior over each action's outcomes.

Assumes: nothing about how the outcomes' probabilities depend on the action; it knows the
reward of each outcome (the robot's designer wrote the reward function) and which states can
follow a state (after a question: no follow-up, relevant, irrelevant or no response).

Prior: for each (state s, action a), the outcome probabilities ``theta[s, a, :]`` over the
states that can follow s are ``Dirichlet(alpha0, ..., alpha0)``, ``alpha0 = thompson_prior``
(default 1: uniform on the simplex). Posterior: ``Dirichlet(alpha0 + counts)``, the counts of
each outcome seen after a in s (``stats[s, a, s']``).

Behaviour: in state s, draw for every action the value ``sum_s' theta[s, a, s'] w[s, a, s']``
of a posterior draw of ``theta[s, a]``, ``w = R[s, a, s'] + gamma V(s')`` with ``V(s') =
max Q[s']`` (0 at a terminal s'), and take the action of the highest draw (the lowest index
of any ties). On the paper's one-step episodes every s' is terminal, so this is Thompson
sampling of the 12-armed bandit; on longer dialogues it bootstraps on the posterior means of
the next state. ``Q[s, a]`` holds the posterior mean of that value (the prior mean before any
data; on longer dialogues, with ``V(s')`` as of (s, a)'s last update, while each draw uses
the current ``V``), from which the engine reports the recommended action.

Draws, as in ``pwdsim.sim.learners.responses``: a posterior with fewer than
``thompson_exact_below`` pseudo-counts (prior plus outcomes) is drawn exactly, as normalised
gamma variates (``pwdsim.sim.learners.posterior``), one per outcome; from that many on, the value
is drawn from the normal with the Dirichlet value's mean and variance (one standard normal),
which it approaches as the counts grow. The normal draws come first; an action drawn exactly
is drawn only if its ceiling (its best outcome's ``w``) reaches the best value drawn so far,
since otherwise it cannot be chosen: the same choice without its gamma variates. The exact
draws matter: with normal draws throughout, the correct-policy rate of the two close cells
fell from 99.3% to 97.7% (mci/low) and from 99.6% to 98.8% (moderate/high) over 1,000 seeds.
They are also why this is the slowest learner: an action rarely tried stays below the
threshold all run (on the benchmark's person, 9 of the 12 actions end with fewer than 46
outcomes), and each of its draws takes four gamma variates, about 25 ns each.

Memory: ``stats[s, a]`` holds, for each next state s', the Dirichlet parameter (0 for a state
that cannot follow s), then the reward ``R[s, a, s']``, then 1 where s' is not terminal, then
the parameter's gamma constants ``(d, c)`` (``pwdsim.sim.learners.posterior.gamma_constants``,
recomputed when its count changes rather than at each of the many draws); after these 5 S
numbers, the pseudo-count ``alpha_0`` (``TOTAL``), 1 if some s' that can follow is not
terminal (``BOOTSTRAP``: then ``w`` moves with Q, and the moments and the ceiling are
computed at each draw), ``sum_j alpha_j R_j`` and ``sum_j alpha_j R_j^2`` (``WEIGHTED``,
``SQUARES``, kept as counts arrive) and from them the value's mean and sd, and its ceiling
(``MEAN``, ``SD``, ``CEILING``). ``Params`` holds numbers only (an array in it costs two
atomic reference counts per call; see ``pwdsim.sim.learners``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from pwdsim.sim.jit import njit
from pwdsim.sim.learners.posterior import gamma_constants, gamma_prepared

#: Not fixed: ``stats`` is (S, A, 5 S + 7), made by ``memory``.
N_STATS = None

#: Offsets, after the 5 S per-outcome numbers, of the per-action ones.
TOTAL, BOOTSTRAP, WEIGHTED, SQUARES, MEAN, SD, CEILING = range(7)


class Params(NamedTuple):
    """Thompson sampling's prior (the Dirichlet concentration per outcome), when draws stop
    being exact, and the discount."""

    prior: float
    exact_below: float
    gamma: float


def params(settings, model=None) -> Params:
    """The prior from the settings (``thompson_prior``, ``thompson_exact_below``, ``gamma``)."""
    return Params(float(settings.thompson_prior), float(settings.thompson_exact_below),
                  float(settings.gamma))


def memory(params: Params, model) -> tuple[np.ndarray, np.ndarray]:
    """The prior and the known parts of ``model``: ``stats`` (S, A, 5 S + 7) as the module
    says, with ``prior`` on each state that some action can lead to from s (not each action's
    probabilities); ``q`` (S, A) the prior mean of each action's value (by S backward sweeps,
    exact for an acyclic model; one suffices on one step)."""
    n = model.n_states
    terminal = np.asarray(model.terminal, dtype=bool)
    reward = np.asarray(model.reward, dtype=np.float64)
    follows = (np.asarray(model.transition) > 0).any(axis=1) & ~terminal[:, None]
    stats = np.zeros((n, model.n_actions, 5 * n + 7))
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
    """Recompute, in place, everything in ``stats`` (S, A, 5 S + 7) that follows from its
    Dirichlet parameters: after setting parameters by hand."""
    n = stats.shape[0]
    d = np.maximum(stats[:, :, :n], 1.0) - 1.0 / 3.0
    stats[:, :, 3 * n : 4 * n] = d
    stats[:, :, 4 * n : 5 * n] = 1.0 / np.sqrt(9.0 * d)
    alpha, reward, base = stats[:, :, :n], stats[:, :, n : 2 * n], 5 * n
    follows = alpha > 0
    stats[:, :, base + TOTAL] = alpha.sum(axis=2)
    stats[:, :, base + BOOTSTRAP] = (follows & (stats[:, :, 2 * n : 3 * n] > 0)).any(axis=2)
    stats[:, :, base + WEIGHTED] = (alpha * reward).sum(axis=2)
    stats[:, :, base + SQUARES] = (alpha * reward**2).sum(axis=2)
    ceiling = np.where(follows, reward, -np.inf).max(axis=2)
    stats[:, :, base + CEILING] = np.where(follows.any(axis=2), ceiling, 0.0)  # 0: nothing follows
    for s in range(n):
        for a in range(stats.shape[1]):
            if stats[s, a, base + TOTAL] > 0:
                _refresh_spread(stats, s, a)


@njit(cache=True, inline="always")
def _refresh_spread(stats, s, a):
    """(s, a)'s value's mean and sd from its sums: ``mean = W / alpha_0``, ``var = (Q /
    alpha_0 - mean^2) / (alpha_0 + 1)`` for ``W = sum_j alpha_j R_j``, ``Q = sum_j alpha_j
    R_j^2``: the variance of a linear function of a Dirichlet vector."""
    base = 5 * stats.shape[0]
    total = stats[s, a, base + TOTAL]
    mean = stats[s, a, base + WEIGHTED] / total
    stats[s, a, base + MEAN] = mean
    var = (stats[s, a, base + SQUARES] / total - mean * mean) / (total + 1.0)
    stats[s, a, base + SD] = math.sqrt(max(var, 0.0))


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


@njit(cache=True)
def live_moments(q, stats, s, a, gamma):
    """``(mean, sd, ceiling)`` of (s, a)'s value under its posterior with ``w`` from the
    current ``q``, for an action that bootstraps (``w`` moves with ``q``, so nothing can be
    kept). Not inlined: it is off the one-step path, and inlined its loops slowed the
    select around it threefold (measured)."""
    n = q.shape[0]
    total = stats[s, a, 5 * n + TOTAL]
    mean = 0.0
    ceiling = -math.inf
    for j in range(n):
        if stats[s, a, j] > 0.0:
            w = _outcome_value(q, stats, s, a, j, gamma)
            mean += stats[s, a, j] * w
            ceiling = max(ceiling, w)
    mean /= total
    spread = 0.0
    for j in range(n):
        if stats[s, a, j] > 0.0:
            gap = _outcome_value(q, stats, s, a, j, gamma) - mean
            spread += stats[s, a, j] * gap * gap
    return mean, math.sqrt(spread / total / (total + 1.0)), ceiling


@njit(cache=True)
def draw_exact(q, stats, s, a, gamma, rng):
    """The value of an exact posterior draw of ``theta[s, a]``: one gamma variate per outcome
    that can follow, normalised. Not inlined (as ``pwdsim.sim.learners.responses.draw_exact``):
    its acceptance loops slow the normal draws beside them."""
    n = q.shape[0]
    total = 0.0
    weighted = 0.0
    for j in range(n):
        alpha = stats[s, a, j]
        if alpha > 0.0:
            x = gamma_prepared(rng, alpha, stats[s, a, 3 * n + j], stats[s, a, 4 * n + j])
            total += x
            weighted += x * _outcome_value(q, stats, s, a, j, gamma)
    return weighted / total


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """The action of one posterior draw in ``s``. ``q``: (S, A), ``stats``: (S, A, 5 S + 7)."""
    base = 5 * q.shape[0]
    best = -math.inf
    choice = 0
    for a in range(q.shape[1]):
        if stats[s, a, base + TOTAL] >= params.exact_below:
            if stats[s, a, base + BOOTSTRAP] == 0.0:
                mean, sd = stats[s, a, base + MEAN], stats[s, a, base + SD]
            else:
                mean, sd, _ = live_moments(q, stats, s, a, params.gamma)
            v = mean + sd * rng.standard_normal()
            if v > best or (v == best and a < choice):
                best = v
                choice = a
    for a in range(q.shape[1]):
        if stats[s, a, base + TOTAL] < params.exact_below:
            if stats[s, a, base + BOOTSTRAP] == 0.0:
                ceiling = stats[s, a, base + CEILING]
            else:
                ceiling = live_moments(q, stats, s, a, params.gamma)[2]
            if ceiling >= best:
                v = draw_exact(q, stats, s, a, params.gamma, rng)
                if v > best or (v == best and a < choice):
                    best = v
                    choice = a
    return choice


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """Count outcome ``s2`` of (s, a) and set ``q[s, a]`` to its posterior mean value;
    returns the change to ``q[s, a]``."""
    n = q.shape[0]
    base = 5 * n
    stats[s, a, s2] += 1.0
    stats[s, a, base + TOTAL] += 1.0
    if stats[s, a, base + TOTAL] < params.exact_below:  # (read only below it, never recrossed)
        d, c = gamma_constants(stats[s, a, s2])
        stats[s, a, 3 * n + s2] = d
        stats[s, a, 4 * n + s2] = c
    if stats[s, a, base + BOOTSTRAP] == 0.0:
        reward = stats[s, a, n + s2]
        stats[s, a, base + WEIGHTED] += reward
        stats[s, a, base + SQUARES] += reward * reward
        _refresh_spread(stats, s, a)
        mean = stats[s, a, base + MEAN]
    else:
        mean = live_moments(q, stats, s, a, params.gamma)[0]
    change = mean - q[s, a]
    q[s, a] += change
    return change
