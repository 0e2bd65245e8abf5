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
                 agent: bool = False, engagement: bool = True,
                 annotated: float | None = None) -> Iterator[LogRow]:
    """The rows of ``sessions`` simulated sessions of ``profile`` under ``policy`` (or, with
    ``agent``, ``settings.agent`` trained and acting greedily), drawn from ``settings.seed``;
    without ``engagement``, its column blank (an unannotated log); with ``annotated`` (a
    share from 0 to 1), each turn's engagement kept with that probability, independently, and
    blank otherwise (``annotate``). With sensors, each row's
    ``readings`` are those of the profile's sensors in order (``sensor_columns``): every-turn
    ones drawn from their row at the true level, on another stream than the session's (so the
    sessions are those of the profile without sensors), on-request ones blank (these
    policies never ask). ``SettingsError`` for an unknown policy or a policy the profile's
    kind does not have."""
    if sessions < 1:
        raise SettingsError(f"--sessions must be at least 1, not {sessions}")
    if annotated is not None and not 0 <= annotated <= 1:
        raise SettingsError(f"--annotated must be a share from 0 to 1 (0.1: one turn in ten), "
                            f"not {annotated}")
    policy = None if agent else (policy or DEFAULT_POLICY)
    if policy is not None and is_policy_file(policy):
        from pwdsim.policy.format import load_policy

        rows = simulate_policy(load_policy(policy), profile, settings, sessions)
    elif profile.dynamics is None:
        rows = _one_step(profile, settings, sessions, policy)
    else:
        rows = _sessions(profile, settings, sessions, policy)
    if not engagement:
        rows = (row._replace(engagement=None) for row in rows)
    elif annotated is not None:
        rows = annotate(rows, int(settings.seed), annotated)
    return rows


#: The child of session k's seed sequence that draws which of its turns keep their engagement.
ANNOTATION_STREAM = 2


def annotate(rows: Iterator[LogRow], seed: int, share: float) -> Iterator[LogRow]:
    """``rows`` with each turn's engagement kept with probability ``share`` and blank
    otherwise: session k's (k counted from 0, in the rows' order) from its own stream of
    ``seed`` (child ``ANNOTATION_STREAM``), so which turns are annotated depends only on k,
    the turn and the seed."""
    key, k, rng = None, -1, None
    for row in rows:
        if (row.person, row.session) != key:
            key, k = (row.person, row.session), k + 1
            rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(
                entropy=seed, spawn_key=(k, ANNOTATION_STREAM))))
        yield row if rng.random() < share else row._replace(engagement=None)


def sensor_columns(profile) -> tuple[str, ...]:
    """The sensor columns of a log of ``profile``: its sensors' names, in order."""
    return tuple(profile.sensors or ())


#: The child of replica k's seed sequence that draws session k's sensor readings.
SENSOR_STREAM = 1


def _reader(profile, seed: int, k: int):
    """``read(level) -> readings`` for session ``k``: a reading of each every-turn sensor at
    ``level``, None for the on-request ones (``None`` without sensors)."""
    if not profile.sensors:
        return None
    levels = profile.levels
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(
        entropy=int(seed), spawn_key=(int(k), SENSOR_STREAM))))
    cums = []
    for sensor in profile.sensors.values():
        if sensor.when != "every-turn":
            cums.append(None)
            continue
        cum = np.cumsum(np.array(sensor.rows(levels)), axis=1)
        cum[:, -1] = 1.0  # a rounding error must not send a draw past the last reading
        cums.append(cum)

    def read(level: str) -> tuple[str | None, ...]:
        e = levels.index(level)
        return tuple(None if cum is None else levels[int(np.searchsorted(cum[e], rng.random(),
                                                                         side="right"))]
                     for cum in cums)

    return read


def is_policy_file(policy: str) -> bool:
    """Whether ``--policy`` names a policy file (``*.json``, or a file that exists) rather
    than a reference such as ``oracle`` or an action such as ``[1.0, M]``."""
    from pathlib import Path

    return policy.lower().endswith(".json") or Path(policy).is_file()


def simulate_policy(policy, profile, settings, sessions: int) -> Iterator[LogRow]:
    """The rows (with ``policy`` and ``propensity``) of ``sessions`` sessions of ``profile``
    played by the policy file ``policy`` (``pwdsim.policy.play``): session k on replica k's
    generator of ``settings.seed``, the robot's exploration on its own stream."""
    from pwdsim.policy.exact import policy_settings
    from pwdsim.policy.play import play_policy
    from pwdsim.sim.model.session import compile_session, progression_target

    from pwdsim.policy.playable import check_playable

    check_playable(profile, "simulate it")
    seed = int(settings.seed)
    settings = policy_settings(policy, settings)
    session = compile_session(profile, settings, target=progression_target(profile))
    if tuple(session.levels) != policy.levels:
        raise SettingsError(f"policy {policy.id!r} has the levels {', '.join(policy.levels)}; "
                            f"profile {profile.name!r} has {', '.join(session.levels)}")
    for k in range(sessions):
        read = _reader(profile, seed, k)  # readings before each choice: a filter may use them
        for pt in play_policy(policy, session, replica_generator(seed, k), k, seed, number=k,
                              read=read, sensors=sensor_columns(profile)):
            t = pt.turn
            followed, response = RESPONSES[t.outcome]
            yield LogRow(profile.name, str(k + 1), t.turn, t.engagement, t.rate, t.difficulty,
                         followed, response, 0, pt.readings, policy.ref, pt.propensity)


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
        read = _reader(profile, int(settings.seed), k)
        for turn in play(session, chosen, rng, number=k, robot=robot):
            followed, response = RESPONSES[turn.outcome]
            yield LogRow(profile.name, str(k + 1), turn.turn, turn.engagement, turn.rate,
                         turn.difficulty, followed, response, 0,
                         read(turn.engagement) if read is not None else ())


def simulated_log(profile, settings, sessions: int, policy: str | None = None,
                  agent: bool = False, fmt: str = "csv",
                  engagement: bool = True, annotated: float | None = None) -> tuple[str, int]:
    """The text of a simulated log in ``fmt`` (``csv`` or ``jsonl``) and its number of rows
    (a column per sensor after the others, for a profile with sensors)."""
    from pwdsim.data.logs import log_text

    rows = list(simulate_log(profile, settings, sessions, policy, agent, engagement, annotated))
    return log_text(rows, fmt, sensor_columns(profile)), len(rows)
