"""The enumeration of memoryless policies, compiled: every continuation valued by a backward
pass over sparse transition rows, states of identical rows sharing their values.

Self-contained (it calls no other compiled function of pwdsim), so numba's own check of this
file's timestamp is all its on-disk cache needs.
"""

from __future__ import annotations

import numpy as np

from pwdsim.sim.jit import njit


@njit(cache=True)
def _backward(succ, prob, count, er, cls, outcome, policy, turns, gamma, cache, stamp, step,
              hist):
    """The backward pass of ``policy`` (O,) over ``turns - 1`` turns: ``hist[j]`` (S,) the
    values with j turns to go (``hist[0]`` zeros). Returns the last stamp used."""
    n_s = er.shape[0]
    for s in range(n_s):
        hist[0, s] = 0.0
    for j in range(1, turns):
        step += 1
        for s in range(n_s):
            a = policy[outcome[s]]
            c = cls[s]
            if stamp[c, a] != step:
                total = 0.0
                for k in range(count[s, a]):
                    total += prob[s, a, k] * hist[j - 1, succ[s, a, k]]
                cache[c, a] = er[s, a] + gamma * total
                stamp[c, a] = step
            hist[j, s] = cache[c, a]
    return step


@njit(cache=True)
def _first(succ, prob, count, er, first, weight, v, n_a, gamma):
    """The best first action from the start states over the values ``v`` (S,) of the second
    turn on: ``(value, action)`` (the lowest index among exact ties)."""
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
    return top, arg


@njit(cache=True)
def best_continuation(succ, prob, count, er, cls, n_cls, outcome, first, weight, n_a, n_o,
                      turns, gamma, leads_last):
    """The best deterministic memoryless policy, by enumeration in ``best_memoryless``'s
    order. S states, A actions, O observations (0: Q, seen only at a session's first turn).

    ``succ`` (S, A, K) int64 and ``prob`` (S, A, K): the successors of each state and action
    with positive probability, ``count`` (S, A) how many; ``er`` (S, A) expected rewards;
    ``cls`` (S,) a class per state, states of one class having the same rows of ``succ``,
    ``prob``, ``count`` and ``er`` (their values under an action are computed once a turn);
    ``outcome`` (S,) the observation of each state; ``first`` (F,) the start states and
    ``weight`` (F,) their probabilities; ``leads_last`` (A,) whether an action can lead to a
    state of the last observation (``CG``: only the call does). For each of the A^(O-1)
    actions after the observations 1..O-1 (the tail), the value from the second turn on by a
    backward pass of ``turns - 1`` turns, then the best first action exactly.

    The shortcut: when no action after the observations 1..O-2 leads to the last one, the
    values of the other states do not depend on the action after the last observation, so for
    each such action only the last observation's states are backed up again (over the stored
    values of the others): the same operations on the same numbers, so the same values bit
    for bit. Returns ``(value, policy (O,), tails (A^(O-1),))``: the first best (a later one
    must beat it by more than 1e-12), and each tail's value with its best first action (in
    enumeration order: the action after the last observation varies fastest)."""
    n_s = er.shape[0]
    policy = np.zeros(n_o, dtype=np.int64)
    best_policy = np.zeros(n_o, dtype=np.int64)
    best_value = -np.inf
    hist = np.zeros((max(turns, 1), n_s))
    cur = np.zeros(n_s)
    nxt = np.zeros(n_s)
    cache = np.zeros((n_cls, n_a))
    stamp = np.full((n_cls, n_a), -1, dtype=np.int64)
    step = 0
    last = n_o - 1
    tails = np.zeros(n_a ** (n_o - 1))
    for prefix in range(n_a ** (n_o - 2)):
        rest = prefix
        free = True  # no action after 1..O-2 leads to the last observation
        for o in range(n_o - 2, 0, -1):
            policy[o] = rest % n_a
            rest //= n_a
            if leads_last[policy[o]]:
                free = False
        for a_last in range(n_a):
            policy[last] = a_last
            if a_last == 0 or not free:
                step = _backward(succ, prob, count, er, cls, outcome, policy, turns, gamma,
                                 cache, stamp, step, hist)
                v = hist[turns - 1] if turns > 0 else hist[0]
            else:
                for s in range(n_s):
                    cur[s] = 0.0
                for j in range(1, turns):
                    for s in range(n_s):
                        nxt[s] = hist[j, s]
                    for s in range(n_s):
                        if outcome[s] == last:
                            total = 0.0
                            for k in range(count[s, a_last]):
                                total += prob[s, a_last, k] * cur[succ[s, a_last, k]]
                            nxt[s] = er[s, a_last] + gamma * total
                    for s in range(n_s):
                        cur[s] = nxt[s]
                v = cur
            top, arg = _first(succ, prob, count, er, first, weight, v, n_a, gamma)
            tails[prefix * n_a + a_last] = top
            if top > best_value + 1e-12:
                best_value = top
                for o in range(n_o):
                    best_policy[o] = policy[o]
                best_policy[0] = arg
    return best_value, best_policy, tails
