"""Discounted UCB (Garivier and Moulines 2011): UCB made for a person who changes.

Behaviour: as ``ucb1``, the action maximising ``Q[s, a] + width * sqrt(c ln t / n[s, a])``
(each action once first, ties to the lowest index), but the counts are discounted: every
decision made in state s multiplies all of s's counts by ``delta = ucb_discount`` before the
action taken is counted. ``t = sum_a n[s, a]`` then stays below ``1 / (1 - delta)``, so the
bonus never fades and the learner keeps checking actions it has not tried lately.

Update: the discounted sample average, ``Q[s, a] += (target - Q[s, a]) / n[s, a]`` with the
discounted count (the mean of the targets weighted by ``delta`` per decision since), so old
outcomes count less: an effective memory of about ``1 / (1 - delta)`` decisions in a state
(1,000 at the default 0.999). ``target = r + gamma * max Q[s']`` (``max Q[s'] = 0`` when the
episode ends). No random draw. On a person who does not change it behaves like a ``ucb1`` with
a bounded memory, so it pays for tracking by never settling.
"""

from __future__ import annotations

from typing import NamedTuple

from pwdsim.sim.jit import njit
from pwdsim.sim.learners import ucb1
from pwdsim.sim.learners.tabular import q_update

#: ``stats[s, a, 0]``: the discounted count of a's tries in s.
N_STATS = 1


class Params(NamedTuple):
    """Discounted UCB's hyperparameters: ``c``, the return's range ``width``, ``delta``."""

    c: float
    width: float
    gamma: float
    delta: float


def params(settings, model=None) -> Params:
    """``ucb1``'s parameters and ``ucb_discount``."""
    base = ucb1.params(settings, model)
    return Params(base.c, base.width, base.gamma, float(settings.ucb_discount))


#: The choice is UCB1's (``pwdsim.sim.learners.ucb1.select``): only the counts it reads differ.
#: The discounted counts never return to 0 once an action is tried (they fade toward it), and
#: the action just counted has at least 1, so ``ln t`` stays defined.
select = ucb1.select


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """Discount s's counts, count ``a``, and move ``q[s, a]`` to the discounted mean of its
    targets (``q_update`` with the step ``1 / n[s, a]``); returns the change."""
    for b in range(q.shape[1]):
        stats[s, b, 0] *= params.delta
    stats[s, a, 0] += 1.0
    return q_update(q, s, a, r, s2, done, 1.0 / stats[s, a, 0], params.gamma)
