"""Epsilon-greedy with a decaying exploration rate and sample-average estimates.

Behaviour: the t-th decision made in state s (t = 1, 2, ...) explores with probability
``epsilon_t = min(1, c / t)``, ``c = epsilon_decay_scale`` (default 150: uniform throughout
the paper's first epoch, 0.1 at episode 1,500, 0.01 at its last); otherwise greedy, ties broken
uniformly at random. Draws as ``q_learning``: one ``rng.random()``, then one more when
exploring or when actions tie for greedy.

Update: the sample average, ``n[s, a] += 1``, ``Q[s, a] += (r + gamma * max Q[s'] - Q[s, a])
/ n[s, a]`` (``max Q[s'] = 0`` at a terminal s'). On one step Q[s, a] is exactly the mean of
the rewards a received (unbiased, its variance shrinking as 1/n, unlike a constant step's).
Exploration decaying as 1/t gives regret growing like log t when c is large enough for the
gaps (Auer et al. 2002, epsilon_n-greedy); with too small a c it can settle on a wrong action.
Q starts at 0; untried actions stay at 0.
"""

from __future__ import annotations

from typing import NamedTuple

from pwdsim.sim.jit import njit
from pwdsim.sim.learners.tabular import greedy_uniform_ties, uniform_index

#: ``stats[s, a, 0]``: how many times a was taken in s.
N_STATS = 1


class Params(NamedTuple):
    """epsilon-decay's hyperparameters."""

    scale: float
    gamma: float


def params(settings, model=None) -> Params:
    """The hyperparameters from the settings (``epsilon_decay_scale``, ``gamma``)."""
    return Params(float(settings.epsilon_decay_scale), float(settings.gamma))


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """An action in ``s`` exploring with probability ``min(1, scale / t)``. ``q``: (S, A),
    ``stats``: (S, A, 1) counts."""
    n_actions = q.shape[1]
    t = 1.0
    for a in range(n_actions):
        t += stats[s, a, 0]
    if rng.random() * t < params.scale:  # u < min(1, scale / t), without a division
        return uniform_index(rng, n_actions)
    return greedy_uniform_ties(q, s, rng)


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """The sample-average update of ``q`` (S, A) in place; returns its change."""
    stats[s, a, 0] += 1.0
    target = r
    if not done:
        best = q[s2, 0]
        for b in range(1, q.shape[1]):
            if q[s2, b] > best:
                best = q[s2, b]
        target += params.gamma * best
    change = (target - q[s, a]) / stats[s, a, 0]
    q[s, a] += change
    return change
