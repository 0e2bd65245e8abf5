"""A session model whose learners also see the latest every-turn readings.

Every-turn sensors (``pwdsim.sim.model.sensing``) give, at the start of each turn, a reading
drawn from their row at the person's level at that turn. For a learner that sees what the
robot sees, the reading must be part of the true state, so the true state becomes

    s = e * (5 R) + o * R + r        (level e, last outcome o, the turn's joint reading r)

R the joint every-turn readings (the product of the sensors' readings: three for one sensor
of three levels). The reading is drawn with the transition, from the NEXT level's row:
``P(e', o', r' | e, o, r, a) = P(e', o' | e, a) * R(r' | e')``, and the first turn's from the
start level's row, so the engine's kernels run unchanged on the bigger state space. Each
turn's reward pays the every-turn readings' cost. A learner observes ``o * R + r``: the last
outcome and the latest reading (names ``"RR/high"``: outcome, then the reading; joint
readings of several sensors joined by ``+``). The true states' ``outcomes`` are the
(outcome, reading) pairs, so ``level_of`` and the oracle's references work as before (the
oracle sees the level; the readings change nothing for it but the cost). The model keeps
what it was built from (``Sensed``: the session without readings and the reading rows), for
the learners that filter a belief on the readings (``belief``, ``psrl-belief``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pwdsim.sim.model.mdp import DialogueModel, check_model

#: The observations of a session model with every-turn sensors: the last outcome and the
#: latest reading, or the last outcome alone (the readings drawn and paid for, not seen).
READINGS, IGNORED = "readings", "outcome, readings ignored"


@dataclasses.dataclass(frozen=True, eq=False)
class Sensed:
    """What a session model with every-turn readings was built from: ``base`` the session
    model without them (observing the last outcome), ``every`` (E, R) the joint reading's
    rows, ``cost`` what one turn's readings cost together, ``names`` (R,) the joint
    readings' names (the sensors' readings joined by ``+``), ``see`` whether the learner sees
    them (``READINGS``) or not (``IGNORED``)."""

    base: object
    every: np.ndarray
    cost: float
    names: tuple[str, ...]
    see: bool


def with_readings(session, every: np.ndarray, cost: float,
                  readings: tuple[str, ...], *, see: bool = True):
    """``session`` (a ``pwdsim.sim.model.session.SessionModel``, observing the last outcome;
    O outcomes, 5, or 6 with the caregiver's CG) with the joint every-turn reading ``every``
    (E, R) (row e: the reading's distribution at level e), ``cost`` paid at every turn, and
    the readings' names (R,): true states (E * O R), observations O R (``see``) or, without
    ``see``, the O last outcomes alone (the readings drawn and paid for, but not
    seen: ``--observe outcome`` on a profile with sensors)."""
    n_e, n_o = len(session.levels), session.n_outcomes
    n_r = int(every.shape[1])
    k_, n_a, t_ = session.n_sessions, session.n_actions, session.turns
    base = session.transition.reshape(k_, n_e, n_o, n_a, n_e, n_o)
    # (K, E, O, A, E', O', R'): the reading drawn from the next level's row.
    full = base[..., None] * every[None, None, None, None, :, None, :]
    full = np.broadcast_to(full[:, :, :, None], (k_, n_e, n_o, n_r, n_a, n_e, n_o, n_r))
    n_s = n_e * n_o * n_r
    transition = np.ascontiguousarray(full.reshape(k_, n_s, n_a, n_s))
    reward = session.reward.reshape(n_e, n_o, n_a, n_e, n_o)
    reward = np.broadcast_to(reward[:, :, None, :, :, :, None],
                             (n_e, n_o, n_r, n_a, n_e, n_o, n_r)).reshape(n_s, n_a, n_s)
    reward = np.ascontiguousarray(reward - cost)
    start = (session.start.reshape(n_e, n_o)[:, :, None] * every[:, None, :]).reshape(n_s)
    s = np.arange(n_s)
    seen = s % (n_o * n_r) if see else (s % (n_o * n_r)) // n_r
    observe = np.ascontiguousarray(np.tile(seen, (t_, 1)), dtype=np.int64)
    outcomes = tuple(f"{o}/{r}" for o in session.outcomes for r in readings)
    names = outcomes if see else session.outcomes
    for array in (transition, reward, start, observe):
        array.flags.writeable = False
    model = DialogueModel(**{**session.model.__dict__,
                             "states": tuple(f"{lvl}/{o}" for lvl in session.levels
                                             for o in outcomes),
                             "transition": transition[0], "reward": reward,
                             "terminal": np.zeros(n_s, dtype=bool), "start": start,
                             "start_state": int(np.argmax(start))})
    for k in range(k_):
        check_model(DialogueModel(**{**model.__dict__, "transition": transition[k]}))
    return dataclasses.replace(session, transition=transition, reward=reward, start=start,
                               observation=READINGS if see else IGNORED, observe=observe,
                               observations=names,
                               model=model, outcomes=outcomes,
                               sensed=Sensed(session, every, float(cost), tuple(readings), see))


def seen_readings(session) -> int:
    """R, the joint every-turn readings a learner of ``session`` sees (1 when it sees none)."""
    sensed = getattr(session, "sensed", None)
    return len(sensed.names) if sensed is not None and sensed.see else 1


def robot_observation(session, s2: int) -> int:
    """What a blind robot's filter is told after a turn that ended in true state ``s2``: the
    index of its POMDP's observation, ``o - 1`` (NF, RR, IR, NR; the caregiver's call
    after them), or with readings seen ``o * R + r - R`` (the outcome and the next reading;
    ``pwdsim.sim.model.sensing.Sensing.observed``)."""
    sensed = getattr(session, "sensed", None)
    if sensed is None:
        return s2 % session.n_outcomes - 1
    n_r = len(sensed.names)
    seen = s2 % session.n_outcomes  # o * R + r
    return seen - n_r if sensed.see else seen // n_r - 1
