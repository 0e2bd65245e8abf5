"""Compiled building blocks shared by tabular learners: greedy choice and the Q-learning update.

Every function takes its random generator as an argument; none keeps state of its own.
"""

from __future__ import annotations

from pwdsim.sim.jit import njit


@njit(cache=True, inline="always")
def uniform_index(rng, n):
    """A uniform integer in ``0..n-1`` from one ``rng.random()``: ``floor(u * n)``.

    Not ``rng.integers``: numba's version allocates an array on every call, which costs more
    than a whole step. The bias of ``floor(u * n)`` is below ``n * 2**-53`` per value.
    """
    return min(int(rng.random() * n), n - 1)


@njit(cache=True, inline="always")
def epsilon_greedy(q, s, epsilon, rng):
    """With probability ``epsilon`` a uniform action among all of ``q[s]`` (the greedy one
    included), else a greedy one, ties broken uniformly at random. ``q``: (S, A). Draws one
    ``rng.random()``, then one more when exploring or when several actions tie for greedy."""
    if rng.random() < epsilon:
        return uniform_index(rng, q.shape[1])
    return greedy_uniform_ties(q, s, rng)


@njit(cache=True, inline="always")
def greedy_uniform_ties(q, s, rng):
    """A greedy action of ``q[s]`` (``q``: (S, A)), ties broken uniformly at random.

    Ties are exact equality. With one maximiser no random number is drawn; with ``k`` of them
    one ``uniform_index(rng, k)`` picks one of them, in index order, in index order.
    (Indexing ``q[s, a]`` rather than slicing ``q[s]`` keeps the compiled loop free of array
    views, which cost more than the rest of a step.)
    """
    n_actions = q.shape[1]
    best = q[s, 0]
    first = 0
    count = 1
    for a in range(1, n_actions):
        v = q[s, a]
        if v > best:
            best = v
            first = a
            count = 1
        elif v == best:
            count += 1
    if count == 1:
        return first
    k = uniform_index(rng, count)
    for a in range(first, n_actions):
        if q[s, a] == best:
            if k == 0:
                return a
            k -= 1
    return first  # unreachable


@njit(cache=True, inline="always")
def q_update(q, s, a, r, s2, done, alpha, gamma):
    """Apply ``q[s, a] += alpha * (r + gamma * max q[s2] - q[s, a])`` in place, the bootstrap
    term left out when ``s2`` is terminal (``done``). ``q``: (S, A). Returns the change."""
    target = r
    if not done:
        best = q[s2, 0]
        for b in range(1, q.shape[1]):
            if q[s2, b] > best:
                best = q[s2, b]
        target += gamma * best
    change = alpha * (target - q[s, a])
    q[s, a] += change
    return change


@njit(cache=True, inline="always")
def shaped_epsilon_greedy(q, s, epsilon, suggestion, consistency, rng):
    """Policy shaping (Griffith et al. 2013, "Policy Shaping: Integrating Human Feedback with
    Reinforcement Learning"): an action drawn from ``pi(a) ∝ pi_e(a) f(a)``, where ``pi_e``
    is the epsilon-greedy policy of ``q[s]`` (``q``: (S, A); ``epsilon / A`` each, plus
    ``(1 - epsilon) / k`` for each of the ``k`` greedy actions) and ``f`` the probability
    that each action is the best one given the caregiver's ``suggestion``: ``consistency``
    (C) for it, ``(1 - C) / (A - 1)`` for each other. The product is Bayes' rule for two
    independent sources of evidence about which action is best; with C = 1 the suggestion is
    always played, with C = 1 / A it is ignored. Draws one ``rng.random()``."""
    n_actions = q.shape[1]
    best = q[s, 0]
    count = 1
    for a in range(1, n_actions):
        v = q[s, a]
        if v > best:
            best = v
            count = 1
        elif v == best:
            count += 1
    other = (1.0 - consistency) / (n_actions - 1) if n_actions > 1 else 0.0
    total = 0.0
    for a in range(n_actions):
        w = epsilon / n_actions + ((1.0 - epsilon) / count if q[s, a] == best else 0.0)
        total += w * (consistency if a == suggestion else other)
    u = rng.random() * total
    if total <= 0.0:
        return suggestion
    running = 0.0
    last = suggestion
    for a in range(n_actions):
        w = epsilon / n_actions + ((1.0 - epsilon) / count if q[s, a] == best else 0.0)
        w *= consistency if a == suggestion else other
        if w > 0.0:
            running += w
            last = a
            if u < running:
                return a
    return last
