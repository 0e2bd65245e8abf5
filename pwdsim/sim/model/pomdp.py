"""The hidden-engagement POMDP's arrays: a robot that sees only what the person answered.

The session model (``pwdsim.sim.model.session``) with engagement hidden: the state is the
engagement level (E of them), the robot sees the outcome of each turn (NF, RR, IR, NR) and
keeps a belief ``b`` (E,) over the level. ``Pomdp`` holds it as a joint kernel
``kernel[e, a, o, e'] = P(outcome o, next level e' | level e, action a)`` (E, A, O, E) and the
expected reward ``reward[e, a]`` (E, A), over ``horizon`` turns with discount ``gamma`` from
the start belief ``start`` (E,). Any finite POMDP fits this form (the Tiger problem does, in
the tests). ``update`` is the exact Bayes filter,
``b'(e') = sum_e b(e) kernel[e, a, o, e'] / P(o | b, a)``; ``cassandra_text`` writes a session
for outside solvers. Its solver is ``pwdsim.sim.exact.belief``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.sim.model.mdp import STATES

#: The outcomes a robot sees after a turn, in ``pwdsim.sim.model.mdp.STATES`` order.
OUTCOMES = STATES[1:]


@dataclass(frozen=True, eq=False)
class Pomdp:
    """A finite-horizon POMDP. E states, A actions, O observations.

    ``kernel`` (E, A, O, E): P(o, e' | e, a); ``reward`` (E, A) the expected immediate reward;
    ``start`` (E,) the start belief; ``horizon`` turns; ``gamma`` the discount;
    ``states``, ``actions``, ``observations``: names for reports.
    """

    kernel: np.ndarray
    reward: np.ndarray
    start: np.ndarray
    horizon: int
    gamma: float
    states: tuple[str, ...]
    actions: tuple
    observations: tuple[str, ...]

    @property
    def n_states(self) -> int:
        return int(self.kernel.shape[0])


def from_session(session, number: int = 0) -> Pomdp:
    """The POMDP of session ``number`` of a ``SessionModel`` (its responses under
    progression): the level hidden, the outcome seen."""
    k = min(number, session.n_sessions - 1)
    n_o = session.n_outcomes
    p = session.transition[k]
    questions = np.arange(len(session.levels)) * n_o  # the rows (e, Q): every row of e is alike
    rows = p[questions]  # (E, A, S)
    kernel = np.stack([rows[:, :, o::n_o] for o in range(1, n_o)], axis=2)  # (E, A, O, E)
    reward = (p * session.reward).sum(axis=2)[questions]  # (E, A)
    start = session.start[questions]
    return Pomdp(np.ascontiguousarray(kernel), reward, start, session.turns, session.gamma,
                 session.levels, session.actions, session.outcomes[1:])


def update(pomdp: Pomdp, belief: np.ndarray, action: int, outcome: int
           ) -> tuple[np.ndarray, float]:
    """The belief after ``action`` and ``outcome`` (an index of ``pomdp.observations``), and
    the probability of that outcome; the belief is returned unchanged when it is 0."""
    joint = belief @ pomdp.kernel[:, action, outcome, :]  # (E,)
    p = float(joint.sum())
    return (joint / p if p > 0 else belief), p


def cassandra_text(session, number: int = 0) -> str:
    """Session ``number`` of ``session`` in Cassandra's ``.pomdp`` format, for outside solvers.

    The format's observation depends on the action and the *next* state, and the outcome a
    robot sees is decided by the transition, so the states are the session model's true states
    (level/last outcome) and each emits its own outcome with probability 1. The horizon is not
    part of the format: it is written as a comment, and a solver must be given it (with the
    discount 1, a finite horizon is required)."""
    k = min(number, session.n_sessions - 1)
    p, r = session.transition[k], session.reward
    names = [s.replace("/", "_") for s in session.model.states]
    actions = [f"r{rate:.1f}_{difficulty}".replace(".", "") for rate, difficulty in session.actions]
    lines = [
        f"# pwdsim session model of profile {session.profile_name}, session {k}",
        f"# horizon: {session.turns} turns; the level is hidden, the outcome "
        f"({', '.join(session.outcomes[1:])}) seen",
        f"discount: {session.gamma!r}",
        "values: reward",
        f"states: {' '.join(names)}",
        f"actions: {' '.join(actions)}",
        f"observations: {' '.join(session.outcomes)}",
        "start: " + " ".join(repr(float(x)) for x in session.start),
        "",
    ]
    for a, action in enumerate(actions):
        lines.append(f"T: {action}")
        lines += [" ".join(repr(float(x)) for x in row) for row in p[:, a, :]]
    for s2, name in enumerate(names):
        lines.append(f"O: * : {name} : {session.outcome_of(s2)} 1.0")
    for a, action in enumerate(actions):
        for s, name in enumerate(names):
            for s2, name2 in enumerate(names):
                if p[s, a, s2] > 0:
                    lines.append(f"R: {action} : {name} : {name2} : * {float(r[s, a, s2])!r}")
    return "\n".join(lines) + "\n"
