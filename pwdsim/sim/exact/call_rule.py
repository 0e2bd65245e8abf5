"""The rule a care home would write: call the caregiver after k unanswered follow-ups in a row.

The robot plays a memoryless policy on the last outcome (``base``, its action after Q, NF,
RR, IR and NR; after a visit, CG, it asks as at a session's start) and calls the caregiver
instead whenever the last k outcomes were all no response (NR) to a follow-up; any other
outcome, a rest or a call included, starts the count again. Valued exactly: backward
induction over the turns, the session's true states and the count (0 to k), carrying the
return, the turns that start at the lowest level and the calls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.sim.model.caregiver import VISIT, call_cost, low_cost
from pwdsim.sim.model.mdp import NO_RESPONSE, QUESTION


@dataclass(frozen=True, eq=False)
class RuleValue:
    """The rule with ``k``: a session's expected ``value``, ``low_turns`` and ``calls``."""

    k: int
    value: float
    low_turns: float
    calls: float


def value_rule(session, base: np.ndarray, k: int, number: int = 0) -> RuleValue:
    """The exact value and counts of the rule with ``k`` (>= 1) on a ``SessionModel`` with a
    caregiver; ``base`` (5,) the action after each of Q, NF, RR, IR, NR."""
    n_o, n_s = session.n_outcomes, session.n_states
    p = session.transition[min(number, session.n_sessions - 1)]
    er = (p * session.reward).sum(axis=2)  # (S, A)
    call = session.n_actions - 1
    outcome = np.arange(n_s) % n_o
    level = np.arange(n_s) // n_o
    low = low_cost(len(session.levels))[level]  # (S,)
    calls = call_cost(session.actions)
    follow = np.asarray(base)[np.where(outcome == VISIT, QUESTION, outcome)]  # (S,)
    # the count after landing in s2 from count c: one more after NR, else 0 (capped at k)
    after = np.where(outcome[None, :] == NO_RESPONSE,
                     np.minimum(np.arange(k + 1)[:, None] + 1, k), 0)  # (k + 1, S)
    value = np.zeros((n_s, k + 1))
    lows = np.zeros((n_s, k + 1))
    made = np.zeros((n_s, k + 1))
    rows = np.arange(n_s)
    for _ in range(session.turns):
        new_value, new_lows, new_made = (np.empty_like(value) for _ in range(3))
        for c in range(k + 1):
            a = np.full(n_s, call) if c >= k else follow
            step = p[rows, a]  # (S, S2)
            ahead = np.arange(n_s)[None, :], after[0 if c >= k else c][None, :]
            new_value[:, c] = er[rows, a] + session.gamma * (step * value[ahead]).sum(axis=1)
            new_lows[:, c] = low + (step * lows[ahead]).sum(axis=1)
            new_made[:, c] = calls[a] + (step * made[ahead]).sum(axis=1)
        value, lows, made = new_value, new_lows, new_made
    start = session.start
    return RuleValue(k, float(start @ value[:, 0]), float(start @ lows[:, 0]),
                     float(start @ made[:, 0]))
