"""Sessions: many turns in a row, engagement changing with what happens, cognition declining.

Description
    A session is ``turns`` turns. At each turn the person, at their current engagement (hidden
    from the robot), asks a question; the robot answers and, with the chosen rate, asks a
    follow-up of the chosen difficulty; the response is drawn from the profile at that
    engagement and difficulty (``no_follow_up`` when the robot did not follow up); the reward
    is the paper's for that outcome; then the next engagement is drawn from the profile's
    ``dynamics`` row of (engagement, outcome[, difficulty]). See docs/sessions.md.
States
    True state ``e * 5 + o``: engagement level ``e`` (the profile's levels, most engaged first)
    and the last outcome ``o`` (``pwdsim.sim.model.mdp.STATES``: Q at a session's first turn, then
    NF, RR, IR, NR). No state is terminal: a session ends after ``turns`` steps.
Observations
    What a learner sees, ``observe[t, s]``: the last outcome (the paper's five states), or, for
    the reference learner that sees engagement, ``t * E + e`` (the turn and the level).
Actions
    As in the one-step model (``pwdsim.sim.model.mdp``), rate-major.
Starting state
    ``(e, Q)`` with the profile's ``dynamics.start`` probability of level ``e``.
Rewards
    The paper's, by outcome and difficulty, as in the one-step model.
Progression
    With ``dynamics.progression``, session ``k`` (0-based) responds with the mix
    ``(1 - k/N) own + (k/N) target`` for ``k < N``, the target's from then on: ``transition``
    has one slice per distinct session, ``K = N + 1`` (1 without progression).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.model.mdp import (
    IRRELEVANT,
    NO_FOLLOW_UP,
    NO_RESPONSE,
    QUESTION,
    RELEVANT,
    STATES,
    DialogueModel,
    action_pairs,
    check_model,
)
from pwdsim.sim.model.readings import IGNORED, READINGS, with_readings
from pwdsim.vocab import DIFFICULTIES

#: The observations a session learner may be given.
OBSERVATIONS = ("outcome", "engagement")

#: The last outcomes, by state index, and the dynamics row each one reads.
OUTCOME_ROWS = {NO_FOLLOW_UP: "no_follow_up", RELEVANT: "relevant", IRRELEVANT: "irrelevant",
                NO_RESPONSE: "none"}

#: The label of a session model's single "level" in results.
SESSION_LEVEL = "session"


@dataclass(frozen=True, eq=False)
class SessionModel:
    """A compiled session model. E levels, S = 5E true states, A actions, T turns, K sessions.

    ``levels`` the engagement levels; ``transition`` (K, S, A, S) and ``reward`` (S, A, S);
    ``start`` (S,); ``turns`` T; ``gamma`` the discount of a session's return;
    ``observation`` which of ``OBSERVATIONS`` learners see, ``observe`` (T, S) int64 the
    observation index of each true state at each turn, ``observations`` their names;
    ``model`` the ``DialogueModel`` of session 0 over the true states (for learners that read
    the rewards or the actions), ``profile_name``, ``cognition`` the profile's stated one (a
    Bayesian learner's prior may be centred on the built-in user of it); ``limits`` the
    profile's safety limits ({"low_turns": L[, "calls": C]}, None without a ``safety``
    section), which a safe learner keeps; ``sensed`` (``pwdsim.sim.model.readings.Sensed``)
    what a model with every-turn readings was built from, None without them.
    """

    levels: tuple[str, ...]
    actions: tuple[tuple[float, str], ...]
    transition: np.ndarray
    reward: np.ndarray
    start: np.ndarray
    turns: int
    gamma: float
    observation: str
    observe: np.ndarray
    observations: tuple[str, ...]
    model: DialogueModel
    profile_name: str
    cognition: str = ""
    outcomes: tuple[str, ...] = STATES
    limits: dict | None = None
    sensed: object = None

    @property
    def n_outcomes(self) -> int:
        """The last outcomes a true state records (``outcomes``): 5, or 6 with a caregiver."""
        return len(self.outcomes)

    @property
    def n_sessions(self) -> int:
        """K: the distinct sessions (1 without progression)."""
        return int(self.transition.shape[0])

    @property
    def n_states(self) -> int:
        return int(self.transition.shape[1])

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    @property
    def n_observations(self) -> int:
        return len(self.observations)

    def level_of(self, s: int) -> str:
        return self.levels[s // self.n_outcomes]

    def outcome_of(self, s: int) -> str:
        return self.outcomes[s % self.n_outcomes]


def state_index(e: int, outcome: int) -> int:
    """The true state of level index ``e`` with last outcome ``outcome``."""
    return e * len(STATES) + outcome


def response_tables(profile, target=None) -> list[np.ndarray]:
    """The response tables of each distinct session: K arrays (E, 3, 3) of (level, difficulty,
    relevant/irrelevant/none); K = 1 without progression, else N + 1 with session k's mix."""
    own = np.array([profile.table(lvl) for lvl in profile.levels])
    progression = profile.dynamics.progression
    if progression is None:
        return [own]
    theirs = np.array([target.table(lvl) for lvl in profile.levels])
    n = int(progression.sessions)
    return [(1 - k / n) * own + (k / n) * theirs for k in range(n)] + [theirs]


def compile_session(profile, settings, *, observation: str = "outcome",
                    target=None) -> SessionModel:
    """The session model of ``profile`` (which must have ``dynamics``) under ``settings``;
    ``target`` is the loaded profile its progression declines toward (when it has one).

    Raises ``SettingsError`` for a profile without dynamics, an unknown observation, or a
    progression whose target is not given or lacks one of the profile's levels.
    """
    dynamics = profile.dynamics
    if dynamics is None:
        raise SettingsError(f"profile {profile.name!r} has no dynamics section: it describes the "
                            "paper's single exchange, not sessions (see docs/sessions.md)")
    if observation in (READINGS, IGNORED):
        return _with_readings(profile, compile_session(profile, settings, target=target),
                              see=observation == READINGS)
    if observation not in OBSERVATIONS:
        raise SettingsError(f"unknown observation {observation!r}; use one of "
                            f"{', '.join(OBSERVATIONS)}")
    if dynamics.progression is not None:
        if target is None:
            raise SettingsError(f"profile {profile.name!r} declines toward "
                                f"{dynamics.progression.toward!r}: load that profile too")
        missing = [lvl for lvl in profile.levels if lvl not in target.levels]
        if missing:
            raise SettingsError(f"profile {target.name!r}, which {profile.name!r} declines toward, "
                                f"lacks the {', '.join(missing)} engagement level(s)")
    levels = profile.levels
    n_e, n_o = len(levels), len(STATES)
    actions = action_pairs(settings)
    n_s, n_a = n_e * n_o, len(actions)
    rw = settings.rewards
    outcome_reward = np.zeros((n_a, n_o))
    for a, (_, difficulty) in enumerate(actions):
        value = float(settings.difficulty_values[difficulty])
        outcome_reward[a, NO_FOLLOW_UP] = rw.no_follow_up.of(value)
        outcome_reward[a, RELEVANT] = rw.relevant.of(value)
        outcome_reward[a, IRRELEVANT] = rw.irrelevant.of(value)
        outcome_reward[a, NO_RESPONSE] = rw.none.of(value)
    # next_level[e, a, outcome, e']: the dynamics rows, per action's difficulty.
    next_level = np.zeros((n_e, n_a, n_o, n_e))
    for e, lvl in enumerate(levels):
        rows = getattr(dynamics.engagement, lvl)
        for a, (_, difficulty) in enumerate(actions):
            for outcome, key in OUTCOME_ROWS.items():
                next_level[e, a, outcome] = getattr(rows, key).after(difficulty).vector(levels)
    tables = np.array(response_tables(profile, target))  # (K, E, 3, 3)
    rates = np.array([rate for rate, _ in actions])
    asked = np.array([DIFFICULTIES.index(d) for _, d in actions])
    # outcome[k, e, a, o]: P(outcome o | level e, action a) in session k, o in NF, RR, IR, NR.
    outcome = np.empty((len(tables), n_e, n_a, n_o - 1))
    outcome[..., 0] = 1.0 - rates
    outcome[..., 1:] = rates[None, None, :, None] * tables[:, :, asked, :]
    # joint[k, e, a, e2, o]: the next true state (e2, o); the last outcome does not matter, so
    # every row of level e is the same.
    joint = np.zeros((len(tables), n_e, n_a, n_e, n_o))
    joint[..., 1:] = (outcome[..., None] * next_level[None, :, :, 1:, :]).transpose(0, 1, 2, 4, 3)
    transition = np.ascontiguousarray(np.broadcast_to(
        joint.reshape(len(tables), n_e, 1, n_a, n_s), (len(tables), n_e, n_o, n_a, n_s)
    ).reshape(len(tables), n_s, n_a, n_s))
    reward = np.zeros((n_s, n_a, n_s))
    for s2 in range(n_s):
        reward[:, :, s2] = outcome_reward[None, :, s2 % n_o]
    start = np.zeros(n_s)
    for e, p in enumerate(dynamics.start.vector(levels)):
        start[state_index(e, QUESTION)] = p
    turns = int(dynamics.turns)
    observe, names = _observations(observation, levels, turns)
    for array in (transition, reward, start, observe):
        array.flags.writeable = False
    model = DialogueModel(
        states=tuple(f"{lvl}/{o}" for lvl in levels for o in STATES),
        actions=actions,
        transition=transition[0],
        reward=reward,
        terminal=_frozen(np.zeros(n_s, dtype=bool)),
        start=start,
        start_state=int(np.argmax(start)),
        max_steps=turns,
        engagement=SESSION_LEVEL,
        profile_name=profile.name,
    )
    check_model(model)
    for k in range(1, transition.shape[0]):
        check_model(DialogueModel(**{**model.__dict__, "transition": transition[k]}))
    compiled = SessionModel(levels, actions, transition, reward, start, turns,
                            float(settings.gamma), observation, observe, names, model,
                            profile.name, profile.cognition, limits=session_limits(profile))
    if profile.caregiver is not None:
        from pwdsim.sim.model.caregiver import with_caregiver

        return with_caregiver(compiled, profile, settings)
    return compiled


def session_limits(profile) -> dict | None:
    """The profile's safety limits ({"low_turns": L}, with "calls" when given), or None
    without a ``safety`` section (``pwdsim.sim.exact.constrained.safety_limits`` reads them
    here)."""
    safety = getattr(profile, "safety", None)
    if safety is None:
        return None
    limits = {"low_turns": float(safety.low_turns)}
    if safety.calls is not None:
        limits["calls"] = float(safety.calls)
    return limits


def _with_readings(profile, session: SessionModel, see: bool) -> SessionModel:
    """``session`` whose learners also see the profile's every-turn readings
    (``pwdsim.sim.model.readings``)."""
    from pwdsim.sim.model.pomdp import from_session
    from pwdsim.sim.model.sensing import EVERY_TURN, sensor_specs, with_sensors

    specs = [s for s in sensor_specs(profile) if s.when == EVERY_TURN]
    if not specs:
        raise SettingsError(f"profile {profile.name!r}: observing readings needs every-turn "
                            "sensors; observe 'outcome' instead (docs/sensing.md)")
    sensing = with_sensors(from_session(session), specs)
    return with_readings(session, sensing.every, sensing.every_cost, sensing.every_readings,
                         see=see)


def _observations(observation: str, levels: tuple[str, ...], turns: int):
    """``observe`` (T, S) and the observations' names."""
    n_e, n_o = len(levels), len(STATES)
    s = np.arange(n_e * n_o)
    if observation == "outcome":
        observe = np.tile(s % n_o, (turns, 1))
        names = STATES
    else:
        observe = (np.arange(turns)[:, None] * n_e + s[None, :] // n_o)
        names = tuple(f"turn {t + 1}/{lvl}" for t in range(turns) for lvl in levels)
    return np.ascontiguousarray(observe, dtype=np.int64), names


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


def progression_target(profile):
    """The loaded profile ``profile``'s progression declines toward, or None without one
    (``ProfileError`` if it cannot be loaded)."""
    from pwdsim.profiles.check import load_profile
    from pwdsim.profiles.sessions import load_target

    dynamics = profile.dynamics
    if dynamics is None or dynamics.progression is None:
        return None
    if profile.target is not None:
        return profile.target
    return load_target(dynamics.progression.toward, profile.folder, load_profile)


def final_session(session: SessionModel, settings) -> int:
    """The index of the distinct session a replica's last episode uses (its decline reached
    by the end of training; 0 without progression)."""
    return min(settings.epochs * settings.episodes_per_epoch - 1, session.n_sessions - 1)
