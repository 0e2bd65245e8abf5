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

from pwdsim.sim.mdp import STATES

#: Policies valued per block of the enumeration.
BLOCK = 8192


@dataclass(frozen=True, eq=False)
class MemorylessBest:
    """``policy`` (O,) the action after each observation (``pwdsim.sim.mdp.STATES`` order),
    ``value`` its expected session return from the start, ``count`` the policies valued."""

    policy: np.ndarray
    value: float
    count: int


def policy_value(session, policy: np.ndarray, number: int = 0) -> np.ndarray:
    """Exact session values of memoryless policies ``policy`` (B, O): (B,)."""
    k = min(number, session.n_sessions - 1)
    p = session.transition[k]
    er = (p * session.reward).sum(axis=2)  # (S, A)
    outcome = np.arange(session.n_states) % len(STATES)
    actions = policy[:, outcome]  # (B, S)
    rows = np.arange(session.n_states)[None, :]
    step = p[rows, actions]  # (B, S, S)
    reward = er[rows, actions]  # (B, S)
    v = np.zeros_like(reward)
    for _ in range(session.turns):
        v = reward + session.gamma * np.einsum("bst,bt->bs", step, v)
    return v @ session.start


def best_memoryless(session, number: int = 0) -> MemorylessBest:
    """The best deterministic memoryless policy of ``session`` by exhaustive enumeration."""
    n_a, n_o = session.n_actions, len(STATES)
    total = n_a ** n_o
    best_value, best_index = -np.inf, 0
    digits = n_a ** np.arange(n_o - 1, -1, -1)
    for start in range(0, total, BLOCK):
        index = np.arange(start, min(start + BLOCK, total))
        policies = (index[:, None] // digits[None, :]) % n_a
        values = policy_value(session, policies, number)
        i = int(np.argmax(values))
        if values[i] > best_value + 1e-12:
            best_value, best_index = float(values[i]), int(index[i])
    policy = (best_index // digits) % n_a
    return MemorylessBest(policy, best_value, total)
