"""Logged sessions as arrays: N sessions of at most T turns, and simulating them fast.

``Logged`` holds, per (session, turn): the action index, whether the robot followed up, the
outcome (``pwdsim.sim.model.mdp.STATES`` index: 1 NF, 2 RR, 3 IR, 4 NR), the reward, the
logging policy's probability of the action taken (its propensity; NaN when unknown), the
engagement level index (-1 when not recorded) and a mask of the turns that happened.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.offline.model import N_OUTCOMES, OfflineModel
from pwdsim.offline.policies import TablePolicy, state_table
from pwdsim.sim.model.mdp import NO_FOLLOW_UP, cumulative


@dataclass(frozen=True, eq=False)
class Logged:
    """``action`` (N, T) int64, ``followed`` (N, T) bool, ``outcome`` (N, T) int64, ``reward``
    (N, T) float, ``propensity`` (N, T) float, ``level`` (N, T) int64, ``mask`` (N, T) bool;
    ``rates`` (A,) and ``difficulty`` (A,) of the action set; ``sessions`` the sessions'
    names (for messages) or None."""

    action: np.ndarray
    followed: np.ndarray
    outcome: np.ndarray
    reward: np.ndarray
    propensity: np.ndarray
    level: np.ndarray
    mask: np.ndarray
    rates: np.ndarray
    difficulty: np.ndarray
    sessions: tuple[str, ...] | None = None

    @property
    def n_sessions(self) -> int:
        return int(self.action.shape[0])

    @property
    def turns(self) -> int:
        return int(self.action.shape[1])

    @property
    def n_actions(self) -> int:
        return len(self.rates)

    def session_name(self, i: int) -> str:
        return self.sessions[i] if self.sessions else str(i + 1)

    def subset(self, index: np.ndarray) -> Logged:
        """The sessions ``index`` (an index array or boolean mask over sessions)."""
        names = None if self.sessions is None else tuple(np.asarray(self.sessions)[index])
        return Logged(self.action[index], self.followed[index], self.outcome[index],
                      self.reward[index], self.propensity[index], self.level[index],
                      self.mask[index], self.rates, self.difficulty, names)


def simulate_logged(model: OfflineModel, behaviour: TablePolicy, n: int,
                    rng: np.random.Generator) -> Logged:
    """``n`` sessions of ``model`` under ``behaviour``, all drawn from ``rng`` at once
    (vectorised over sessions: a study of 1,000 sessions of 20 turns takes milliseconds)."""
    table = state_table(behaviour, model)  # (T, S, A)
    cum_a = cumulative(table)
    cum_s = cumulative(model.transition)  # (S, A, S)
    t_ = model.turns
    shape = (n, t_)
    action = np.empty(shape, dtype=np.int64)
    outcome = np.empty(shape, dtype=np.int64)
    reward = np.empty(shape)
    propensity = np.empty(shape)
    level = np.empty(shape, dtype=np.int64)
    s = (cumulative(model.start)[None, :] <= rng.random(n)[:, None]).sum(axis=1)
    rows = np.arange(n)
    for t in range(t_):
        a = (cum_a[t, s] <= rng.random(n)[:, None]).sum(axis=1)
        s2 = (cum_s[s, a] <= rng.random(n)[:, None]).sum(axis=1)
        action[:, t], level[:, t] = a, s // N_OUTCOMES
        outcome[:, t] = s2 % N_OUTCOMES
        reward[:, t] = model.reward[s, a, s2]
        propensity[:, t] = table[t, s, a]
        s = s2
    del rows
    return Logged(action, outcome != NO_FOLLOW_UP, outcome, reward, propensity, level,
                  np.ones(shape, dtype=bool), model.rates, model.difficulty)
