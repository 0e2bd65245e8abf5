"""The enumeration of memoryless policies, compiled: every continuation valued by a backward
pass over sparse transition rows, states of identical rows sharing their values.

Self-contained (it calls no other compiled function of pwdsim), so numba's own check of this
file's timestamp is all its on-disk cache needs.
"""

from __future__ import annotations

import numpy as np

from pwdsim.sim.jit import njit


@njit(cache=True)
def best_continuation(succ, prob, count, er, cls, n_cls, outcome, first, weight, n_a, n_o,
                      turns, gamma):
    """The best deterministic memoryless policy, by enumeration in ``best_memoryless``'s
    order. S states, A actions, O observations (0: Q, seen only at a session's first turn).

    ``succ`` (S, A, K) int64 and ``prob`` (S, A, K): the successors of each state and action
    with positive probability, ``count`` (S, A) how many; ``er`` (S, A) expected rewards;
    ``cls`` (S,) a class per state, states of one class having the same rows of ``succ``,
    ``prob``, ``count`` and ``er`` (their values under an action are computed once a turn);
    ``outcome`` (S,) the observation of each state; ``first`` (F,) the start states and
    ``weight`` (F,) their probabilities. For each of the A^(O-1) actions after the
    observations 1..O-1 (the tail), the value from the second turn on by a backward pass of
    ``turns - 1`` turns, then the best first action exactly. Returns ``(value, policy (O,))``
    of the first best (a later one must beat it by more than 1e-12)."""
    n_s = er.shape[0]
    n_tails = n_a ** (n_o - 1)
    policy = np.zeros(n_o, dtype=np.int64)
    best_policy = np.zeros(n_o, dtype=np.int64)
    best_value = -np.inf
    v = np.zeros(n_s)
    nv = np.zeros(n_s)
    cache = np.zeros((n_cls, n_a))
    stamp = np.full((n_cls, n_a), -1, dtype=np.int64)
    step = 0
    for tail in range(n_tails):
        rest = tail
        for o in range(n_o - 1, 0, -1):  # the last observation's action varies fastest
            policy[o] = rest % n_a
            rest //= n_a
        for s in range(n_s):
            v[s] = 0.0
        for _ in range(turns - 1):
            step += 1
            for s in range(n_s):
                a = policy[outcome[s]]
                c = cls[s]
                if stamp[c, a] != step:
                    total = 0.0
                    for k in range(count[s, a]):
                        total += prob[s, a, k] * v[succ[s, a, k]]
                    cache[c, a] = er[s, a] + gamma * total
                    stamp[c, a] = step
                nv[s] = cache[c, a]
            for s in range(n_s):
                v[s] = nv[s]
        top = -np.inf
        arg = 0
        for a in range(n_a):
            q = 0.0
            for f in range(first.shape[0]):
                s = first[f]
                total = 0.0
                for k in range(count[s, a]):
                    total += prob[s, a, k] * v[succ[s, a, k]]
                q += weight[f] * (er[s, a] + gamma * total)
            if q > top:
                top = q
                arg = a
        if top > best_value + 1e-12:
            best_value = top
            for o in range(n_o):
                best_policy[o] = policy[o]
            best_policy[0] = arg
    return best_value, best_policy
