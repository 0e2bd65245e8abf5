"""The caregiver call compiled into a session model, and the costs the safety limits count.

Description
    Calling the caregiver is a choice at a turn instead of a follow-up (docs/caregiver.md):
    the robot answers, calls and pays ``cost``; with probability ``comes`` the caregiver comes,
    the turn's outcome is ``CG`` and the next engagement is drawn from ``after``; otherwise the
    outcome is ``NF`` and the next engagement is drawn from ``otherwise``, or, when it is not
    given, from the ``no_follow_up`` row of the level the turn started at. The caregiver never
    changes the response tables.
States
    ``e * 6 + o``: level ``e`` and the last outcome ``o`` of ``CAREGIVER_OUTCOMES`` (Q, NF,
    RR, IR, NR, CG). A state after a visit behaves as every state of its level.
Observations
    The last outcome (six), or the turn and the level, as without a caregiver.
Actions
    The settings' (rate, difficulty) pairs, then ``CALL_ACTION`` (index A: the 13th with the
    paper's settings).
Rewards
    The follow-ups' as without a caregiver; a call's is the no-follow-up reward's ``base``
    minus ``cost``, whatever the caregiver does.
"""

from __future__ import annotations

import numpy as np

from dataclasses import replace

from pwdsim.sim.model.mdp import NO_FOLLOW_UP, STATES, DialogueModel, check_model
from pwdsim.vocab import CALL_ACTION, CAREGIVER_OUTCOME

#: The last outcomes of a session with a caregiver, in state order.
CAREGIVER_OUTCOMES: tuple[str, ...] = (*STATES, CAREGIVER_OUTCOME)
VISIT = len(STATES)


def with_caregiver(session, profile, settings):
    """``session`` (a ``SessionModel`` compiled without the caregiver) with the call and the
    ``CG`` outcome."""
    caregiver = profile.caregiver
    levels = session.levels
    n_e, n_old, n_new = len(levels), len(STATES), len(CAREGIVER_OUTCOMES)
    n_k, n_a = session.n_sessions, session.n_actions
    s_new = n_e * n_new
    old_index = (np.arange(n_e)[:, None] * n_old + np.arange(n_old)[None, :]).ravel()
    new_index = (np.arange(n_e)[:, None] * n_new + np.arange(n_old)[None, :]).ravel()
    transition = np.zeros((n_k, s_new, n_a + 1, s_new))
    rows = np.zeros((n_k, n_e, n_a + 1, s_new))  # what follows a turn at level e
    rows[:, :, :n_a, new_index] = session.transition[:, np.arange(n_e) * n_old, :, :][..., old_index]
    after = np.array(caregiver.after.vector(levels))
    comes = float(caregiver.comes)
    for e, level in enumerate(levels):
        otherwise = (caregiver.otherwise if caregiver.otherwise is not None else
                     getattr(profile.dynamics.engagement, level).no_follow_up.after("easy"))
        rows[:, e, n_a, np.arange(n_e) * n_new + VISIT] = comes * after
        rows[:, e, n_a, np.arange(n_e) * n_new + NO_FOLLOW_UP] = (
            (1 - comes) * np.array(otherwise.vector(levels)))
    transition[:] = np.repeat(rows, n_new, axis=1)
    # a follow-up's reward depends on its outcome only: the same from every state, a visit's
    # included (the session model's rows of any state hold it)
    reward = np.zeros((s_new, n_a + 1, s_new))
    reward[:, :n_a, new_index] = session.reward[0][:, old_index][None]
    reward[:, n_a, :] = float(settings.rewards.no_follow_up.base) - float(caregiver.cost)
    start = np.zeros(s_new)
    start[new_index] = session.start[old_index]
    actions = (*session.actions, CALL_ACTION)
    if session.observation == "outcome":
        seen, names = np.arange(s_new) % n_new, CAREGIVER_OUTCOMES
    else:  # the turn and the level, as without a caregiver
        seen = np.arange(session.turns)[:, None] * n_e + np.arange(s_new)[None, :] // n_new
        names = session.observations
    observe = np.ascontiguousarray(np.broadcast_to(seen, (session.turns, s_new)), dtype=np.int64)
    for array in (transition, reward, start, observe):
        array.flags.writeable = False
    model = DialogueModel(**{
        **session.model.__dict__,
        "states": tuple(f"{lvl}/{o}" for lvl in levels for o in CAREGIVER_OUTCOMES),
        "actions": actions, "transition": transition[0], "reward": reward,
        "terminal": _frozen(np.zeros(s_new, dtype=bool)), "start": start,
        "start_state": int(np.argmax(start))})
    check_model(model)
    for k in range(1, n_k):
        check_model(DialogueModel(**{**model.__dict__, "transition": transition[k]}))
    return replace(session, actions=actions, transition=transition, reward=reward, start=start,
                   observe=observe, observations=names, model=model,
                   outcomes=CAREGIVER_OUTCOMES)


def has_call(session) -> bool:
    """Whether ``session`` (a ``SessionModel`` or a ``Pomdp``) offers the caregiver call."""
    return bool(session.actions) and tuple(session.actions[-1]) == CALL_ACTION


def low_cost(n_levels: int) -> np.ndarray:
    """``(E,)`` 1 at the lowest level (the profile's last), 0 elsewhere: a low turn."""
    cost = np.zeros(n_levels)
    cost[-1] = 1.0
    return cost


def call_cost(actions) -> np.ndarray:
    """``(A,)`` 1 for the caregiver call, 0 for the follow-ups."""
    return np.array([1.0 if tuple(a) == CALL_ACTION else 0.0 for a in actions])


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array
