"""One simulated session, turn by turn: how a clinician reads what a policy does.

A policy here is a function ``act(t, s) -> action`` of the turn and the true state; the
oracle and the myopic robot look at the (hidden) engagement, a constant action does not, and a
trained learner acts greedily on what it sees (``SessionModel.observe``). Every draw comes from
the generator passed in: the same seed gives the same session.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.learners import load as load_learner
from pwdsim.sim.model.mdp import cumulative
from pwdsim.sim.model.readings import seen_readings
from pwdsim.vocab import CAREGIVER_OUTCOME
from pwdsim.sim.engine.seeding import check_seed, replica_generator

#: The spawn key of the stream that plays a shown session (replicas use (k,), k >= 0).
PLAY_KEY = (2**32 - 1,)


@dataclass(frozen=True)
class Turn:
    """One turn: the engagement before it (hidden from the robot), the action (the rate and
    difficulty chosen, and whether the rate's draw made the robot follow up), the outcome
    (``NF``, ``RR``, ``IR``, ``NR``), the reward and the engagement after; with every-turn
    sensors, ``reading`` what they read at the turn's start (the joint reading's name)."""

    turn: int
    engagement: str
    rate: float
    difficulty: str
    followed_up: bool
    outcome: str
    reward: float
    engagement_after: str
    belief: tuple[float, ...] | None = None
    reading: str | None = None


def play(session, act: Callable[[int, int], int], rng: np.random.Generator,
         number: int = 0, robot=None) -> list[Turn]:
    """Session ``number`` (0-based: its responses under progression) of ``session`` played
    by ``act``, drawing the start and every outcome from ``rng``. With ``robot`` (a
    ``pwdsim.sim.exact.belief.BeliefRobot``) the robot chooses from its belief instead, is told each
    outcome, and each turn records the belief it chose from."""
    from pwdsim.sim.model.readings import robot_observation

    if robot is not None:
        robot.reset()
        act = lambda t, s: robot.act(t)  # noqa: E731  (the robot sees no state)
    k = min(number, session.n_sessions - 1)
    cum = cumulative(session.transition[k])
    start = cumulative(session.start)
    s = int(np.searchsorted(start, rng.random(), side="right"))
    n_r = seen_readings(session)
    if robot is not None and n_r > 1:
        robot.read(s % n_r)  # the first turn's reading (true state e * 5R + o * R + r)
    turns = []
    for t in range(session.turns):
        belief = None if robot is None else tuple(float(x) for x in robot.belief)
        a = int(act(t, s))
        u = rng.random()
        s2 = int(np.searchsorted(cum[s, a], u, side="right"))
        outcome, _ = _outcome_reading(session, s2)
        rate, difficulty = session.actions[a]
        turns.append(Turn(t + 1, session.level_of(s), rate, difficulty,
                          outcome not in ("NF", CAREGIVER_OUTCOME), outcome,
                          float(session.reward[s, a, s2]), session.level_of(s2), belief,
                          _outcome_reading(session, s)[1]))
        if robot is not None:
            robot.observe(a, robot_observation(session, s2))
        s = s2
    return turns


def _outcome_reading(session, s: int) -> tuple[str, str | None]:
    """The last outcome of true state ``s`` and, with every-turn sensors, the reading that
    came with it (``"RR/high"``: RR, high); None without sensors."""
    name = session.outcome_of(s)
    if getattr(session, "sensed", None) is None:
        return name, None
    outcome, reading = name.split("/", 1)
    return outcome, reading


def constant_policy(session, text: str) -> Callable[[int, int], int]:
    """The action written as the paper writes it (``[1.0, M]``), at every turn;
    ``SettingsError`` for text that names no action of the settings."""
    wanted = text.replace(" ", "").upper()
    for a in range(session.n_actions):
        if session.model.action_label(a).replace(" ", "").upper() == wanted:
            return lambda t, s, a=a: a
    choices = ", ".join(session.model.action_label(a) for a in range(session.n_actions))
    raise SettingsError(f"--policy {text!r} is not oracle, myopic, belief or an action such as "
                        f"[1.0, M] ({choices})")


def reference_policy(session, refs, name: str) -> Callable[[int, int], int]:
    """``oracle`` (the best plan, seeing engagement) or ``myopic`` (the one-step optimum at
    the current engagement)."""
    n_o = session.n_outcomes
    if name == "oracle":
        return lambda t, s: int(refs.oracle_policy[t, s // n_o])
    if name == "myopic":
        return lambda t, s: int(refs.myopic_policy[s // n_o])
    return constant_policy(session, name)


def greedy_policy(session, q: np.ndarray) -> Callable[[int, int], int]:
    """Acting greedily (lowest index among ties) on a learner's ``q`` (O, A) over what it
    sees."""
    return lambda t, s: int(np.argmax(q[session.observe[t, s]]))


def play_generator(seed: int) -> np.random.Generator:
    """The generator of a shown session: its own stream of the root seed, apart from every
    replica's."""
    return np.random.Generator(np.random.PCG64(
        np.random.SeedSequence(entropy=check_seed(seed), spawn_key=PLAY_KEY)))


def trained_q(job, seed: int) -> np.ndarray:
    """Replica 0's ``q`` at the end of ``job`` (the learner as trained by ``pwdsim train`` with
    the same seed and settings)."""
    from pwdsim.sim.engine.replicas import run_replica

    return run_replica(job, replica_generator(seed, 0)).q


@dataclass(frozen=True)
class ShownSession:
    """A session played for reading: the profile, who played it (``policy``: oracle, myopic,
    an action, or the learner's name with its training), the seed, the turns, the session's
    return, and the exact expected return of that policy over a session (its mean over
    infinitely many sessions)."""

    profile: str
    policy: str
    seed: int
    turns: list[Turn]
    expected: float

    @property
    def total(self) -> float:
        return sum(t.reward for t in self.turns)


def play_session(profile, settings, policy: str | None = None, *,
                 confirm: bool = True) -> ShownSession:
    """Session 0 of ``profile`` (which must have dynamics) played by ``policy`` (``oracle``,
    ``myopic``, ``belief``, an action such as ``[1.0, M]``) or, when None, by
    ``settings.agent`` acting greedily after ``settings.epochs`` epochs of training (replica 0 of ``pwdsim train``);
    a learner that tracks the hidden engagement (``belief``, ``psrl-belief``) plays as its
    own robot, its belief shown.
    The session's draws come from ``play_generator(settings.seed)``. Without ``confirm``, a
    training over ``WORK_LIMIT`` turns is refused first (``pwdsim.sim.work.check_work``)."""
    from pwdsim.sim.exact.oracle import greedy_value, policy_values, session_references
    from pwdsim.sim.jobs import make_job

    if profile.dynamics is None:
        raise SettingsError(f"profile {profile.name!r} has no dynamics: its episodes are the "
                            "paper's single exchange; `pwdsim session` needs a profile with "
                            "sessions (docs/sessions.md)")
    from pwdsim.sim.sensors import learner_observation, refuse_sensors

    if policy == "belief":
        refuse_sensors(profile, "the belief robot")
    observation = learner_observation(profile, settings) \
        if policy is None or policy == "belief" else settings.observe
    if policy is None:  # the learner trains first: one replica, settings.epochs epochs
        from pwdsim.sim.work import check_work, training_work

        check_work(training_work([profile], settings, replicas=1), confirm)
    session, refs = session_references(profile, settings, observation)
    robot = None
    if policy == "belief":
        from pwdsim.sim.learners import belief

        robot, value = belief.robot(None, None, None, session)
        turns = play(session, None, play_generator(settings.seed), robot=robot)
        name = "belief (the best plan on its belief; engagement hidden"
        name += "; with the readings)" if seen_readings(session) > 1 else ")"
        return ShownSession(profile.name, name, int(settings.seed), turns, value)
    if policy is None and getattr(load_learner(settings.agent), "SESSIONS", False):
        if not hasattr(load_learner(settings.agent), "robot"):
            raise SettingsError(f"{settings.agent} is trained and compared (pwdsim train, "
                                "pwdsim compare), not yet played turn by turn by pwdsim "
                                "session; play q-learning, belief, psrl-belief or shielded "
                                "instead")
        return _learner_session(profile, session, settings)
    if policy is None:
        q = trained_q(make_job(session, settings), settings.seed)
        act = greedy_policy(session, q)
        name = f"{settings.agent} after {settings.epochs} epochs (sees {settings.observe})"
        expected = greedy_value(session, q)
    else:
        act = reference_policy(session, refs, policy)
        name = policy
        table = np.array([[act(t, s) for s in range(session.n_states)]
                          for t in range(session.turns)])
        expected = float(session.start @ policy_values(
            session.transition[0], session.reward, session.turns, session.gamma, table)[0])
    turns = play(session, act, play_generator(settings.seed))
    return ShownSession(profile.name, name, int(settings.seed), turns, expected)


#: Sessions that estimate a trained belief learner's expected return in ``pwdsim session``.
ESTIMATE_SESSIONS = 1000


def _learner_session(profile, session, settings) -> ShownSession:
    """Session 0 played by a learner that tracks the hidden engagement (``belief``,
    ``psrl-belief``) as replica 0 of ``pwdsim train`` left it: its own robot
    (``learner.robot``), the belief it chose from shown at each turn. Its expected return is
    the solver's value for ``belief``; for a learner whose model is its own, the mean of
    ``ESTIMATE_SESSIONS`` simulated sessions (on their own stream of the seed)."""
    from pwdsim.sim.engine.replicas import run_replica
    from pwdsim.sim.jobs import make_job

    learner = load_learner(settings.agent)
    job = make_job(session, settings)
    run = run_replica(job, replica_generator(settings.seed, 0))
    robot, exact = learner.robot(job.params, run.q, run.stats, session)
    turns = play(session, None, play_generator(settings.seed), robot=robot)
    name = f"{settings.agent} after {settings.epochs} epochs (engagement hidden; its belief shown"
    if exact is None:
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(
            entropy=check_seed(settings.seed), spawn_key=(*PLAY_KEY, 1))))
        exact = float(np.mean([sum(t.reward for t in play(session, None, rng, robot=robot))
                               for _ in range(ESTIMATE_SESSIONS)]))
        name += f"; expected return estimated from {ESTIMATE_SESSIONS:,} sessions"
    return ShownSession(profile.name, name + ")", int(settings.seed), turns, exact)


def simulate_robot(session, robot, n: int, seed: int) -> np.ndarray:
    """The returns (n,) of ``n`` sessions played by ``robot`` (a ``BeliefRobot``), session k
    on replica k's generator of ``seed`` (``pwdsim.sim.engine.seeding``)."""
    return np.array([sum(t.reward for t in play(session, None, replica_generator(seed, k),
                                                robot=robot)) for k in range(n)])
