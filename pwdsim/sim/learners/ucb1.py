"""UCB1 (Auer, Cesa-Bianchi and Fischer 2002): optimism in the face of uncertainty.

Behaviour: in state s, first each action once, in index order; then the action maximising
``Q[s, a] + width * sqrt(c ln t / n[s, a])``, where ``n[s, a]`` counts a's tries in s, ``t =
sum_a n[s, a]``, ``c = ucb_c`` (default 2, Auer et al.'s UCB1) and ``width`` the range of a
return (the model's largest minus smallest reward, times the longest episode: UCB1's bound is
for rewards in [0, 1], so the bonus is scaled to the rewards' range; 3.6 with the paper's
rewards, -0.6 to 3). Ties go to the lowest index. No random draw: UCB1 is deterministic given
the outcomes.

Update: the sample average, as ``epsilon_decay``. Q starts at 0; what the engine reports as
the policy is the greedy action of Q, the empirical best, not the optimistic one.
Its regret grows like log t, but with the bonus scaled to the full reward range it explores
for a long time when two actions are close.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.jit import njit

#: ``stats[s, a, 0]``: how many times a was taken in s.
N_STATS = 1


class Params(NamedTuple):
    """UCB1's hyperparameters: ``c`` and the return's range ``width``."""

    c: float
    width: float
    gamma: float


def params(settings, model=None) -> Params:
    """The hyperparameters from the settings (``ucb_c``, ``gamma``) and the reward range of
    ``model`` (``SettingsError`` without a model)."""
    if model is None:
        raise SettingsError("ucb1 scales its bonus to the model's rewards: it needs the model")
    live = np.asarray(model.reward)[~np.asarray(model.terminal)]
    width = float(live.max() - live.min()) * int(model.max_steps) if live.size else 0.0
    return Params(float(settings.ucb_c), width, float(settings.gamma))


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """The UCB1 action in ``s``. ``q``: (S, A), ``stats``: (S, A, 1) counts."""
    n_actions = q.shape[1]
    t = 0.0
    for a in range(n_actions):
        if stats[s, a, 0] == 0.0:
            return a
        t += stats[s, a, 0]
    scale = params.width * math.sqrt(params.c * math.log(t))
    best = -math.inf
    choice = 0
    for a in range(n_actions):
        v = q[s, a] + scale / math.sqrt(stats[s, a, 0])
        if v > best:
            best = v
            choice = a
    return choice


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
