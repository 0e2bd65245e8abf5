"""Exact values of table policies on a model, and a model's values at logged turns (for DR).

``policy_q`` is the finite-horizon evaluation of a stochastic policy over the true states:
``Q_t(s, a) = sum_s' P[s, a, s'] (R[s, a, s'] + gamma V_{t+1}(s'))``, ``V_t(s) = sum_a
pi_t(a | s) Q_t(s, a)``, ``V_T = 0``; the exact expected session return is ``start @ V_0``.
A policy that sees only the last outcome is a function of the true state, so this is exact
for it, as for one that sees engagement (``pwdsim.sim.exact.oracle.policy_values`` is the
deterministic special case, and a test checks the two agree).
"""

from __future__ import annotations

import numpy as np

from pwdsim.offline.model import N_OUTCOMES, OfflineModel, split_parts
from pwdsim.offline.policies import TablePolicy, state_table
from pwdsim.sim.model.mdp import QUESTION


def policy_q(model: OfflineModel, table: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``Q`` (T, S, A) and ``V`` (T + 1, S) of the policy ``table`` (T, S, A)."""
    p, r = model.transition, model.reward
    er = (p * r).sum(axis=2)
    t_ = model.turns
    q = np.empty((t_, model.n_states, model.n_actions))
    v = np.zeros((t_ + 1, model.n_states))
    for t in range(t_ - 1, -1, -1):
        q[t] = er + model.gamma * p @ v[t + 1]
        v[t] = (table[t] * q[t]).sum(axis=1)
    return q, v


def exact_value(model: OfflineModel, policy: TablePolicy) -> float:
    """The policy's exact expected session return from the model's start."""
    _, v = policy_q(model, state_table(policy, model))
    return float(model.start @ v[0])


def level_beliefs(model: OfflineModel, logged) -> np.ndarray:
    """(N, T, E) the model's belief over the engagement level before each logged turn: the
    recorded level where there is one, else the filter over the logged actions and outcomes
    (the rate's coin cancels in Bayes' rule)."""
    n_e = len(model.levels)
    q_states = np.arange(n_e) * N_OUTCOMES + QUESTION
    # p_level[e, a, e2, o]: from level e, action a, to level e2 with outcome o.
    p_level = model.transition[q_states].reshape(n_e, model.n_actions, n_e, N_OUTCOMES)
    n, t_ = logged.action.shape
    beliefs = np.empty((n, t_, n_e))
    b = np.broadcast_to(model.start[q_states], (n, n_e)).copy()
    b /= b.sum(axis=1, keepdims=True)
    for t in range(t_):
        known = logged.level[:, t] >= 0
        if known.any():
            b[known] = np.eye(n_e)[logged.level[known, t]]
        beliefs[:, t] = b
        step = p_level[:, logged.action[:, t], :, logged.outcome[:, t]]  # (N, E, E2)
        nb = np.einsum("ne,nef->nf", b, step)
        total = nb.sum(axis=1, keepdims=True)
        b = np.where(total > 0, nb / np.where(total > 0, total, 1.0), b)
    return beliefs


def logged_model_values(model: OfflineModel, table: np.ndarray, logged, pi: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
    """The model's ``q_taken`` and ``v_expected`` (N, T) at each logged turn, for the doubly
    robust estimator: the value of what the person met (the follow-up of the logged
    difficulty, or none) then following ``table`` (T, S, A, the candidate, or a stand-in for
    a candidate the table cannot express), and of the candidate's own distribution ``pi``
    (N, T, A) there, each averaged over the belief about the level."""
    q, v = policy_q(model, table)
    no, yes = split_parts(model)
    r = model.reward
    t_ = model.turns
    # part[t, s, a, f]: the value of the (no / yes) part of action a.
    ahead = r[None] + model.gamma * v[1:, None, None, :]  # (T, S, A, S')
    part = np.stack([(no[None] * ahead).sum(axis=-1), (yes[None] * ahead).sum(axis=-1)], axis=-1)
    beliefs = level_beliefs(model, logged)  # (N, T, E)
    n_e = len(model.levels)
    previous = np.full(logged.action.shape, QUESTION, dtype=np.int64)
    previous[:, 1:] = logged.outcome[:, :-1]
    if model.one_step:
        previous[:] = QUESTION
    states = np.arange(n_e)[None, None, :] * N_OUTCOMES + previous[..., None]  # (N, T, E)
    turn = np.arange(t_)[None, :, None]
    taken = part[turn, states, logged.action[..., None], logged.followed[..., None].astype(int)]
    q_taken = (beliefs * taken).sum(axis=-1)
    expected = (q[turn, states] * pi[:, :, None, :]).sum(axis=-1)  # (N, T, E)
    v_expected = (beliefs * expected).sum(axis=-1)
    return q_taken, v_expected


def every_one_step_turn(model: OfflineModel):
    """A ``Logged`` of every one-step turn the model's action set allows: each level, each
    action, each outcome its rate permits (no follow-up if rate < 1; each response if rate
    > 0), the level recorded. For ranges fixed before the data."""
    from pwdsim.offline.logged import Logged

    rows = []
    for e in range(len(model.levels)):
        for a, (rate, _) in enumerate(model.actions):
            outcomes = ([1] if rate < 1 else []) + ([2, 3, 4] if rate > 0 else [])
            rows += [(e, a, o) for o in outcomes]
    e, a, o = (np.array(c, dtype=np.int64)[:, None] for c in zip(*rows, strict=True))
    s = e * N_OUTCOMES + QUESTION
    reward = model.reward[s, a, e * N_OUTCOMES + o]
    shape = a.shape
    return Logged(a, o != 1, o, reward, np.ones(shape), e, np.ones(shape, dtype=bool),
                  model.rates, model.difficulty)


def one_step_widths(model: OfflineModel, table_pi: np.ndarray, table_mu: np.ndarray,
                    distributions, pool_no_follow_up: bool = True) -> tuple[float, float]:
    """The exact widths of a one-step session's DR value and DR gain under ``model`` (fixed
    before the data: the profile given, or the other folds' fit): their largest minus their
    least over every turn the model allows (``every_one_step_turn``) where the logging
    policy can produce what the person met. ``distributions(which, logged)`` gives the
    candidate's (``"pi"``) or the logging policy's (``"mu"``) distributions (N, T, A)."""
    from pwdsim.offline import estimators as est

    every = every_one_step_turn(model)
    pi, mu = distributions("pi", every), distributions("mu", every)
    d_taken = every.difficulty[every.action]
    den = est.effective(mu, every.followed, d_taken, every.rates, every.difficulty,
                        pool_no_follow_up)
    keep = den[:, 0] > 0
    every = every.subset(keep)
    pi, mu = pi[keep], mu[keep]
    rho = est.ratios(every, pi, mu, pool_no_follow_up)
    q, v = logged_model_values(model, table_pi, every, pi)
    q_mu, v_mu = logged_model_values(model, table_mu, every, mu)
    x = est.doubly_robust(every.reward, rho, every.mask, model.gamma, q, v)
    x_mu = est.doubly_robust(every.reward, np.ones_like(rho), every.mask, model.gamma, q_mu, v_mu)
    return float(x.max() - x.min()), float((x - x_mu).max() - (x - x_mu).min())
