"""The dialogue as one finite-horizon model over true states, for one-step and session profiles.

States ``e * 5 + o`` (``pwdsim.sim.model.session``): engagement level ``e`` and last outcome
``o`` (Q, NF, RR, IR, NR). A session profile gives its compiled session model (its first
session, under progression); a one-step profile gives a model of one turn whose start is
(level, Q) with every level equally likely, as ``pwdsim simulate`` draws one-step logs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.sim.model.mdp import NO_FOLLOW_UP, QUESTION, STATES, action_pairs, compile_model
from pwdsim.vocab import DIFFICULTIES

N_OUTCOMES = len(STATES)


@dataclass(frozen=True, eq=False)
class OfflineModel:
    """S = 5E true states, A actions, T turns.

    ``transition`` (S, A, S), ``reward`` (S, A, S), ``start`` (S,), ``turns`` T, ``gamma``;
    ``levels`` the engagement levels (most engaged first), ``actions`` (rate, difficulty)
    pairs rate-major, ``profile_name``; ``one_step`` when it stands for the paper's single
    exchange (a one-step policy then sees the level)."""

    transition: np.ndarray
    reward: np.ndarray
    start: np.ndarray
    turns: int
    gamma: float
    levels: tuple[str, ...]
    actions: tuple[tuple[float, str], ...]
    profile_name: str
    one_step: bool = False

    @property
    def n_states(self) -> int:
        return int(self.transition.shape[0])

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    @property
    def rates(self) -> np.ndarray:
        """(A,) each action's follow-up rate."""
        return np.array([r for r, _ in self.actions])

    @property
    def difficulty(self) -> np.ndarray:
        """(A,) each action's difficulty index (``pwdsim.vocab.DIFFICULTIES``)."""
        return np.array([DIFFICULTIES.index(d) for _, d in self.actions])

    def action_label(self, a: int) -> str:
        rate, difficulty = self.actions[a]
        return f"[{rate:.1f}, {difficulty[0].upper()}]"


def offline_model(profile, settings) -> OfflineModel:
    """The model of a loaded ``profile`` under ``settings`` (``SettingsError`` as the
    compilers raise it)."""
    if profile.dynamics is None:
        return _one_step(profile, settings)
    from pwdsim.sim.model.session import compile_session, progression_target

    session = compile_session(profile, settings, target=progression_target(profile))
    return OfflineModel(np.asarray(session.transition[0]), np.asarray(session.reward),
                        np.asarray(session.start), session.turns, session.gamma, session.levels,
                        session.actions, profile.name)


def _one_step(profile, settings) -> OfflineModel:
    levels = profile.levels
    actions = action_pairs(settings)
    n_e, n_a = len(levels), len(actions)
    n_s = n_e * N_OUTCOMES
    p = np.zeros((n_s, n_a, n_s))
    r = np.zeros((n_s, n_a, n_s))
    for e, level in enumerate(levels):
        m = compile_model(profile, level, settings)
        block = slice(e * N_OUTCOMES, (e + 1) * N_OUTCOMES)
        for s in range(N_OUTCOMES):  # every state of the level answers like Q: one turn only
            p[e * N_OUTCOMES + s, :, block] = m.transition[QUESTION]
            r[e * N_OUTCOMES + s, :, block] = m.reward[QUESTION]
    start = np.zeros(n_s)
    start[np.arange(n_e) * N_OUTCOMES + QUESTION] = 1.0 / n_e
    return OfflineModel(p, r, start, 1, float(settings.gamma), levels, actions, profile.name,
                        one_step=True)


def split_parts(model: OfflineModel) -> tuple[np.ndarray, np.ndarray]:
    """Each action's two parts, the known coin of its rate taken out: ``no`` and ``yes``
    (S, A, S), the next-state distribution given that the robot did not / did follow up
    (a row of zeros where that cannot happen: ``yes`` at rate 0, ``no`` at rate 1)."""
    outcome = np.arange(model.n_states) % N_OUTCOMES
    nf = outcome == NO_FOLLOW_UP
    rates = model.rates
    no = np.where(nf[None, None, :], model.transition, 0.0)
    yes = np.where(nf[None, None, :], 0.0, model.transition)
    with np.errstate(invalid="ignore", divide="ignore"):
        no = np.where(rates[None, :, None] < 1, no / (1 - rates)[None, :, None], 0.0)
        yes = np.where(rates[None, :, None] > 0, yes / rates[None, :, None], 0.0)
    return no, yes
