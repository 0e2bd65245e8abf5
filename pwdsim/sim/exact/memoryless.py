"""The best robot that acts on the last outcome alone: every memoryless policy, valued exactly.

The paper's robot chooses its follow-up from the last outcome (Q at a session's first turn,
then NF, RR, IR, NR): five observations, 12 actions, so 12^5 = 248,832 deterministic policies.
Each is valued exactly (a backward pass over the true states of the session, no simulation) and
the best is kept. Memoryless policies of a POMDP can need randomness to be optimal (Singh,
Jaakkola and Jordan 1994); this enumerates the deterministic ones, and says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


#: Policies valued per block of the enumeration.
BLOCK = 8192


@dataclass(frozen=True, eq=False)
class MemorylessBest:
    """``policy`` (O,) the action after each observation (``pwdsim.sim.model.mdp.STATES`` order),
    ``value`` its expected session return from the start, ``count`` the policies valued."""

    policy: np.ndarray
    value: float
    count: int


def policy_value(session, policy: np.ndarray, number: int = 0) -> np.ndarray:
    """Exact session values of memoryless policies ``policy`` (B, O): (B,)."""
    k = min(number, session.n_sessions - 1)
    p = session.transition[k]
    er = (p * session.reward).sum(axis=2)  # (S, A)
    return _values_from(session, p, er, policy, session.turns) @ session.start


def best_memoryless(session, number: int = 0) -> MemorylessBest:
    """The best deterministic memoryless policy of ``session`` by exhaustive enumeration.

    Q is seen only at a session's first turn, so a policy's value splits: its actions after
    NF, RR, IR and NR (12^4 continuations) fix the value from the second turn on, and for each
    the best first question is chosen exactly over the 12 actions. That values all 12^5
    policies with 12^4 backward passes."""
    n_a, n_o = session.n_actions, session.n_outcomes
    k = min(number, session.n_sessions - 1)
    p = session.transition[k]
    er = (p * session.reward).sum(axis=2)  # (S, A)
    first = np.flatnonzero(session.start > 0)  # the start states, all (level, Q)
    rest = n_o - 1
    digits = n_a ** np.arange(rest - 1, -1, -1)
    best_value, best_policy = -np.inf, None
    for begin in range(0, n_a**rest, BLOCK):
        index = np.arange(begin, min(begin + BLOCK, n_a**rest))
        tails = (index[:, None] // digits[None, :]) % n_a  # (B, 4): after NF, RR, IR, NR
        policies = np.concatenate([np.zeros((len(index), 1), dtype=np.int64), tails], axis=1)
        after = _values_from(session, p, er, policies, session.turns - 1)  # (B, S): V_1
        # The first turn, for each first question a: sum over start states of r + gamma P V_1.
        firsts = (session.start[first, None] * (
            er[first][None] + session.gamma * np.einsum("sat,bt->bsa", p[first], after))
        ).sum(axis=1)  # (B, A)
        a0 = firsts.argmax(axis=1)
        values = firsts[np.arange(len(index)), a0]
        i = int(np.argmax(values))
        if values[i] > best_value + 1e-12:
            best_value = float(values[i])
            best_policy = np.concatenate([[a0[i]], tails[i]])
    return MemorylessBest(best_policy.astype(np.int64), best_value, n_a**n_o)


def best_memoryless_compiled(session, number: int = 0, *, tails: bool = False):
    """``best_memoryless`` by the compiled enumeration
    (``pwdsim.sim.exact.memoryless_kernel``): the same policies in the same order, each
    backward pass over the successors with positive probability only, and the states whose
    rows are the same (every state of a level: the next turn depends on the level and the
    action) valued once per action and turn. Used where the numpy enumeration is too slow: a
    caregiver profile's 13^6 policies (13^5 backward passes, against 12^4 without). With
    ``tails``, ``(best, values)``: ``values`` (A^(O-1),) each continuation's value with its
    best first action, the action after the last observation varying fastest (to check
    every policy, not only the best)."""
    from pwdsim.sim.exact.memoryless_kernel import best_continuation

    n_a, n_o, n_s = session.n_actions, session.n_outcomes, session.n_states
    k = min(number, session.n_sessions - 1)
    p = session.transition[k]
    er = (p * session.reward).sum(axis=2)  # (S, A)
    width = max(1, int((p > 0).sum(axis=2).max()))
    order = np.argsort(p <= 0, axis=2, kind="stable")[..., :width]  # positive ones first
    succ = np.ascontiguousarray(order, dtype=np.int64)
    prob = np.ascontiguousarray(np.take_along_axis(p, order, axis=2))
    count = np.ascontiguousarray((p > 0).sum(axis=2), dtype=np.int64)
    rows = np.concatenate([p.reshape(n_s, -1), er], axis=1)
    _, cls = np.unique(rows, axis=0, return_inverse=True)
    first = np.flatnonzero(session.start > 0)
    outcome = np.arange(n_s, dtype=np.int64) % n_o
    leads_last = np.ascontiguousarray((p[:, :, outcome == n_o - 1] > 0).any(axis=(0, 2)))
    value, policy, values = best_continuation(succ, prob, count, er, np.ascontiguousarray(
        cls.reshape(-1), dtype=np.int64), int(cls.max()) + 1, outcome, first.astype(np.int64),
        np.ascontiguousarray(session.start[first]), n_a, n_o, session.turns,
        float(session.gamma), leads_last)
    best = MemorylessBest(policy.astype(np.int64), float(value), n_a**n_o)
    return (best, values) if tails else best


def _values_from(session, p, er, policy: np.ndarray, turns: int) -> np.ndarray:
    """``V`` (B, S) of memoryless policies (B, O) over ``turns`` turns."""
    outcome = np.arange(session.n_states) % session.n_outcomes
    actions = policy[:, outcome]
    rows = np.arange(session.n_states)[None, :]
    step, reward = p[rows, actions], er[rows, actions]
    v = np.zeros_like(reward)
    for _ in range(turns):
        v = reward + session.gamma * np.einsum("bst,bt->bs", step, v)
    return v
