"""Session logs simulated from a profile: for testing the fit, and for planning a study.

A one-step profile (the paper's) gives sessions of one turn: the engagement drawn uniformly
from the profile's levels, the action from the policy, the outcome from the compiled model
(``pwdsim.sim.model.mdp``), all sessions drawn at once from one generator of the seed. A profile with
dynamics gives sessions of its ``turns``, each played by ``pwdsim.sim.play.play`` on replica
k's generator of the seed (``pwdsim.sim.engine.seeding``): session k depends only on k and the seed.

Policies: ``random`` (every action equally likely at every turn: each cell is observed, the
design for fitting), ``optimal`` (the exact best action at the true engagement: the oracle
for sessions), ``myopic`` and ``belief`` (sessions only, as ``pwdsim session``), an action
such as ``[1.0, M]``, or, with ``agent``, the learner trained as ``pwdsim train`` trains it,
acting greedily.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from pwdsim.data.logs import LogRow
from pwdsim.errors import SettingsError
from pwdsim.sim.model.mdp import QUESTION, STATES, compile_model, cumulative
from pwdsim.sim.play import constant_policy, play, play_generator, reference_policy
from pwdsim.sim.engine.seeding import replica_generator

#: The policy a log is simulated under when none is given.
DEFAULT_POLICY = "random"
#: ``STATES`` index of each outcome -> (followed_up, response).
RESPONSES = {"NF": (False, None), "RR": (True, "relevant"), "IR": (True, "irrelevant"),
             "NR": (True, "none")}


def simulate_log(profile, settings, sessions: int, policy: str | None = None,
                 agent: bool = False) -> Iterator[LogRow]:
    """The rows of ``sessions`` simulated sessions of ``profile`` under ``policy`` (or, with
    ``agent``, ``settings.agent`` trained and acting greedily), drawn from ``settings.seed``.
    ``SettingsError`` for an unknown policy or a policy the profile's kind does not have."""
    if sessions < 1:
        raise SettingsError(f"--sessions must be at least 1, not {sessions}")
    policy = None if agent else (policy or DEFAULT_POLICY)
    if profile.dynamics is None:
        return _one_step(profile, settings, sessions, policy)
    return _sessions(profile, settings, sessions, policy)


def _one_step(profile, settings, n: int, policy: str | None) -> Iterator[LogRow]:
    levels = profile.levels
    models = [compile_model(profile, level, settings) for level in levels]
    n_a = models[0].n_actions
    rng = play_generator(int(settings.seed))
    level = rng.integers(len(levels), size=n)
    if policy == "random":
        action = rng.integers(n_a, size=n)
    else:
        per_level = np.array([_one_step_action(m, settings, policy) for m in models])
        action = per_level[level]
    cum = np.stack([cumulative(m.transition[QUESTION]) for m in models])  # (E, A, S)
    u = rng.random(n)
    rows = cum[level, action]  # (n, S)
    outcome = (rows <= u[:, None]).sum(axis=1)
    actions = models[0].actions
    for k in range(n):
        rate, difficulty = actions[action[k]]
        followed, response = RESPONSES[STATES[outcome[k]]]
        yield LogRow(profile.name, str(k + 1), 1, levels[level[k]], rate, difficulty, followed,
                     response)


def _one_step_action(model, settings, policy: str | None) -> int:
    """The action a non-random policy takes at one level of a one-step profile."""
    from pwdsim.sim.exact.solve import solution_of

    if policy is None:
        from pwdsim.sim.play import trained_q
        from pwdsim.sim.jobs import make_job

        q = trained_q(make_job(model, settings), int(settings.seed))
        return int(np.argmax(q[QUESTION]))
    if policy == "optimal":
        return solution_of(model, float(settings.gamma)).optimal[0]
    if policy in ("oracle", "myopic", "belief"):
        raise SettingsError(f"--policy {policy} is for profiles with sessions (dynamics); for "
                            "a one-step profile use random, optimal or an action such as "
                            "[1.0, M]")
    return int(constant_policy(_Labels(model), policy)(0, 0))


class _Labels:
    """What ``constant_policy`` reads of a session model, for a one-step model."""

    def __init__(self, model):
        self.model = model
        self.n_actions = model.n_actions


def _sessions(profile, settings, n: int, policy: str | None) -> Iterator[LogRow]:
    from pwdsim.sim.exact.oracle import session_references
    from pwdsim.sim.play import greedy_policy, trained_q

    session, refs = session_references(profile, settings, settings.observe)
    if profile.caregiver is not None:
        from pwdsim.errors import SettingsError

        raise SettingsError(f"profile {profile.name!r} has a caregiver, and a session log has "
                            "no column for a call yet: simulate the profile without its "
                            "caregiver section (docs/caregiver.md)")
    robot = None
    act = None
    if policy is None:
        from pwdsim.sim.jobs import make_job

        act = greedy_policy(session, trained_q(make_job(session, settings), int(settings.seed)))
    elif policy == "belief":
        from pwdsim.sim.model.pomdp import from_session
        from pwdsim.sim.exact.belief import BeliefRobot, solve_pomdp

        pomdp = from_session(session)
        robot = BeliefRobot(pomdp, solve_pomdp(pomdp))
    elif policy != "random":
        act = reference_policy(session, refs, "oracle" if policy == "optimal" else policy)
    for k in range(n):
        rng = replica_generator(int(settings.seed), k)
        chosen = act
        if policy == "random":
            chosen = lambda t, s, rng=rng: int(rng.integers(session.n_actions))
        for turn in play(session, chosen, rng, number=k, robot=robot):
            followed, response = RESPONSES[turn.outcome]
            yield LogRow(profile.name, str(k + 1), turn.turn, turn.engagement, turn.rate,
                         turn.difficulty, followed, response)


def simulated_log(profile, settings, sessions: int, policy: str | None = None,
                  agent: bool = False, fmt: str = "csv") -> tuple[str, int]:
    """The text of a simulated log in ``fmt`` (``csv`` or ``jsonl``) and its number of rows."""
    from pwdsim.data.logs import log_text

    rows = list(simulate_log(profile, settings, sessions, policy, agent))
    return log_text(rows, fmt), len(rows)
