"""Q-learning (Watkins), the paper's agent: off-policy, epsilon-greedy, constant step size.

Behaviour: with probability ``epsilon`` a uniform action among all actions (the greedy one
included), otherwise a greedy action, ties broken uniformly at random. Each decision draws one
``rng.random()``; then one more when exploring (the action), or when ``k > 1`` actions tie for
greedy (which of them). Update: ``Q[s, a] += alpha * (r + gamma * max Q[s'] - Q[s, a])``, with
``max Q[s'] = 0`` at a terminal ``s'``; Q starts at 0.
"""

from __future__ import annotations

from typing import NamedTuple

from pwdsim.sim.jit import njit
from pwdsim.sim.learners.tabular import epsilon_greedy, q_update, shaped_epsilon_greedy

N_STATS = 0


class Params(NamedTuple):
    """Q-learning's hyperparameters."""

    epsilon: float
    alpha: float
    gamma: float


def params(settings, model=None) -> Params:
    """The hyperparameters from the settings."""
    return Params(float(settings.epsilon), float(settings.alpha), float(settings.gamma))


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """An epsilon-greedy action in state ``s``. ``q``: (S, A); ``stats``: (S, A, 0), unused."""
    return epsilon_greedy(q, s, params.epsilon, rng)


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """The Q-learning update of ``q`` (S, A) in place; returns ``alpha * delta``."""
    return q_update(q, s, a, r, s2, done, params.alpha, params.gamma)


#: It can use a caregiver's suggestions (``select_advised``).
ADVICE = True


@njit(cache=True, inline="always")
def select_advised(q, stats, s, suggestion, consistency, params, rng):
    """The epsilon-greedy policy shaped by the caregiver's ``suggestion``
    (``pwdsim.sim.learners.tabular.shaped_epsilon_greedy``)."""
    return shaped_epsilon_greedy(q, s, params.epsilon, suggestion, consistency, rng)
