"""Jobs: the exact references of a training computed, then handed to the engine.

``make_job`` is where orchestration meets the engine: it compiles nothing itself, but asks
the exact solvers (``pwdsim.sim.exact``) for the regret gaps and the correct policy, the
learner for its hyperparameters and its memory before the first episode, and packs them with
the model's arrays into a ``pwdsim.sim.engine.replicas.Job``, which the engine runs without
coming back to any other stage.
"""

from __future__ import annotations

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.engine.replicas import Job
from pwdsim.sim.engine.tables import Scalars, Tables
from pwdsim.sim.exact.solve import OPTIMAL_TOLERANCE, value_iteration
from pwdsim.sim.learners import LEARNERS, names_for, names_text
from pwdsim.sim.learners import load as load_learner
from pwdsim.sim.model.mdp import DialogueModel, cumulative


def make_job(model, settings) -> Job:
    """The job of training ``settings.agent`` on ``model`` (a ``DialogueModel``, or a
    ``pwdsim.sim.model.session.SessionModel``) with ``settings``.

    A learner's ``params(settings, model)`` may read the model's structure (the known rewards,
    each action's rate and difficulty); it may raise ``SettingsError`` for a model it cannot
    learn. The exact solution is computed here once, for the regret and the correct policy.
    """
    from pwdsim.sim.model.session import SessionModel

    learner = load_learner(settings.agent)
    if isinstance(model, SessionModel):
        return _session_job(model, settings, learner)
    if settings.advice is not None:
        raise SettingsError("advice comes from a caregiver who sees the person's engagement "
                            "change within a session: give a profile with sessions, e.g. "
                            "moderate-caregiver (docs/caregiver.md)")
    certain = np.flatnonzero(model.start == 1.0)
    q_star = value_iteration(model, float(settings.gamma))
    best = q_star.max(axis=1, keepdims=True)
    start_row = q_star[model.start_state]
    params = learner.params(settings, model)
    q0, stats0 = initial_memory(learner, params, model)
    return Job(
        learner=settings.agent,
        params=params,
        tables=Tables(
            cum=cumulative(model.transition)[None],
            reward=np.array(model.reward, dtype=np.float64),
            terminal=np.array(model.terminal, dtype=np.bool_),
            start=np.array(model.start, dtype=np.float64),
            start_cum=cumulative(model.start),
            observe=np.arange(model.n_states, dtype=np.int64)[None, :],
            gap=np.where(model.terminal[:, None], 0.0, best - q_star)[None, None],
            low=np.zeros(model.n_states),
            advice=NO_ADVICE.copy(),
        ),
        scalars=_scalars(certain, model.start_state, model.max_steps, settings),
        epochs=int(settings.epochs),
        seed=int(settings.seed),
        optimal=start_row >= start_row.max() - OPTIMAL_TOLERANCE,
        q0=q0,
        stats0=stats0,
    )


def _session_job(session, settings, learner) -> Job:
    """The job of a session model: the learner reads the first session's true-state model
    and keeps its memory over the observations; the gaps are each session's oracle's. A
    learner that models sessions (``SESSIONS = True``: it tracks the hidden engagement) is
    given the whole ``SessionModel`` by ``params`` and ``memory`` instead."""
    from pwdsim.sim.exact.oracle import references

    sessions = getattr(learner, "SESSIONS", False)  # it models sessions: given the whole model
    if "sessions" not in LEARNERS[settings.agent].models:
        raise SettingsError(f"{settings.agent} models the paper's one-step dialogue, or states "
                            "it sees fully; in a session the person's engagement is hidden and "
                            f"episodes are many turns. Use {names_text(names_for('sessions'))} "
                            "(docs/sessions.md, docs/hidden.md)")
    refs = references(session)
    advice = advice_table(session, settings, learner)
    params = learner.params(settings, session if sessions else session.model)
    from pwdsim.sim.model.session import final_session

    shape = (session.n_observations, session.n_actions)
    first = refs.oracle_level_q(final_session(session, settings), session.model.start_state)
    certain = np.flatnonzero(session.start == 1.0)
    if sessions:
        q0, stats0 = (np.array(x, dtype=np.float64, order="C")
                      for x in learner.memory(params, session))
    else:
        q0, stats0 = np.zeros(shape), np.zeros((*shape, learner.N_STATS))
    return Job(
        learner=settings.agent,
        params=params,
        tables=Tables(
            cum=np.ascontiguousarray(cumulative(session.transition)),
            reward=np.array(session.reward, dtype=np.float64),
            terminal=np.zeros(session.n_states, dtype=np.bool_),
            start=np.array(session.start, dtype=np.float64),
            start_cum=cumulative(session.start),
            observe=np.array(session.observe, dtype=np.int64),
            gap=np.ascontiguousarray(refs.gap),
            low=low_states(session),
            advice=advice,
        ),
        scalars=_scalars(certain, session.model.start_state, session.turns, settings,
                         session.n_actions),
        epochs=int(settings.epochs),
        seed=int(settings.seed),
        optimal=first >= first.max() - OPTIMAL_TOLERANCE,
        q0=q0,
        stats0=stats0,
    )


def _scalars(certain: np.ndarray, report_state, max_steps, settings,
             n_actions: int = 1) -> Scalars:
    """The run's numbers, each of the type the kernels are compiled for; ``certain`` the
    start states of probability 1 (one, or none). With advice, the learner's trust in a
    suggestion is the chance it is the caregiver's policy's action: ``accuracy + (1 -
    accuracy) / A`` (a random suggestion is that action one time in A)."""
    advice = settings.advice
    rate = accuracy = consistency = 0.0
    if advice is not None:
        rate, accuracy = float(advice.rate), float(advice.accuracy)
        consistency = accuracy + (1.0 - accuracy) / n_actions
    return Scalars(
        fixed_start=int(certain[0]) if certain.size else -1,
        report_state=int(report_state),
        max_steps=int(max_steps),
        gamma=float(settings.gamma),
        episodes=int(settings.episodes_per_epoch),
        advice_rate=rate,
        advice_accuracy=accuracy,
        advice_consistency=consistency,
    )


#: ``Tables.advice`` of a run without advice (never read).
NO_ADVICE = np.ones((1, 1, 1))


def low_states(session) -> np.ndarray:
    """(S,) 1.0 at the true states of ``session``'s lowest engagement level (the profile's
    last), 0.0 elsewhere: a turn that starts there is a low turn."""
    level = np.arange(session.n_states) // session.n_outcomes
    return (level == len(session.levels) - 1).astype(np.float64)


def advice_policy(session) -> np.ndarray:
    """(T, E, A): the caregiver's policy, the constrained oracle's (it sees the turn and the
    level, and keeps the profile's safety limits; the oracle's own without them):
    ``pwdsim.sim.exact.constrained.constrained_plan`` of the session's first session."""
    from pwdsim.sim.exact.constrained import constrained_plan, level_model

    return constrained_plan(level_model(session), dict(session.limits or {})).policy


def advice_table(session, settings, learner) -> np.ndarray:
    """``Tables.advice`` (T, S, A) of a run: the cumulative probabilities of the caregiver's
    policy at each turn and true state; ``NO_ADVICE`` without advice. ``SettingsError`` for
    a learner that cannot use advice, or a session whose learner sees engagement."""
    if settings.advice is None:
        return NO_ADVICE.copy()
    if not getattr(learner, "ADVICE", False):
        from pwdsim.sim.learners import LEARNERS

        able = [n for n in LEARNERS if getattr(load_learner(n), "ADVICE", False)]
        raise SettingsError(f"advice: {settings.agent} cannot use a caregiver's suggestions; "
                            f"use {', '.join(able[:-1])} or {able[-1]} (docs/caregiver.md)")
    if getattr(session, "sensed", None) is not None:
        raise SettingsError("advice: on a profile with every-turn sensors no learner takes a "
                            "caregiver's advice yet; train with advice on the profile without "
                            "its sensors section, or here without advice (docs/caregiver.md, "
                            "docs/sensing.md)")
    if session.observation != "outcome":
        raise SettingsError("advice: a learner that sees engagement needs no caregiver to "
                            "see it; train with observe: outcome (docs/caregiver.md)")
    policy = advice_policy(session)  # (T, E, A)
    level = np.arange(session.n_states) // session.n_outcomes
    return np.ascontiguousarray(cumulative(policy[:, level, :]))


def initial_memory(learner, params, model: DialogueModel) -> tuple[np.ndarray, np.ndarray]:
    """A learner's memory before its first episode: ``q`` (S, A) and ``stats`` (S, A, k).

    The learner's own ``memory(params, model)`` when it has one (a Bayesian learner starts
    from its prior, with ``q`` its prior mean), else zeros with ``k = N_STATS``.
    """
    shape = (model.n_states, model.n_actions)
    if hasattr(learner, "memory"):
        q, stats = learner.memory(params, model)
        return np.array(q, dtype=np.float64, order="C"), np.array(stats, dtype=np.float64, order="C")
    return np.zeros(shape), np.zeros((*shape, learner.N_STATS))
