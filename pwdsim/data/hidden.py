"""The fit when engagement is not annotated (or only in part): EM over the hidden level.

Model
    Each session's engagement is a hidden Markov chain over the levels: the first turn's level
    drawn from ``start`` (a one-step log: a mixture with these weights), each turn's response
    from the level's row of the profile (a turn without a follow-up tells nothing of the
    level: the robot's draw does not depend on it), the next level from the dynamics row of
    (level, outcome, difficulty asked): ``no_follow_up`` pooled over difficulties, each
    response row by difficulty, as ``pwdsim.data.fit.fit_dynamics`` writes them. An annotated
    turn fixes its level. A sensor's reading (a log's sensor column, with its rows given:
    ``fit --sensors PROFILE``) is evidence of the level: the turn's emission is multiplied by
    the reading's probability at each level, independently for each sensor given the level,
    as the sensors' semantics say (docs/sensing.md); a blank reading tells nothing. A
    sensor's rows not given (``fit --estimate-sensors NAMES``) are parameters of the same EM:
    the E-step's level posteriors give each (level, reading) pair's expected count, the M-step
    their posterior mean under a Dirichlet prior of ``prior`` per reading (the same prior as
    the responses': Jeffreys' by default), as for the dynamics rows. Such rows are estimable
    only when the levels are named by something other than the responses: some annotated
    turns (each fixes its level, so its reading counts as in a fully annotated log) or
    another sensor's rows given; ``pwdsim.data.fitted`` refuses the fit otherwise.
EM
    The E-step is the forward-backward pass (scaled), vectorised over the sessions of each
    length; it gives the expected counts of each (level, difficulty, response), start level
    and transition. The M-step is the fit of annotated counts, on the expected counts: the
    order-restricted maximum for the responses (``pwdsim.data.fit.restricted_mle``, so every
    iterate keeps the paper's rules), posterior means for the rest, with the same prior. Each
    step maximises the expected complete-data objective, so the prior-smoothed likelihood
    never falls (tested). It stops when an iteration gains less than ``TOLERANCE`` (relative)
    or after ``MAX_ITERATIONS``.
Identifiability
    Without annotation a mixture's levels are not identified by the data alone: the same
    distribution of responses arises from many profiles (for one-step logs, 18 numbers and 2
    weights explain 6 observed proportions per difficulty). The engagement-order rule fixes
    the labels (the level that answers most is ``high``); the rest comes from the start point
    (each level's no-response rate spread around the pooled one, ``SPREAD``) and, in session
    logs, from the way engagement persists from turn to turn, which is what makes the levels
    estimable at all. The numbers are a local maximum: treat them as a hypothesis, annotate
    some turns where you can (each annotated turn anchors its level), and read the intervals
    as too narrow: they take the expected counts as if observed.
Memory
    The sessions are held as three int8 arrays (3 bytes a turn): EM passes over them many
    times; the annotated fit reads a log once, in a stream.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from pwdsim.data.logs import LogRow
from pwdsim.profiles.sessions import ROWS
from pwdsim.vocab import DIFFICULTIES, ENGAGEMENT_LEVELS

#: EM stops when an iteration raises the objective by less than this, relative...
TOLERANCE = 1e-7
#: ...or after this many iterations.
MAX_ITERATIONS = 500
#: The start point: level z's no-response rate is the pooled one times ``SPREAD[z]``.
SPREAD = (0.6, 1.0, 1.4)
#: The start point of the dynamics: stay with this probability, else move evenly.
STAY = 0.8

_LEVEL = {lvl: i for i, lvl in enumerate(ENGAGEMENT_LEVELS)}
_DIFF = {d: i for i, d in enumerate(DIFFICULTIES)}
_ROW = {None: 0, "relevant": 1, "irrelevant": 2, "none": 3}


@dataclass
class Turns:
    """A log's sessions as arrays, grouped by length T: ``groups[T] = (difficulty, outcome,
    level)``, each (S, T) int8; outcome 0 no follow-up, 1-3 relevant, irrelevant, none (the
    dynamics rows' order); level the annotated level's index in ``ENGAGEMENT_LEVELS``, -1
    when blank; ``readings[T]`` (S, T, m) int8 each sensor's reading (an index in
    ``ENGAGEMENT_LEVELS``, -1 when blank), None without sensor columns."""

    groups: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]]
    readings: dict[int, np.ndarray] | None = None

    @property
    def annotated(self) -> tuple[str, ...]:
        seen = set()
        for _, _, level in self.groups.values():
            seen |= {int(x) for x in np.unique(level) if x >= 0}
        return tuple(lvl for i, lvl in enumerate(ENGAGEMENT_LEVELS) if i in seen)


def turns_of(rows: Iterable[LogRow]) -> Turns:
    """The ``Turns`` of ``rows`` (a session's rows together, in order), with their sensor
    readings when the rows have some."""
    sessions: dict[int, list[list[tuple[int, ...]]]] = {}
    current: list[tuple[int, ...]] = []
    key = None
    m = None
    for row in rows:
        if (row.person, row.session) != key:
            if current:
                sessions.setdefault(len(current), []).append(current)
            current, key = [], (row.person, row.session)
        m = len(row.readings)
        current.append((_DIFF[row.difficulty], _ROW[row.response],
                        -1 if row.engagement is None else _LEVEL[row.engagement],
                        *(-1 if r is None else _LEVEL[r] for r in row.readings)))
    if current:
        sessions.setdefault(len(current), []).append(current)
    groups, readings = {}, {}
    for t, found in sessions.items():
        a = np.array(found, dtype=np.int8)  # (S, T, 3 + m)
        groups[t] = (a[..., 0], a[..., 1], a[..., 2])
        readings[t] = a[..., 3:]
    return Turns(groups, readings if m else None)


@dataclass
class HiddenFit:
    """EM's result over L levels: ``responses`` (L, 3, 3) expected counts, ``start`` (L,),
    ``transitions`` (L, 4, 3, L) expected counts; ``p`` (L, 3, 3) the fitted responses,
    ``pi`` (L,) the start, ``dynamics`` (L, 4, 3, L) the fitted rows; ``objective`` per
    iteration (the prior-smoothed log likelihood); ``converged``; with m sensors,
    ``readings`` (m, L, L) the expected counts of (level, reading) and ``sensor_rows``
    (m, L, L) the rows used (given, or estimated where ``estimated`` (m,) says so)."""

    levels: tuple[str, ...]
    responses: np.ndarray
    start: np.ndarray
    transitions: np.ndarray
    p: np.ndarray
    pi: np.ndarray
    dynamics: np.ndarray
    objective: list[float]
    converged: bool
    readings: np.ndarray | None = None
    sensor_rows: np.ndarray | None = None
    estimated: np.ndarray | None = None


def _initial(turns: Turns, n_levels: int):
    pooled = np.full((3, 3), 0.5)
    for d, o, _ in turns.groups.values():
        asked = o > 0
        np.add.at(pooled, (d[asked], o[asked] - 1), 1.0)
    pooled /= pooled.sum(axis=1, keepdims=True)
    spread = np.linspace(SPREAD[0], SPREAD[-1], n_levels) if n_levels > 1 else np.ones(1)
    none = np.clip(pooled[None, :, 2] * spread[:, None], 0.02, 0.95)
    answered = pooled[:, :2] / pooled[:, :2].sum(axis=1, keepdims=True)
    p = np.concatenate([(1 - none)[..., None] * answered[None], none[..., None]], axis=-1)
    pi = np.full(n_levels, 1 / n_levels)
    move = (1 - STAY) / (n_levels - 1) if n_levels > 1 else 0.0
    stay = np.eye(n_levels) * STAY + (1 - np.eye(n_levels)) * move
    if n_levels == 1:
        stay = np.ones((1, 1))
    dyn = np.broadcast_to(stay[:, None, None, :], (n_levels, len(ROWS), 3, n_levels)).copy()
    return p, pi, dyn


def _e_step(turns: Turns, levels_index: np.ndarray, p, pi, dyn, sensor_rows=None):
    """Expected counts and the log likelihood of the data under (p, pi, dyn); with
    ``sensor_rows`` (m, L, L), the readings' likelihoods too (rows and readings in the
    fitted levels' order), and the expected counts (m, L, L) of each sensor's (level,
    reading) pairs (None without sensors)."""
    n_l = len(levels_index)
    lookup = np.full(len(ENGAGEMENT_LEVELS), -1)
    lookup[levels_index] = np.arange(n_l)
    responses = np.zeros((n_l, 3, 3))
    start = np.zeros(n_l)
    transitions = np.zeros((n_l, len(ROWS), 3, n_l))
    readings = None if sensor_rows is None else np.zeros(sensor_rows.shape)
    loglik = 0.0
    for length, (d, o, a) in turns.groups.items():
        s, t_len = d.shape
        # emission (S, T, L): the response's probability, 1 without a follow-up; an
        # annotated turn keeps its level only.
        emit = np.where((o > 0)[..., None],
                        p[:, d, np.maximum(o, 1) - 1].transpose(1, 2, 0), 1.0)
        known = a >= 0
        mask = np.ones((s, t_len, n_l))
        mask[known] = 0.0
        rows_known = np.nonzero(known)
        mask[rows_known[0], rows_known[1], lookup[a[known]]] = 1.0
        emit = emit * mask
        if sensor_rows is not None:
            emit = emit * _reading_likelihood(turns.readings[length], lookup, sensor_rows)
        alpha = np.empty((s, t_len, n_l))
        scale = np.empty((s, t_len))
        step = pi[None] * emit[:, 0]
        for t in range(t_len):
            if t > 0:
                move = dyn[:, o[:, t - 1], d[:, t - 1], :].transpose(1, 0, 2)  # (S, L, L)
                step = np.einsum("sz,szw->sw", alpha[:, t - 1], move) * emit[:, t]
            scale[:, t] = step.sum(axis=1)
            alpha[:, t] = step / scale[:, t, None]
        loglik += float(np.log(scale).sum())
        beta = np.ones((s, n_l))
        for t in range(t_len - 1, -1, -1):
            gamma = alpha[:, t] * beta
            asked = o[:, t] > 0
            np.add.at(responses, (slice(None), d[asked, t], o[asked, t] - 1), gamma[asked].T)
            if readings is not None:
                for j in range(readings.shape[0]):
                    r = turns.readings[length][:, t, j]
                    read = r >= 0
                    np.add.at(readings[j], (slice(None), lookup[r[read]]), gamma[read].T)
            if t == 0:
                start += gamma.sum(axis=0)
                break
            move = dyn[:, o[:, t - 1], d[:, t - 1], :].transpose(1, 0, 2)
            after = emit[:, t] * beta / scale[:, t, None]  # (S, L)
            xi = alpha[:, t - 1, :, None] * move * after[:, None, :]  # (S, L, L)
            np.add.at(transitions, (slice(None), o[:, t - 1], d[:, t - 1]),
                      xi.transpose(1, 0, 2))
            beta = np.einsum("szw,sw->sz", move, after)
    return responses, start, transitions, loglik, readings


def _reading_likelihood(readings: np.ndarray, lookup: np.ndarray,
                        sensor_rows: np.ndarray) -> np.ndarray:
    """(S, T, L): the product over sensors of each turn's reading's probability at each level
    (1 for a blank reading). ``readings`` (S, T, m) indices in ``ENGAGEMENT_LEVELS``."""
    s, t_len, m = readings.shape
    out = np.ones((s, t_len, sensor_rows.shape[1]))
    for j in range(m):
        r = readings[..., j]
        read = r >= 0
        idx = lookup[np.where(read, r, 0)]
        if (read & (idx < 0)).any():
            raise ValueError("a reading of a level the fit does not have")
        like = sensor_rows[j][:, np.maximum(idx, 0)].transpose(1, 2, 0)  # (S, T, L)
        out *= np.where(read[..., None], like, 1.0)
    return out


def _m_step(responses, start, transitions, prior, sessions: bool):
    from pwdsim.data.fit import constraints, restricted_mle

    n_l = len(start)
    p = restricted_mle(responses.reshape(-1, 3) + prior, constraints(n_l)).reshape(n_l, 3, 3)
    pi = (start + prior) / (start + prior).sum()
    t = transitions.copy()
    t[:, 0] = t[:, 0].sum(axis=1, keepdims=True)  # no_follow_up: one row for all difficulties
    dyn = (t + prior) / (t + prior).sum(axis=-1, keepdims=True) if sessions else t * 0 + 1 / n_l
    return p, pi, dyn


def _objective(loglik, p, pi, dyn, prior, sessions: bool, estimated_rows=None) -> float:
    """The log likelihood plus the log prior densities (Dirichlet pseudo-counts ``prior``
    on every response row, the start, each dynamics row as fitted, and each estimated
    sensor row, ``estimated_rows`` (k, L, L)), up to a constant."""
    value = loglik + prior * float(np.log(p).sum()) + prior * float(np.log(pi).sum())
    if sessions:
        value += prior * float(np.log(dyn[:, 1:]).sum() + np.log(dyn[:, 0, 0]).sum())
    if estimated_rows is not None and len(estimated_rows):
        value += prior * float(np.log(estimated_rows).sum())
    return value


def annotated_readings(turns: Turns, levels: tuple[str, ...]) -> np.ndarray:
    """(m, L, L): each sensor's count of (annotated level, reading) pairs over ``levels``,
    from the annotated turns with a reading (the counting estimate's counts)."""
    index = np.array([ENGAGEMENT_LEVELS.index(lvl) for lvl in levels])
    lookup = np.full(len(ENGAGEMENT_LEVELS), -1)
    lookup[index] = np.arange(len(levels))
    m = next(iter(turns.readings.values())).shape[-1]
    out = np.zeros((m, len(levels), len(levels)))
    for length, (_, _, a) in turns.groups.items():
        r = turns.readings[length]
        for j in range(m):
            both = (a >= 0) & (r[..., j] >= 0)
            np.add.at(out[j], (lookup[a[both]], lookup[r[..., j][both]]), 1.0)
    return out


def posterior_rows(counts: np.ndarray, prior: float) -> np.ndarray:
    """The posterior mean (..., L) of reading rows with ``counts`` (..., L) under a Dirichlet
    ``prior`` per reading (the M-step of an estimated sensor's rows)."""
    w = counts + prior
    return w / w.sum(axis=-1, keepdims=True)


def em(turns: Turns, levels: tuple[str, ...], prior: float,
       sensor_rows: np.ndarray | None = None,
       estimated: np.ndarray | None = None) -> HiddenFit:
    """The EM fit of ``turns`` over ``levels`` (most engaged first) with a Dirichlet ``prior``
    per response, per next level and per reading; ``sensor_rows`` (m, L, L): the rows of the
    sensors whose readings ``turns`` holds, over ``levels``, given; ``estimated`` (m,) bool:
    the sensors whose rows are estimated instead (their ``sensor_rows`` are ignored, and may
    be None when every sensor is estimated), started from the counting estimate of the
    annotated turns (``annotated_readings``). ``prior`` must be positive (a level never seen
    would otherwise have no numbers, and a reading row with a 0 could never leave it)."""
    index = np.array([ENGAGEMENT_LEVELS.index(lvl) for lvl in levels])
    sessions = any(t > 1 for t in turns.groups)
    p, pi, dyn = _initial(turns, len(levels))
    if estimated is not None and np.any(estimated):
        estimated = np.asarray(estimated, dtype=bool)
        start_rows = posterior_rows(annotated_readings(turns, levels), prior)
        sensor_rows = (start_rows if sensor_rows is None
                       else np.where(estimated[:, None, None], start_rows, sensor_rows))
    else:
        estimated = None if sensor_rows is None else np.zeros(len(sensor_rows), dtype=bool)
    objective: list[float] = []
    converged = False
    readings = None
    for _ in range(MAX_ITERATIONS):
        responses, start, transitions, loglik, readings = _e_step(turns, index, p, pi, dyn,
                                                                  sensor_rows)
        objective.append(_objective(loglik, p, pi, dyn, prior, sessions,
                                    None if estimated is None else sensor_rows[estimated]))
        if len(objective) > 1 and objective[-1] - objective[-2] < TOLERANCE * abs(objective[-1]):
            converged = True
            break
        p, pi, dyn = _m_step(responses, start, transitions, prior, sessions)
        if estimated is not None and estimated.any():
            sensor_rows = np.where(estimated[:, None, None], posterior_rows(readings, prior),
                                   sensor_rows)
    return HiddenFit(levels, responses, start, transitions, p, pi, dyn, objective, converged,
                     readings, sensor_rows, estimated)

