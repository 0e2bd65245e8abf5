"""The dialogue as a small finite MDP in dense arrays, compiled from a profile and the settings.

Description
    A person asks the robot a (repetitive) question; the robot answers and, with the chosen
    follow-up rate, asks a follow-up question of the chosen difficulty; the person answers it
    relevantly, irrelevantly or not at all, with the profile's probabilities at one engagement
    level (Yuan et al., sections II.A and II.B). The paper's episodes are one step long.
States
    ``Q`` (the person asks a question), ``NF`` (no follow-up), ``RR``, ``IR``, ``NR`` (a
    relevant, irrelevant or no response to the follow-up), indices 0-4 in that order.
Actions
    Pairs (follow-up rate, difficulty), **rate-major**: index ``i_rate * n_difficulties +
    i_difficulty``, so with the paper's settings 0 is (0.1, easy), 1 is (0.1, moderate), ...,
    11 is (1.0, difficult). ``DialogueModel.actions`` lists them.
Starting state
    ``Q``, with probability 1 (``start`` is one-hot).
Rewards
    Each outcome's ``base + per_difficulty * value of the chosen difficulty`` (``Settings.
    rewards``): with the paper's settings NF 0, RR +d, IR +0.5, NR -0.2 d.
Episode end
    On reaching a terminal state (NF, RR, IR, NR), after one step here. Terminal states are
    absorbing with reward 0, so that every row of ``transition`` is a distribution.
Arguments
    ``compile_model(profile, engagement, settings)``.

Nothing here assumes one step: the engine and the solver read only these arrays, so a later
model with more states (a multi-step dialogue, a hidden engagement) compiles to the same shapes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.vocab import CALL_ACTION, DIFFICULTY_LETTERS, ENGAGEMENT_LEVELS

#: State names, in index order.
STATES: tuple[str, ...] = ("Q", "NF", "RR", "IR", "NR")
QUESTION, NO_FOLLOW_UP, RELEVANT, IRRELEVANT, NO_RESPONSE = range(len(STATES))

#: How far a row of ``transition`` may be from summing to 1.
ROW_SUM_TOLERANCE = 1e-12


@dataclass(frozen=True, eq=False)
class DialogueModel:
    """A finite MDP as dense, read-only arrays. S states, A actions.

    ``transition``: (S, A, S) probabilities ``P[s, a, s']``; ``reward``: (S, A, S) rewards
    ``R[s, a, s']``; ``terminal``: (S,) bool; ``start``: (S,) start distribution;
    ``start_state``: the index whose value the metrics report (V(Question));
    ``max_steps``: the longest episode the model allows (a guard for the kernel's loop).
    """

    states: tuple[str, ...]
    actions: tuple[tuple[float, str], ...]
    transition: np.ndarray
    reward: np.ndarray
    terminal: np.ndarray
    start: np.ndarray
    start_state: int
    max_steps: int
    engagement: str
    profile_name: str

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    def action_label(self, a: int) -> str:
        """Action ``a`` the way the paper writes it, e.g. ``[1.0, D]`` (``call``: the caregiver)."""
        if self.actions[a] == CALL_ACTION:
            return "call"
        rate, difficulty = self.actions[a]
        return f"[{rate:.1f}, {DIFFICULTY_LETTERS[difficulty]}]"


def action_pairs(settings) -> tuple[tuple[float, str], ...]:
    """The actions of the settings in index order (rate-major): ``(rate, difficulty)`` pairs."""
    return tuple((float(r), d) for r in settings.rates for d in settings.difficulties)


def compile_model(profile, engagement: str, settings) -> DialogueModel:
    """The paper's one-step dialogue for ``profile`` at ``engagement`` under ``settings``.

    Raises ``SettingsError`` when the profile has no such engagement level.
    """
    check_engagement(profile, engagement)
    table = dict(zip(("easy", "moderate", "difficult"), profile.table(engagement), strict=True))
    actions = action_pairs(settings)
    n_s, n_a = len(STATES), len(actions)
    p = np.zeros((n_s, n_a, n_s))
    r = np.zeros((n_s, n_a, n_s))
    rw = settings.rewards
    for a, (rate, difficulty) in enumerate(actions):
        value = float(settings.difficulty_values[difficulty])
        relevant, irrelevant, none = table[difficulty]
        p[QUESTION, a, NO_FOLLOW_UP] = 1.0 - rate
        p[QUESTION, a, RELEVANT] = rate * relevant
        p[QUESTION, a, IRRELEVANT] = rate * irrelevant
        p[QUESTION, a, NO_RESPONSE] = rate * none
        r[QUESTION, a, NO_FOLLOW_UP] = rw.no_follow_up.of(value)
        r[QUESTION, a, RELEVANT] = rw.relevant.of(value)
        r[QUESTION, a, IRRELEVANT] = rw.irrelevant.of(value)
        r[QUESTION, a, NO_RESPONSE] = rw.none.of(value)
    terminal = np.zeros(n_s, dtype=bool)
    terminal[[NO_FOLLOW_UP, RELEVANT, IRRELEVANT, NO_RESPONSE]] = True
    for s in np.flatnonzero(terminal):
        p[s, :, s] = 1.0  # absorbing, reward 0
    start = np.zeros(n_s)
    start[QUESTION] = 1.0
    model = DialogueModel(
        states=STATES,
        actions=actions,
        transition=_frozen(p),
        reward=_frozen(r),
        terminal=_frozen(terminal),
        start=_frozen(start),
        start_state=QUESTION,
        max_steps=episode_horizon(p, terminal, start),
        engagement=engagement,
        profile_name=profile.name,
    )
    check_model(model)
    return model


def check_engagement(profile, engagement) -> None:
    """Raise ``SettingsError`` unless ``engagement`` is a level that ``profile`` has."""
    if engagement not in ENGAGEMENT_LEVELS:
        raise SettingsError(
            f"unknown engagement level {engagement!r}; use one of {', '.join(ENGAGEMENT_LEVELS)}"
        )
    if engagement not in profile.levels:
        raise SettingsError(
            f"profile {profile.name!r} has no {engagement!r} engagement level; "
            f"choose one of {', '.join(profile.levels)}, or add that level to the profile"
        )


def check_model(model: DialogueModel) -> None:
    """Raise ``ValueError`` unless the arrays are a well-formed MDP: shapes agree, every row of
    ``transition`` and ``start`` is a distribution, rewards are finite."""
    n_s, n_a = model.n_states, model.n_actions
    p, r = model.transition, model.reward
    if p.shape != (n_s, n_a, n_s) or r.shape != p.shape:
        raise ValueError(f"transition and reward must have shape {(n_s, n_a, n_s)}")
    if model.terminal.shape != (n_s,) or model.start.shape != (n_s,):
        raise ValueError(f"terminal and start must have shape {(n_s,)}")
    if (p < 0).any() or (np.abs(p.sum(axis=2) - 1) > ROW_SUM_TOLERANCE).any():
        raise ValueError("every row P[s, a, :] must be a probability distribution")
    if (model.start < 0).any() or abs(model.start.sum() - 1) > ROW_SUM_TOLERANCE:
        raise ValueError("start must be a probability distribution")
    if not np.isfinite(r).all():
        raise ValueError("rewards must be finite")


def cumulative(probabilities: np.ndarray) -> np.ndarray:
    """Cumulative sums along the last axis, for sampling by one uniform draw ``u`` in [0, 1):
    the outcome is the first index whose cumulative value exceeds ``u``.

    Each row's value is forced to exactly 1.0 from its last positive entry on, so that a
    rounding error can neither leave ``u`` past the end nor send it to a zero-probability
    outcome at the end of the row. ``probabilities``: (..., K); returns the same shape.
    """
    cum = np.cumsum(probabilities, axis=-1)
    positive = probabilities > 0
    last = probabilities.shape[-1] - 1 - np.argmax(positive[..., ::-1], axis=-1)
    cum[np.arange(probabilities.shape[-1]) >= last[..., None]] = 1.0
    return cum


def episode_horizon(transition: np.ndarray, terminal: np.ndarray, start: np.ndarray) -> int:
    """The largest number of steps an episode can take: the longest path from a start state to
    a terminal state along positive-probability transitions. ``transition``: (S, A, S).

    Raises ``ValueError`` if a non-terminal cycle is reachable (episodes without a bound; a
    continuing model needs a horizon of its own, which this model does not have yet).
    """
    edges = (transition > 0).any(axis=1) & ~terminal[:, None]
    depth: dict[int, int] = {}
    on_path: set[int] = set()

    def longest(s: int) -> int:
        if terminal[s]:
            return 0
        if s in on_path:
            raise ValueError("the model has a cycle among non-terminal states")
        if s not in depth:
            on_path.add(s)
            depth[s] = 1 + max((longest(int(t)) for t in np.flatnonzero(edges[s])), default=0)
            on_path.discard(s)
        return depth[s]

    return max(longest(int(s)) for s in np.flatnonzero(start > 0))


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array
