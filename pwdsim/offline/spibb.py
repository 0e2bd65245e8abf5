"""Safe policy improvement with baseline bootstrapping (Laroche, Trichelair and Tachet des
Combes 2019, Pi_b-SPIBB) on a model fitted from the log.

The baseline is the policy that wrote the log. Where an (observation, action) pair was seen
fewer than ``threshold`` times, the new policy keeps the baseline's probability of it (the
model is not to be trusted there); the rest of each row's mass goes where the fitted model
says it earns most. The count of a pair uses the model's structure: an action (rate,
difficulty) is a coin of known rate between "no follow-up" and "a follow-up of that
difficulty", so its data are the turns at that observation that met either part: the pair's
count is the follow-ups of its difficulty seen there (and, for a rate below 1, at most the
turns without a follow-up seen there).

Policies here are stationary tables over the baseline's observation (the last outcome, or
the engagement level; per turn for a turn-engagement baseline). Rows are improved by
coordinate ascent: for each observation in turn, each way of placing the free mass on one
action is valued exactly on the fitted model (``pwdsim.offline.values``) and the best kept
if it beats the current row; sweeps repeat until none changes. The model's value never falls,
so the new policy is at least the baseline on the fitted model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.offline.model import OfflineModel
from pwdsim.offline.policies import TablePolicy, logged_observations, state_table
from pwdsim.offline.values import exact_value

#: SPIBB's N_wedge when none is given: pairs seen fewer times keep the baseline.
DEFAULT_THRESHOLD = 20
#: Sweeps of coordinate ascent at most.
MAX_SWEEPS = 20


@dataclass(frozen=True, eq=False)
class Improvement:
    """``policy`` the new table; ``baseline`` the old; ``counts`` (T', O, A) and
    ``bootstrapped`` (T', O, A) bool (kept at the baseline); the fitted model's exact values
    ``model_value`` (new) and ``model_baseline`` (old); ``sweeps`` done."""

    policy: TablePolicy
    baseline: TablePolicy
    counts: np.ndarray
    bootstrapped: np.ndarray
    model_value: float
    model_baseline: float
    sweeps: int


def pair_counts(logged, kind: str, turns: int, n_obs: int) -> np.ndarray:
    """(T', O, A) the data behind each (observation, action) pair, pooled over turns unless
    ``turns`` > 1 (then per turn): follow-ups of the action's difficulty seen there, capped
    by the turns without a follow-up for rates below 1."""
    obs = logged_observations(kind, logged)  # (N, T)
    t_idx = np.minimum(np.arange(logged.turns), turns - 1)[None, :].repeat(logged.n_sessions, 0)
    d = logged.difficulty[logged.action]
    m = logged.mask
    n_d = len(np.unique(logged.difficulty))
    asked = np.zeros((turns, n_obs, n_d))
    not_asked = np.zeros((turns, n_obs))
    f = m & logged.followed
    np.add.at(asked, (t_idx[f], obs[f], d[f]), 1)
    nf = m & ~logged.followed
    np.add.at(not_asked, (t_idx[nf], obs[nf]), 1)
    yes = asked[:, :, logged.difficulty]  # (T', O, A)
    no = not_asked[:, :, None]
    return np.where(logged.rates[None, None, :] < 1, np.minimum(yes, no), yes)


def improve(model: OfflineModel, baseline: TablePolicy, logged,
            threshold: int = DEFAULT_THRESHOLD) -> Improvement:
    """Pi_b-SPIBB on ``model`` (fitted from ``logged``) from ``baseline`` (the logging
    policy, as a table)."""
    base = baseline.probabilities
    turns, n_obs, n_a = base.shape
    counts = pair_counts(logged, baseline.kind, turns, n_obs)
    boot = counts < threshold
    current = base.copy()
    value = exact_value(model, TablePolicy(baseline.kind, current))
    start = value
    sweeps = 0
    for _ in range(MAX_SWEEPS):
        sweeps += 1
        changed = False
        for t in range(turns):
            for o in range(n_obs):
                free = ~boot[t, o]
                mass = float(base[t, o, free].sum())
                if not free.any() or mass <= 0:
                    continue
                best_row, best = None, value
                for a in np.flatnonzero(free):
                    row = np.where(boot[t, o], base[t, o], 0.0)
                    row[a] += mass
                    trial = current.copy()
                    trial[t, o] = row
                    v = exact_value(model, TablePolicy(baseline.kind, trial))
                    if v > best + 1e-12:
                        best, best_row = v, row
                if best_row is not None:
                    current[t, o] = best_row
                    value, changed = best, True
        if not changed:
            break
    return Improvement(TablePolicy(baseline.kind, current, "improved"), baseline, counts, boot,
                       value, start, sweeps)


def as_table(policy, n_levels: int) -> TablePolicy:
    """A policy file (constant, last-outcome, engagement, turn-engagement) as a table over its
    observation, for SPIBB (the belief kind has none)."""
    from pwdsim.offline.from_log import table_policy

    class _Levels:
        levels = policy.levels

    return table_policy(policy, _Levels)


def state_probabilities(policy: TablePolicy, model: OfflineModel) -> np.ndarray:
    """(T, S, A): the table over the model's true states (for callers that value it)."""
    return state_table(policy, model)
