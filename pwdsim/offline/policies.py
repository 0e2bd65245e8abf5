"""Policies as tables of probabilities, and what they give at each logged turn.

A ``TablePolicy`` gives the probability of each action per (turn, observation): ``kind``
``outcome`` observes the last outcome (Q at a session's first turn, then NF, RR, IR, NR: the
paper's robot, blind to engagement); ``engagement`` observes the engagement level (a
one-step policy, as the paper's tables give one action per level, or an oracle that sees
engagement in sessions). A policy that depends on more of the history (a belief) is given to
the estimators directly as its distributions at the logged turns, (N, T, A).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.offline.model import N_OUTCOMES, OfflineModel
from pwdsim.sim.model.mdp import QUESTION

KINDS = ("outcome", "engagement")


@dataclass(frozen=True, eq=False)
class TablePolicy:
    """``probabilities`` (T', O, A), T' 1 (the same at every turn) or the model's turns; O the
    observations of ``kind`` (5 outcomes, or E levels); rows sum to 1. ``name`` for reports."""

    kind: str
    probabilities: np.ndarray
    name: str = "policy"

    def __post_init__(self):
        p = np.asarray(self.probabilities, dtype=float)
        if p.ndim == 2:
            p = p[None]
        if self.kind not in KINDS:
            raise SettingsError(f"unknown policy kind {self.kind!r}; use one of {', '.join(KINDS)}")
        if np.any(p < 0) or not np.allclose(p.sum(axis=-1), 1.0, atol=1e-9):
            raise SettingsError(f"policy {self.name!r}: each row must be probabilities "
                                "summing to 1")
        object.__setattr__(self, "probabilities", p)

    def at_turn(self, t: int) -> np.ndarray:
        """(O, A) at turn ``t`` (0-based)."""
        return self.probabilities[min(t, len(self.probabilities) - 1)]


def deterministic(kind: str, actions: np.ndarray, n_actions: int, name: str = "policy",
                  explore: float = 0.0) -> TablePolicy:
    """The policy taking ``actions`` ((O,) or (T, O) indices), with probability ``explore``
    spread evenly over all actions (so each keeps at least explore / A)."""
    actions = np.atleast_2d(np.asarray(actions, dtype=np.int64))
    p = np.full(actions.shape + (n_actions,), explore / n_actions)
    np.put_along_axis(p, actions[..., None], 1.0 - explore + explore / n_actions, axis=-1)
    return TablePolicy(kind, p, name)


def uniform(kind: str, n_observations: int, n_actions: int, name: str = "uniform") -> TablePolicy:
    return TablePolicy(kind, np.full((1, n_observations, n_actions), 1.0 / n_actions), name)


def observation_of_state(kind: str, n_states: int) -> np.ndarray:
    """(S,) the observation index of each true state."""
    s = np.arange(n_states)
    return s % N_OUTCOMES if kind == "outcome" else s // N_OUTCOMES


def state_table(policy: TablePolicy, model: OfflineModel) -> np.ndarray:
    """(T, S, A) the policy's probabilities at each true state of ``model``. A one-step model's
    outcome-observing policy sees Q (the only outcome before the single turn)."""
    obs = observation_of_state(policy.kind, model.n_states)
    if policy.kind == "outcome" and model.one_step:
        obs = np.full(model.n_states, QUESTION)
    _check_shape(policy, obs.max() + 1, model.n_actions)
    return np.stack([policy.at_turn(t)[obs] for t in range(model.turns)])


def logged_distributions(policy: TablePolicy, logged) -> np.ndarray:
    """(N, T, A) the policy's distribution at each logged turn (``pwdsim.offline.logged.
    Logged``). ``SettingsError`` for an engagement policy on turns whose engagement was not
    recorded."""
    obs = logged_observations(policy.kind, logged)
    _check_shape(policy, obs.max() + 1, logged.n_actions)
    n, t = obs.shape
    table = np.stack([policy.at_turn(k) for k in range(t)])  # (T, O, A)
    return table[np.arange(t)[None, :], obs]


def logged_observations(kind: str, logged) -> np.ndarray:
    """(N, T) what a policy of ``kind`` sees at each logged turn."""
    if kind == "outcome":
        obs = np.full(logged.action.shape, QUESTION, dtype=np.int64)
        obs[:, 1:] = logged.outcome[:, :-1]
        return obs
    missing = (logged.level < 0) & logged.mask
    if missing.any():
        i, t = np.argwhere(missing)[0]
        raise SettingsError(
            f"the policy acts on engagement, and session {logged.session_name(i)} turn {t + 1} "
            "(and perhaps others) has none recorded: a policy that sees engagement can be "
            "evaluated only on a log that annotates it")
    return np.where(logged.mask, logged.level, 0)


def _check_shape(policy: TablePolicy, n_obs: int, n_actions: int) -> None:
    o, a = policy.probabilities.shape[1:]
    if a != n_actions or o < n_obs:
        raise SettingsError(f"policy {policy.name!r} has {o} observations and {a} actions; the "
                            f"log needs {n_obs} and {n_actions}")
