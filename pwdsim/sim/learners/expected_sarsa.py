"""Expected SARSA (van Seijen et al.): TD control toward the policy's expected next value.

Behaviour: epsilon-greedy exactly as ``q_learning`` (same draws). Update: ``Q[s, a] += alpha
* (r + gamma * sum_a' pi(a' | s') Q[s', a'] - Q[s, a])``, where pi is that same epsilon-greedy
policy: ``epsilon / A`` on every action plus ``(1 - epsilon) / k`` on each of the ``k``
actions tied for greedy (ties are exact equality, as the behaviour breaks them); the
bootstrap term is 0 at a terminal s'. No random draw.

On the paper's one-step episodes every s' is terminal, and Expected SARSA is Q-learning: the
same actions, values and draws, bit for bit (a test checks it).
"""

from __future__ import annotations

from typing import NamedTuple

from pwdsim.sim.jit import njit
from pwdsim.sim.learners.tabular import epsilon_greedy

N_STATS = 0


class Params(NamedTuple):
    """Expected SARSA's hyperparameters."""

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
def expected_value(q, s, epsilon):
    """``sum_a pi(a | s) q[s, a]`` under epsilon-greedy with uniform ties. ``q``: (S, A)."""
    n_actions = q.shape[1]
    best = q[s, 0]
    for a in range(1, n_actions):
        if q[s, a] > best:
            best = q[s, a]
    total = 0.0
    for a in range(n_actions):
        total += q[s, a]
    # the k tied actions share 1 - epsilon and all have the value best: (1 - epsilon) * best
    return epsilon * total / n_actions + (1.0 - epsilon) * best


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """The Expected SARSA update of ``q`` (S, A) in place; returns ``alpha * delta``."""
    target = r
    if not done:
        target += params.gamma * expected_value(q, s2, params.epsilon)
    change = params.alpha * (target - q[s, a])
    q[s, a] += change
    return change
