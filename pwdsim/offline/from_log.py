"""From files to the estimators' arrays: a session log with propensities, policy files, and
the model (a profile, or one fitted from the log), then ``evaluate_arrays``.

A log written under a policy file (the robot runtime's, or ``pwdsim simulate --policy
FILE``) has two more columns (docs/robot.md): ``policy`` (``ID@sha256:HEX``, the file that
chose) and ``propensity`` (the probability that file gave the action taken). The logging
policy's file itself, when found (``--logged FILE``, or ``ID.policy.json`` beside the log
with the same sha256), gives its whole distribution at each turn: then the ratios pool
across rates (``pwdsim.offline.estimators``) and the candidate's support is checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pwdsim.data.logs import LogRow, read_log
from pwdsim.offline.evaluate import Evaluation, EvaluationError, evaluate_arrays
from pwdsim.offline.logged import Logged
from pwdsim.offline.model import OfflineModel, offline_model
from pwdsim.offline.policies import TablePolicy
from pwdsim.vocab import DIFFICULTIES

OUTCOME_INDEX = {None: 1, "relevant": 2, "irrelevant": 3, "none": 4}
OUTCOME_NAMES = ("Q", "NF", "RR", "IR", "NR")


@dataclass
class LoggedFile:
    """A log read into arrays: ``logged``, the logging ``refs`` named in its ``policy``
    column, its ``display`` name, ``sha256``, ``rows`` (the rows, for the runtime's
    per-session calls) and the reader's ``notes``."""

    logged: Logged
    refs: tuple[str, ...]
    display: str
    sha256: str
    rows: list[list[LogRow]] = field(repr=False, default_factory=list)
    notes: list[str] = field(default_factory=list)



def _blank(n: int, t_: int) -> tuple[np.ndarray, ...]:
    """N sessions x T turns of a log before its rows are placed, each (N, T): the action
    (0), the outcome (1, no follow-up), the reward (0), the propensity (NaN: not logged), the
    engagement level (-1: not annotated) and the mask (False: no turn there)."""
    return (np.zeros((n, t_), dtype=np.int64), np.ones((n, t_), dtype=np.int64),
            np.zeros((n, t_)), np.full((n, t_), math.nan), np.full((n, t_), -1, dtype=np.int64),
            np.zeros((n, t_), dtype=bool))

def read_logged(path, settings, levels: tuple[str, ...], display: str | None = None
                ) -> LoggedFile:
    """The log at ``path`` as arrays; ``levels`` name the level indices (engagement not among
    them is an error at its row). ``LogError`` for a bad row, ``EvaluationError`` for an empty
    log or one of several policies."""
    from pwdsim.offline.fastlog import fast_columns
    from pwdsim.sim.model.mdp import action_pairs

    shown = display or str(path)
    fast = fast_columns(path, settings.rates, shown)
    if fast is not None:
        found = _from_columns(fast, settings, levels, shown)
        if found is not None:
            return found
    reader = read_log(Path(path), settings.rates, shown)
    actions = action_pairs(settings)
    index = {(r, d): a for a, (r, d) in enumerate(actions)}
    sessions: list[list[LogRow]] = []
    previous = None
    for row in reader.rows():
        if row.engagement is not None and row.engagement not in levels:
            raise reader.error(row.line, 0, "engagement",
                               f"level {row.engagement!r} is not one of the policy's "
                               f"({', '.join(levels)})")
        key = (row.person, row.session)
        if key != previous:
            sessions.append([])
            previous = key
        sessions[-1].append(row)
    if not sessions:
        raise EvaluationError(f"{reader.display}: the log has no rows; nothing to evaluate")
    n, t_ = len(sessions), max(len(s) for s in sessions)
    action, outcome, reward, propensity, level, mask = _blank(n, t_)
    rw = settings.rewards
    outcome_rewards = {1: rw.no_follow_up, 2: rw.relevant, 3: rw.irrelevant, 4: rw.none}
    refs = []
    for i, rows in enumerate(sessions):
        for t, row in enumerate(rows):
            ref, p = row.policy, math.nan if row.propensity is None else row.propensity
            a = index[(row.rate, row.difficulty)]
            o = OUTCOME_INDEX[row.response] if row.followed_up else 1
            action[i, t], outcome[i, t], mask[i, t] = a, o, True
            value = float(settings.difficulty_values[row.difficulty])
            reward[i, t] = outcome_rewards[o].of(value)
            propensity[i, t] = p
            level[i, t] = levels.index(row.engagement) if row.engagement else -1
            if ref and ref not in refs:
                refs.append(ref)
    rates = np.array([r for r, _ in actions])
    difficulty = np.array([DIFFICULTIES.index(d) for _, d in actions])
    names = tuple(f"{rows[0].session}" + (f" of {rows[0].person}" if rows[0].person else "")
                  for rows in sessions)
    logged = Logged(action, outcome != 1, outcome, reward, propensity, level, mask, rates,
                    difficulty, names)
    notes = list(reader.notes)
    return LoggedFile(logged, tuple(refs), reader.display, reader.sha256, sessions, notes)


def _from_columns(fast, settings, levels, display) -> LoggedFile | None:
    """The fast path's columns as a ``LoggedFile`` (None to let the reader explain a level
    the policy does not have)."""
    from pwdsim.sim.model.mdp import action_pairs

    columns, sha, notes = fast
    combos = columns["combos"]
    if any(c.engagement is not None and c.engagement not in levels for c in combos):
        return None
    actions = action_pairs(settings)
    index = {(r, d): a for a, (r, d) in enumerate(actions)}
    rw = settings.rewards
    outcome_rewards = {1: rw.no_follow_up, 2: rw.relevant, 3: rw.irrelevant, 4: rw.none}
    c_action = np.array([index[(c.rate, c.difficulty)] for c in combos], dtype=np.int64)
    c_outcome = np.array([OUTCOME_INDEX[c.response] if c.followed_up else 1 for c in combos],
                         dtype=np.int64)
    c_reward = np.array([outcome_rewards[o].of(float(settings.difficulty_values[c.difficulty]))
                         for c, o in zip(combos, c_outcome, strict=True)])
    c_prop = np.array([math.nan if c.propensity is None else c.propensity for c in combos])
    c_level = np.array([levels.index(c.engagement) if c.engagement else -1 for c in combos],
                       dtype=np.int64)
    group, pos, combo = columns["group"], columns["position"], columns["combo"]
    n, t_ = int(group[-1]) + 1, int(pos.max()) + 1
    action, outcome, reward, propensity, level, mask = _blank(n, t_)
    action[group, pos], outcome[group, pos] = c_action[combo], c_outcome[combo]
    reward[group, pos], propensity[group, pos] = c_reward[combo], c_prop[combo]
    level[group, pos], mask[group, pos] = c_level[combo], True
    refs = tuple(dict.fromkeys(c.policy for c in combos if c.policy))
    starts = columns["starts"]
    names = tuple(f"{s}" + (f" of {p}" if p else "") for p, s in
                  zip(columns["person"][starts], columns["session"][starts], strict=True))
    rates = np.array([r for r, _ in actions])
    difficulty = np.array([DIFFICULTIES.index(d) for _, d in actions])
    logged = Logged(action, outcome != 1, outcome, reward, propensity, level, mask, rates,
                    difficulty, names)
    return LoggedFile(logged, refs, display, sha, [], notes)


# -- a policy file's distributions at the logged turns, vectorised over sessions


def policy_distributions(policy, logged: Logged, levels: tuple[str, ...]) -> np.ndarray:
    """(N, T, A) the policy file's distribution at each logged turn, as the runtime's tracker
    computes it (``pwdsim.policy.format.Policy.probabilities``): the belief kind's filter run
    over the logged actions and outcomes. ``EvaluationError`` where it needs an engagement
    the log does not record."""
    mixes = np.array([policy.mix(c) for c in range(len(policy.distributions))])  # (C, A)
    return mixes[policy_choices(policy, logged, levels)]


def policy_choices(policy, logged: Logged, levels) -> np.ndarray:
    """(N, T) the index of the policy's distinct choice at each logged turn."""
    n, t_ = logged.action.shape
    kind, table = policy.kind, policy.table
    if kind == "constant":
        return np.full((n, t_), int(table), dtype=np.int64)
    if kind == "last-outcome":
        lookup = np.array([table[o] for o in OUTCOME_NAMES])
        previous = np.zeros((n, t_), dtype=np.int64)
        previous[:, 1:] = logged.outcome[:, :-1]
        return lookup[previous]
    if kind in ("engagement", "turn-engagement"):
        missing = logged.mask & (logged.level < 0)
        if missing.any():
            i, t = np.argwhere(missing)[0]
            raise EvaluationError(
                f"policy {policy.id!r} acts on the engagement level, and session "
                f"{logged.session_name(i)} turn {t + 1} has none recorded ({int(missing.sum())} "
                "turns without one): such a policy can be evaluated only on a log that records "
                "engagement at every turn")
        level = np.where(logged.mask, logged.level, 0)
        by_level = [levels.index(lvl) for lvl in policy.levels]
        if kind == "engagement":
            lookup = np.array([table[policy.levels[by_level.index(e)]] for e in range(len(levels))])
            return lookup[level]
        lookup = np.array([[row[lvl] for lvl in levels] for row in table])  # (T', E)
        turn = np.minimum(np.arange(t_), len(lookup) - 1)
        return lookup[turn[None, :], level]
    return _belief_choices(policy, logged)


def _belief_choices(policy, logged: Logged) -> np.ndarray:
    """The belief kind: the filter (``kernel`` (E, A, 4, E)) run over every session at once,
    and at each turn the choice of the alpha-vector highest at the belief (the first among
    equals, as ``numpy.argmax``)."""
    f = policy.filter
    kernel = np.asarray(f.kernel)
    n, t_ = logged.action.shape
    b = np.broadcast_to(np.asarray(f.start, dtype=float), (n, len(f.start))).copy()
    out = np.zeros((n, t_), dtype=np.int64)
    for t in range(t_):
        k = min(t, len(f.alphas) - 1)
        alphas = np.asarray(f.alphas[k])
        out[:, t] = np.asarray(f.choices[k])[np.argmax(b @ alphas.T, axis=1)]
        step = kernel[:, logged.action[:, t], logged.outcome[:, t] - 1, :]  # (E, N, E2)
        joint = np.einsum("ne,nef->nf", b, np.moveaxis(step, 0, 1))
        total = joint.sum(axis=1, keepdims=True)
        b = np.where(total > 0, joint / np.where(total > 0, total, 1.0), b)
    return out


def future_table(policy, model: OfflineModel) -> np.ndarray:
    """(T, S, A) the policy over the model's true states, for the model's values in DR: exact
    for every kind but belief, which a table over true states cannot express; for it the
    stand-in is its choice at the belief that is sure of the true level (DR stays unbiased
    with any stand-in; only its variance suffers)."""
    from pwdsim.offline.model import N_OUTCOMES
    from pwdsim.offline.policies import state_table

    n_s = model.n_states
    mixes = np.array([policy.mix(c) for c in range(len(policy.distributions))])
    if policy.kind == "belief":
        f = policy.filter
        out = np.empty((model.turns, n_s, model.n_actions))
        for t in range(model.turns):
            k = min(t, len(f.alphas) - 1)
            alphas = np.asarray(f.alphas[k])
            sure = np.eye(len(model.levels))
            choice = np.asarray(f.choices[k])[np.argmax(sure @ alphas.T, axis=1)]
            out[t] = mixes[choice[np.arange(n_s) // N_OUTCOMES]]
        return out
    return state_table(table_policy(policy, model), model)


def table_policy(policy, model: OfflineModel) -> TablePolicy:
    """A policy file of any kind but belief as a ``TablePolicy`` on the model's levels."""
    mixes = np.array([policy.mix(c) for c in range(len(policy.distributions))])
    kind, table = policy.kind, policy.table
    if kind == "constant":
        return TablePolicy("outcome", np.broadcast_to(mixes[int(table)], (1, 5, len(mixes[0]))),
                           policy.id)
    if kind == "last-outcome":
        return TablePolicy("outcome", mixes[[table[o] for o in OUTCOME_NAMES]][None], policy.id)
    if kind == "engagement":
        return TablePolicy("engagement", mixes[[table[lvl] for lvl in model.levels]][None],
                           policy.id)
    if kind == "turn-engagement":
        return TablePolicy("engagement",
                           np.stack([mixes[[row[lvl] for lvl in model.levels]] for row in table]),
                           policy.id)
    raise EvaluationError(f"policy {policy.id!r} ({kind}) has no table over observations")


# -- evaluate: the library call behind `pwdsim evaluate`


@dataclass
class LogEvaluation:
    """``evaluation`` and what it was made of: the ``log``'s name, the candidate's and the
    logging policy's ids (``logging`` None when its file was not found), the ``model``
    described in words (or None), and ``notes`` for the reader."""

    evaluation: Evaluation
    log: str
    candidate: str
    logging: str | None
    model: str | None
    notes: list[str] = field(default_factory=list)


def settings_for(policy, settings=None):
    """The settings whose action set is the policy file's (its rates and difficulties)."""
    from pwdsim.sim.settings import Settings

    rates = tuple(dict.fromkeys(r for r, _ in policy.actions))
    difficulties = tuple(dict.fromkeys(d for _, d in policy.actions))
    base = settings or Settings()
    return base.model_copy(update={"rates": rates, "difficulties": difficulties})


def find_logging_policy(log: LoggedFile, given=None):
    """The logging policy's file: ``given``, or ``ID.policy.json`` beside the log; checked
    against the log's ``policy`` column (same id and sha256). None when the log names no
    policy or its file is not beside it."""
    from pwdsim.policy.format import load_policy

    if given is not None:
        policy = load_policy(given)
        if log.refs and policy.ref not in log.refs:
            raise EvaluationError(f"{given}: this file ({policy.ref}) is not the policy the log "
                                  f"{log.display} was written under ({', '.join(log.refs)})")
        return policy
    if len(log.refs) != 1:
        return None
    ident = log.refs[0].split("@", 1)[0]
    beside = Path(log.display).parent / f"{ident}.policy.json"
    if not beside.is_file():
        return None
    policy = load_policy(beside)
    return policy if policy.ref == log.refs[0] else None


def evaluate_log(log_path, policy_path, *, model=None, delta: float = 0.05,
                 logged_policy=None, settings=None, bootstrap: int = 0,
                 seed: int = 0) -> LogEvaluation:
    """Evaluate the policy file ``policy_path`` on the log ``log_path``. ``model``: None (no
    model: importance sampling only), ``"fit"`` (fitted from the log, cross-fitted) or a
    profile (a path or a built-in name) for the doubly robust estimates; ``logged_policy``
    the logging policy's file (else looked for beside the log); ``bootstrap`` resamples
    drawn from ``seed`` for the bootstrap's bounds beside the others."""
    from pwdsim.policy.format import load_policy

    candidate = load_policy(policy_path)
    settings = settings_for(candidate, settings)
    lf = read_logged(log_path, settings, candidate.levels)
    logged = lf.logged
    notes = list(lf.notes)
    if len(lf.refs) > 1:
        raise EvaluationError(f"{lf.display}: the log was written under {len(lf.refs)} policies "
                              f"({', '.join(lf.refs)}); evaluate each policy's sessions apart")
    logging = find_logging_policy(lf, logged_policy)
    if logging is not None and tuple(logging.actions) != tuple(candidate.actions):
        raise EvaluationError(f"the candidate {candidate.id!r} and the logging policy "
                              f"{logging.id!r} have different action sets")
    pi = policy_distributions(candidate, logged, candidate.levels)
    mu = None if logging is None else policy_distributions(logging, logged, candidate.levels)
    if logging is None:
        notes.append("the logging policy's file was not found (give --logged FILE): its "
                     "propensities alone allow only plain importance sampling, with no "
                     "pooling across rates and no check of the candidate's support")
    elif np.isfinite(logged.propensity).any():
        seen = logged.mask & np.isfinite(logged.propensity)
        taken = np.take_along_axis(mu, logged.action[..., None], axis=-1)[..., 0]
        if not np.allclose(taken[seen], logged.propensity[seen], rtol=0, atol=1e-6):
            i, t = np.argwhere(seen & ~np.isclose(taken, logged.propensity, atol=1e-6))[0]
            raise EvaluationError(
                f"{lf.display}: session {logged.session_name(i)} turn {t + 1}: the logged "
                f"propensity {logged.propensity[i, t]:.6g} is not the logging policy's "
                f"{taken[i, t]:.6g}; the log was not written by {logging.id!r} as it is now")
    gamma = float(settings.gamma)
    r_lo, r_hi = _reward_range(settings)
    names = [candidate.action_label(a) for a in range(candidate.n_actions)]
    if bootstrap < 0:
        raise EvaluationError(f"--bootstrap must be at least 0, not {bootstrap}")
    kwargs = dict(mu=mu, reward_range=(r_lo, r_hi), gamma=gamma, delta=delta,
                  candidate=candidate.id, action_names=names, bootstrap=bootstrap,
                  rng=np.random.default_rng(seed))
    described = None
    if model is not None:
        described, extra = _model_values(model, lf, candidate, logging, pi, mu, settings)
        kwargs.update(extra)
    evaluation = evaluate_arrays(logged, pi, **kwargs)
    return LogEvaluation(evaluation, lf.display, candidate.id,
                         None if logging is None else logging.id, described,
                         notes + evaluation.notes)


def _reward_range(settings) -> tuple[float, float]:
    rw = settings.rewards
    values = [o.of(float(settings.difficulty_values[d])) for d in settings.difficulties
              for o in (rw.no_follow_up, rw.relevant, rw.irrelevant, rw.none)]
    return min(values), max(values)


def _model_values(model, lf: LoggedFile, candidate, logging, pi, mu, settings):
    """The model's values at the logged turns (and how the bound uses them), and the model
    described in words."""
    from pwdsim.offline.refit import cross_fitted, split_fitted
    from pwdsim.offline.values import logged_model_values, one_step_widths

    logged = lf.logged
    one_step = logged.turns == 1 and bool(logged.mask.all())

    def values(m: OfflineModel, part: Logged, pi_, mu_):
        q, v = logged_model_values(m, future_table(candidate, m), part, pi_)
        if logging is None:  # the logging policy's own DR is then its observed return
            zeros = np.zeros_like(q)
            return q, v, zeros, zeros
        q_mu, v_mu = logged_model_values(m, future_table(logging, m), part, mu_)
        return q, v, q_mu, v_mu

    def widths(m: OfflineModel):
        if not one_step or logging is None:
            return None
        def dist(which, every):
            return policy_distributions(candidate if which == "pi" else logging, every,
                                        candidate.levels)
        return one_step_widths(m, future_table(candidate, m), future_table(logging, m), dist)

    if model != "fit":
        from pwdsim.profiles.check import load_profile

        profile = load_profile(model)
        m = offline_model(profile, settings)
        _check_model(m, logged, candidate, one_step, str(model))
        w = widths(m)
        return (f"the profile {profile.name}",
                {"model_values": values(m, logged, pi, mu),
                 "dr_widths": None if w is None else [w]})
    if (logged.mask & (logged.level < 0)).any():
        raise EvaluationError(
            "--model fit needs the engagement recorded at every turn (the fit counts responses "
            "per level); this log has turns without it: give --model PROFILE, or leave --model "
            "out for importance sampling alone")
    labels, models = cross_fitted(logged, candidate.levels, settings)
    arrays = [np.zeros(logged.action.shape) for _ in range(4)]
    for k, m in enumerate(models):
        idx = labels == k
        mu_k = None if mu is None else mu[idx]
        for a, x in zip(arrays, values(m, logged.subset(idx), pi[idx], mu_k), strict=True):
            a[idx] = x
    used, m = split_fitted(logged, candidate.levels, settings)
    bound = (used, values(m, logged.subset(used), pi[used], None if mu is None else mu[used]),
             widths(m))
    return ("fitted from the log (cross-fitted in 2 folds; the bound's model from a fifth of "
            "the sessions, the bound over the rest)",
            {"model_values": tuple(arrays), "folds": labels, "bound_values": bound})


def _check_model(m: OfflineModel, logged: Logged, candidate, one_step: bool, name: str) -> None:
    if tuple(m.levels) != tuple(candidate.levels):
        raise EvaluationError(f"--model {name}: its levels ({', '.join(m.levels)}) are not the "
                              f"policy's ({', '.join(candidate.levels)})")
    if one_step != m.one_step:
        what = "one-step exchanges" if one_step else "sessions of several turns"
        kind = "a single exchange" if m.one_step else "sessions"
        raise EvaluationError(f"--model {name}: the log holds {what}, the profile describes "
                              f"{kind}; give a profile of the same kind")
