"""Exact references for sessions: the oracle that sees engagement, and the myopic robot.

Both are exact computations on the compiled ``SessionModel`` (no simulation):

- **oracle**: finite-horizon backward induction over turns and true states,
  ``Q_t(s, a) = sum_s' P[s, a, s'] (R[s, a, s'] + gamma V_{t+1}(s'))``, ``V_T = 0``; its
  policy depends on the turn and the engagement level (the last outcome does not change the
  future once the level is known);
- **myopic**: at each turn, the one-step optimum at the visible level (``pwdsim solve`` of the
  paper's model: the action maximising the expected reward of this turn alone, the lowest
  action index among exact ties), valued exactly over the session;
- **constant**: the best single action played at every turn.

With progression each session ``k`` has its own references; ``value`` fields are those of the
first session, and ``gap`` holds every session's, for the regret of a learner that meets the
person as they decline.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from pwdsim.sim.model.mdp import QUESTION
from pwdsim.sim.model.session import SessionModel

#: Values within this of the best count as ties (as in ``pwdsim.sim.exact.solve``).
TIE_TOLERANCE = 1e-12


def backward_induction(transition: np.ndarray, reward: np.ndarray, turns: int,
                       gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """Optimal finite-horizon values: ``Q`` (T, S, A) and ``V`` (T + 1, S), ``V[T] = 0``.

    ``transition``, ``reward``: (S, A, S)."""
    n_s, n_a, _ = transition.shape
    expected_reward = (transition * reward).sum(axis=2)  # (S, A)
    q = np.empty((turns, n_s, n_a))
    v = np.zeros((turns + 1, n_s))
    for t in range(turns - 1, -1, -1):
        q[t] = expected_reward + gamma * transition @ v[t + 1]
        v[t] = q[t].max(axis=1)
    return q, v


def policy_values(transition: np.ndarray, reward: np.ndarray, turns: int, gamma: float,
                  policy: np.ndarray) -> np.ndarray:
    """``V`` (T + 1, S) of a deterministic policy ``policy`` (T, S) of action indices."""
    n_s = transition.shape[0]
    rows = np.arange(n_s)
    expected_reward = (transition * reward).sum(axis=2)
    v = np.zeros((turns + 1, n_s))
    for t in range(turns - 1, -1, -1):
        a = policy[t]
        v[t] = expected_reward[rows, a] + gamma * transition[rows, a] @ v[t + 1]
    return v


def first_best(values: np.ndarray) -> np.ndarray:
    """The lowest index within ``TIE_TOLERANCE`` of the best along the last axis."""
    best = values.max(axis=-1, keepdims=True)
    return np.argmax(values >= best - TIE_TOLERANCE, axis=-1)


@dataclass(frozen=True, eq=False)
class SessionReferences:
    """The exact references of a session model. K sessions, T turns, S states, A actions, E levels.

    ``oracle_value`` and ``myopic_value``: a first session's expected return from the start
    distribution; ``oracle_policy`` (T, E) action indices (lowest among ties);
    ``oracle_level_values`` (T, E) ``V_t`` at each level; ``oracle_q`` (T, S, A) of the first
    session; ``gap`` (K, T, S, A) ``V_t(s) - Q_t(s, a)`` of each session's oracle;
    ``constant_values`` (A,) each action played at every turn; ``myopic_policy`` (E,).
    """

    oracle_value: float
    oracle_policy: np.ndarray
    oracle_level_values: np.ndarray
    oracle_q: np.ndarray
    gap: np.ndarray
    myopic_value: float
    myopic_policy: np.ndarray
    constant_values: np.ndarray
    session_oracle_values: np.ndarray
    session_level_values: np.ndarray

    def oracle_level_q(self, k: int, s: int) -> np.ndarray:
        """Session ``k``'s oracle ``Q_0(s, .)`` (A,), recovered from its gaps (``V_0(s)`` is
        the largest ``Q_0``, so ``Q_0 = V_0 - gap`` with ``V_0(s) = Q_0(s, a*)``)."""
        gap = self.gap[k, 0, s]
        return self.session_level_values[k, s] - gap

    @property
    def best_constant(self) -> int:
        return int(first_best(self.constant_values))


@functools.lru_cache(maxsize=2)
def references(session: SessionModel) -> SessionReferences:
    """Every exact reference of ``session`` (kept for the last two sessions models, by
    identity: a run asks for them for its solution and again for its job)."""
    n_e, n_o = len(session.levels), session.n_outcomes
    t_, gamma = session.turns, session.gamma
    start = session.start
    questions = np.arange(n_e) * n_o + QUESTION
    gaps = np.empty((session.n_sessions, t_, session.n_states, session.n_actions))
    session_values = np.empty(session.n_sessions)
    level_values = np.empty((session.n_sessions, session.n_states))
    for k in range(session.n_sessions):
        q, v = backward_induction(session.transition[k], session.reward, t_, gamma)
        gaps[k] = v[:t_, :, None] - q
        session_values[k] = float(start @ v[0])
        level_values[k] = v[0]
        if k == 0:
            q0, v0 = q, v
    p0 = session.transition[0]
    one_step = (p0 * session.reward).sum(axis=2)[questions]  # (E, A): this turn's reward
    myopic_policy = first_best(one_step)
    myopic = np.tile(np.repeat(myopic_policy, n_o), (t_, 1))
    myopic_value = float(start @ policy_values(p0, session.reward, t_, gamma, myopic)[0])
    constant = np.array([
        float(start @ policy_values(p0, session.reward, t_, gamma,
                                    np.full((t_, session.n_states), a))[0])
        for a in range(session.n_actions)
    ])
    return SessionReferences(
        oracle_value=float(start @ v0[0]),
        oracle_policy=first_best(q0[:, questions, :]),
        oracle_level_values=v0[:t_, questions],
        oracle_q=q0,
        gap=gaps,
        myopic_value=myopic_value,
        myopic_policy=myopic_policy,
        constant_values=constant,
        session_oracle_values=session_values,
        session_level_values=level_values,
    )


def greedy_value(session: SessionModel, q: np.ndarray, number: int = 0) -> float:
    """The exact expected return of session ``number`` when acting greedily (lowest index
    among ties) on a learner's ``q`` (O, A) over what it sees (``session.observe``)."""
    k = min(number, session.n_sessions - 1)
    policy = first_best(q[session.observe])  # (T, S)
    v = policy_values(session.transition[k], session.reward, session.turns, session.gamma,
                      policy)
    return float(session.start @ v[0])


def session_references(profile, settings, observation: str = "outcome"):
    """``(SessionModel, SessionReferences)`` of a profile with dynamics."""
    from pwdsim.sim.model.session import compile_session, progression_target

    session = compile_session(profile, settings, observation=observation,
                              target=progression_target(profile))
    return session, references(session)


@dataclass(frozen=True, eq=False)
class HiddenReferences:
    """What a robot that cannot see engagement can do, exactly: ``solution`` the certified
    belief-space interval (its ``lower`` is the value of an actual policy), ``memoryless``
    the best policy on the last outcome alone."""

    solution: object
    memoryless: object


@functools.lru_cache(maxsize=4)
def hidden_solution(session: SessionModel, number: int = 0):
    """``(Pomdp, BeliefSolution)`` of session ``number`` (its responses under progression) of
    a session model (kept for the last four, by identity: a run asks for it for its job and
    for its references)."""
    from pwdsim.sim.model.pomdp import from_session
    from pwdsim.sim.exact.belief import solve_pomdp

    pomdp = from_session(session, number)
    return pomdp, solve_pomdp(pomdp)


def hidden_references(session: SessionModel) -> HiddenReferences:
    """The belief-space optimum and the best memoryless policy of a session's first session
    (with a caregiver, 13^6 policies: by the compiled enumeration)."""
    from pwdsim.sim.exact.memoryless import best_memoryless, best_memoryless_compiled
    from pwdsim.sim.model.caregiver import has_call

    memoryless = (best_memoryless_compiled if has_call(session) else best_memoryless)(session)
    return HiddenReferences(hidden_solution(session)[1], memoryless)
