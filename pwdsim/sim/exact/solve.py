"""The exact solution of a dialogue model: value iteration on the compiled arrays.

On the paper's one-step model value iteration is exact after one sweep (a second confirms
it): ``Q*(Q, a)`` is the expected reward of action ``a``. The same code serves models with
longer episodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.model.mdp import DialogueModel, check_engagement, compile_model

#: Actions whose value is within this of the best are all reported optimal.
OPTIMAL_TOLERANCE = 1e-12

#: Value iteration stops when no value changes by more than this in a sweep...
VI_TOLERANCE = 1e-13
#: ...or fails after this many sweeps (a model whose episodes need not end, with gamma 1).
VI_MAX_SWEEPS = 100_000


def value_iteration(model: DialogueModel, gamma: float) -> np.ndarray:
    """The optimal action values ``Q*`` (S, A) of ``model`` with discount ``gamma``.

    ``Q*[s, a] = sum_s' P[s, a, s'] (R[s, a, s'] + gamma V*(s'))``, ``V*(s') = max_a Q*[s',
    a]``, and ``V* = 0`` at terminal states. Raises ``SettingsError`` if it does not converge.
    """
    p, r = model.transition, model.reward
    live = ~model.terminal
    v = np.zeros(model.n_states)
    for _ in range(VI_MAX_SWEEPS):
        q = (p * (r + gamma * v[None, None, :])).sum(axis=2)
        q[~live] = 0.0
        new_v = q.max(axis=1)
        if np.max(np.abs(new_v - v)) <= VI_TOLERANCE:
            return q
        v = new_v
    raise SettingsError(
        f"value iteration did not converge in {VI_MAX_SWEEPS} sweeps; "
        "use a discount (gamma) below 1 for a model whose episodes need not end"
    )


@dataclass(frozen=True, eq=False)
class Solution:
    """The exact answer at one engagement level. A actions.

    ``q``: (A,) ``Q*(start, a)``; ``optimal``: the actions within ``OPTIMAL_TOLERANCE`` of the
    best; ``gap``: the best value minus the best value of a non-optimal action (``inf`` when
    every action is optimal); ``actions``: (rate, difficulty) of each action index.
    """

    engagement: str
    q: np.ndarray
    optimal: list[int]
    gap: float
    actions: tuple[tuple[float, str], ...]
    labels: tuple[str, ...]
    session_value: float | None = None
    epoch_values: np.ndarray | None = None

    @property
    def v_star(self) -> float:
        """``V*(start) = max_a Q*(start, a)``."""
        return float(self.q.max())

    @property
    def best_return(self) -> float:
        """The best expected return of an episode: ``v_star`` on the paper's model; for a
        session model, the oracle's expected session return from the start distribution
        (``q`` then holds the oracle's first-turn values at the most likely start level)."""
        return self.v_star if self.session_value is None else float(self.session_value)

    @property
    def return_reference(self):
        """What each epoch's average return is compared with for the regret curve: ``best_return``,
        or, for a person who declines across sessions, ``epoch_values`` (E,), the mean of the
        oracle values of the sessions each epoch holds."""
        return self.best_return if self.epoch_values is None else self.epoch_values

    def regret_of(self, action: int) -> float:
        """``V*(start) - Q*(start, action)``: what acting on ``action`` forgoes per episode."""
        return self.v_star - float(self.q[action])


def solution_of(model: DialogueModel, gamma: float) -> Solution:
    """The ``Solution`` of one compiled model."""
    return solution_from(model, value_iteration(model, gamma)[model.start_state])


def solution_from(model: DialogueModel, q: np.ndarray, session_value: float | None = None,
                  epoch_values: np.ndarray | None = None) -> Solution:
    """The ``Solution`` whose action values at the start are ``q`` (A,)."""
    best = q.max()
    optimal = [int(a) for a in np.flatnonzero(q >= best - OPTIMAL_TOLERANCE)]
    rest = np.delete(q, optimal)
    gap = float(best - rest.max()) if rest.size else math.inf
    return Solution(
        engagement=model.engagement,
        q=q,
        optimal=optimal,
        gap=gap,
        actions=model.actions,
        labels=tuple(model.action_label(a) for a in range(model.n_actions)),
        session_value=session_value,
        epoch_values=epoch_values,
    )


def solve(profile, settings, engagement: str | None = None) -> list[Solution]:
    """The exact solution at ``engagement``, or at every level the profile has (most engaged
    first) when it is ``None``. Raises ``SettingsError`` for a level the profile lacks."""
    levels = list(profile.levels) if engagement is None else [engagement]
    for level in levels:
        check_engagement(profile, level)
    return [
        solution_of(compile_model(profile, level, settings), float(settings.gamma))
        for level in levels
    ]
