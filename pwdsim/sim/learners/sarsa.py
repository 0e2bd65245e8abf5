"""SARSA (Rummery and Niranjan): on-policy TD control, epsilon-greedy, constant step size.

Behaviour: epsilon-greedy exactly as ``q_learning`` (same draws). Update, for a transition
(s, a, r, s') followed by the action a' chosen in s': ``Q[s, a] += alpha * (r + gamma *
Q[s', a'] - Q[s, a])``; when s' is terminal, ``Q[s, a] += alpha * (r - Q[s, a])`` at once.

The engine calls ``update`` before the next action is chosen, so a non-terminal transition
waits: ``update`` records it in the memory of the state it led to (``stats[s', 0] = (1 + s *
A + a, r)``), and the next ``update``, made from s' with the action a' the policy chose
there, completes it first (with ``Q[s', a']`` before its own change, as in Sutton and Barto's
box) and then handles its own transition. An episode's last transition is terminal, so
nothing waits across episodes (``pwdsim.sim.model.mdp.episode_horizon`` bounds every episode of an
acyclic model, so none is cut short). ``update`` returns the sum of the changes it made.

On the paper's one-step episodes every transition is terminal, and SARSA is Q-learning: the
same actions, values and draws, bit for bit (a test checks it).
"""

from __future__ import annotations

from typing import NamedTuple

from pwdsim.sim.jit import njit
from pwdsim.sim.learners.tabular import epsilon_greedy, shaped_epsilon_greedy

#: ``stats[s, 0, :]``: (1 + flat index of the transition waiting for the action in s, or 0;
#: its reward). The other entries are unused.
N_STATS = 2


class Params(NamedTuple):
    """SARSA's hyperparameters."""

    epsilon: float
    alpha: float
    gamma: float


def params(settings, model=None) -> Params:
    """The hyperparameters from the settings (``epsilon``, ``alpha``, ``gamma``)."""
    return Params(float(settings.epsilon), float(settings.alpha), float(settings.gamma))


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """An epsilon-greedy action in state ``s`` (``q``: (S, A)), as Q-learning draws it."""
    return epsilon_greedy(q, s, params.epsilon, rng)


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """Complete the transition waiting for the action ``a`` taken in ``s``, then learn from
    (s, a, r, s2) or make it wait. ``q``: (S, A), ``stats``: (S, A, 2). Returns the sum of
    the changes made to ``q``."""
    n_actions = q.shape[1]
    total = 0.0
    waiting = stats[s, 0, 0]
    if waiting > 0.0:
        k = int(waiting) - 1
        ps = k // n_actions
        pa = k - ps * n_actions
        change = params.alpha * (stats[s, 0, 1] + params.gamma * q[s, a] - q[ps, pa])
        q[ps, pa] += change
        total += change
        stats[s, 0, 0] = 0.0
    if done:
        change = params.alpha * (r - q[s, a])
        q[s, a] += change
        total += change
    else:
        stats[s2, 0, 0] = 1.0 + s * n_actions + a
        stats[s2, 0, 1] = r
    return total


#: It can use a caregiver's suggestions (``select_advised``).
ADVICE = True


@njit(cache=True, inline="always")
def select_advised(q, stats, s, suggestion, consistency, params, rng):
    """The epsilon-greedy policy shaped by the caregiver's ``suggestion``
    (``pwdsim.sim.learners.tabular.shaped_epsilon_greedy``)."""
    return shaped_epsilon_greedy(q, s, params.epsilon, suggestion, consistency, rng)
