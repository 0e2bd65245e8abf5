"""The random baseline: uniformly random actions, learning Q with the Q-learning update.

Its behaviour ignores what it learns, but it still learns ``Q`` off-policy (from 0), so that
its V(Question) curve can be drawn beside Q-learning's, as in the paper's figure. Each decision
draws one ``rng.random()``.
"""

from __future__ import annotations

from typing import NamedTuple

from pwdsim.sim.jit import njit
from pwdsim.sim.learners.tabular import q_update, uniform_index

N_STATS = 0


class Params(NamedTuple):
    """The random baseline's hyperparameters (those of its Q update)."""

    alpha: float
    gamma: float


def params(settings, model=None) -> Params:
    """The hyperparameters from the settings."""
    return Params(float(settings.alpha), float(settings.gamma))


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """A uniformly random action. ``q``: (S, A); ``stats`` (S, A, 0) unused."""
    return uniform_index(rng, q.shape[1])


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """The Q-learning update of ``q`` (S, A) in place; returns ``alpha * delta``."""
    return q_update(q, s, a, r, s2, done, params.alpha, params.gamma)
