"""The belief robot as a learner: it knows the profile's numbers (a reference, not a learner).

Assumes: the session model of the profile (its first session's responses and dynamics), that
engagement is hidden and that it sees each turn's outcome (``observe: outcome``). It learns
nothing: it is the yardstick of what a blind robot can do, run by the same kernel as the
learners, so that ``train`` and ``compare`` put it beside them.

Behaviour: at a session's first turn (observation Q) its belief is the start distribution;
after each outcome it applies Bayes' rule (``pwdsim.sim.model.pomdp.update``, compiled here), and at
turn ``t`` it plays the action of the lower bound's alpha-vector of turn ``t`` that is best at
its belief (``BeliefSolution.action``: ``argmax_i alpha_i . b``, the lowest index of ties).
Its expected session return is at least the solver's ``lower`` value (re-choosing the best
vector at the actual belief each turn is never worse than following one vector's plan).
No random draws.

Memory: ``q[0, a]`` the exact value at the start belief of asking ``a`` first and then
following the policy (so the reported action is the policy's first question and ``max q[0]``
its value); the other rows 0. ``stats`` is one flat block (any shape; read through
``stats.reshape(-1)``): the turn, the POMDP's kernel ``(E, A, O, E)``, its start belief
``(E,)``, the current belief ``(E,)``, each turn's number of alpha-vectors ``(T,)``, the
vectors ``(T, N, E)`` (N the most of any turn, padded) and their first actions ``(T, N)``.
With progression (a person who declines) it knows the first session's model only.

With every-turn sensors (``observe: readings``, ``pwdsim.sim.model.readings``) it also knows
the sensors' rows: it sees ``o * R + r`` (the last outcome and the turn's joint reading, R
of them), the first turn's reading splits the start belief (``b(e) every[e, r]``,
normalised), each later one comes with the outcome, filtered through the kernel with the
readings ``(E, A, 4R, E)`` (``Sensing.observed``: the observation index ``o * R + r - R``),
and it plays the certified solver's policy with the readings
(``pwdsim.sim.exact.sensing.readings_solution``, each turn's first layer), whose value, the
costs paid, is its ``lower``. ``every`` (E, R) is then kept after the actions; without
sensors R = 1 and nothing changes. With ``observe: outcome`` on such a profile (the readings
drawn and paid for, not seen) it is the blind robot of the profile without the sensors.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.jit import njit

#: A session model's learner: ``params`` and ``memory`` are given the ``SessionModel``.
SESSIONS = True

#: Index of the turn counter in the flat memory.
TURN = 0


class Params(NamedTuple):
    """Sizes and offsets of the flat memory: E levels, A actions, O outcomes, T turns, N the
    alpha-vectors of the fullest turn."""

    n_levels: int
    n_actions: int
    n_outcomes: int
    n_turns: int
    n_alphas: int
    kernel: int
    start: int
    belief: int
    counts: int
    alphas: int
    actions: int
    n_readings: int
    every: int


def check_session(name: str, settings, model):
    """``SettingsError`` unless ``model`` is a session model whose learner sees the outcome."""
    from pwdsim.sim.model.session import SessionModel

    if not isinstance(model, SessionModel):
        raise SettingsError(f"{name} tracks an engagement that changes within a session; this "
                            "profile has no dynamics (the paper's single exchange). Use a "
                            "profile with sessions, e.g. moderate-sessions (docs/hidden.md)")
    from pwdsim.sim.model.readings import IGNORED, READINGS

    if model.observation not in ("outcome", READINGS, IGNORED):
        raise SettingsError(f"{name} infers the engagement from what it hears: train it with "
                            "observe: outcome, not engagement (docs/hidden.md)")


def solved(session):
    """The POMDP of ``session``'s first session and its certified solution (cached by
    ``pwdsim.sim.exact.oracle.hidden_solution``); with every-turn readings seen, the POMDP
    whose observation is the outcome and the next reading and the solution with them
    (``pwdsim.sim.exact.sensing.observed_belief``, cached by ``readings_solution``); with
    readings not seen, those of the session without them."""
    from pwdsim.sim.exact.oracle import hidden_solution

    sensed = getattr(session, "sensed", None)
    if sensed is None:
        return hidden_solution(session)
    if not sensed.see:
        return hidden_solution(sensed.base)
    from pwdsim.sim.exact.sensing import observed_belief, readings_solution

    return observed_belief(*readings_solution(session))


def reading_rows(session) -> np.ndarray:
    """(E, R): the joint every-turn reading's rows the learner sees; (E, 1) ones without."""
    sensed = getattr(session, "sensed", None)
    if sensed is None or not sensed.see:
        return np.ones((len(session.levels), 1))
    return np.asarray(sensed.every, dtype=np.float64)


def params(settings, model=None) -> Params:
    """The sizes of ``model``'s (a ``SessionModel``) POMDP and of its solution."""
    check_session("belief", settings, model)
    pomdp, solution = solved(model)
    e, a, o, _ = pomdp.kernel.shape
    t = pomdp.horizon
    n = max(len(x) for x in solution.alphas)
    offsets = np.cumsum([1, e * a * o * e, e, e, t, t * n * e, t * n])
    r = reading_rows(model).shape[1]
    return Params(e, a, o, t, n, *(int(x) for x in offsets[:-1]), r, int(offsets[-1]))


def memory(params: Params, model) -> tuple[np.ndarray, np.ndarray]:
    """``q`` (O, A) and ``stats`` (O, A, k) as the module says (O = 5, or 5R with readings:
    ``q[r]`` the values at the start belief after the first reading r, less the readings'
    costs)."""
    pomdp, solution = solved(model)
    p = params
    every = reading_rows(model)
    size = p.actions + p.n_turns * p.n_alphas + (every.size if p.n_readings > 1 else 0)
    n_obs, n_a = model.n_observations, model.n_actions
    per_row = -(-size // (n_obs * n_a))
    flat = np.zeros(n_obs * n_a * per_row)
    flat[p.kernel:p.start] = pomdp.kernel.ravel()
    flat[p.start:p.belief] = pomdp.start
    flat[p.belief:p.counts] = pomdp.start
    for t, (vectors, first) in enumerate(zip(solution.alphas, solution.alpha_actions, strict=True)):
        flat[p.counts + t] = len(vectors)
        block = p.alphas + t * p.n_alphas * p.n_levels
        flat[block:block + vectors.size] = vectors.ravel()
        flat[p.actions + t * p.n_alphas:p.actions + t * p.n_alphas + len(first)] = first
    q = np.zeros((n_obs, n_a))
    if p.n_readings > 1:
        flat[p.every:p.every + every.size] = every.ravel()
        sensed = model.sensed
        paid = sensed.cost * sum(pomdp.gamma ** k for k in range(pomdp.horizon))
        for r in range(p.n_readings):
            split = pomdp.start * every[:, r]
            if split.sum() > 0:
                q[r] = start_values(pomdp, solution, split / split.sum()) - paid
    else:
        q[0] = start_values(pomdp, solution)
        if getattr(model, "sensed", None) is not None:  # readings drawn and paid, not seen
            q[0] -= model.sensed.cost * sum(pomdp.gamma ** k for k in range(pomdp.horizon))
    return q, flat.reshape(n_obs, n_a, per_row)


def start_values(pomdp, solution, belief=None) -> np.ndarray:
    """(A,): the exact value at the start belief (or ``belief`` (E,)) of each first action
    followed by the solution's policy from turn 1 on:
    ``b.R[:, a] + gamma sum_o max_i b.K[:, a, o, :].alpha_i``."""
    b = pomdp.start if belief is None else belief
    values = b @ pomdp.reward
    if pomdp.horizon > 1:
        joint = np.einsum("e,eaof->aof", b, pomdp.kernel)  # (A, O, E): P(o, e') unnormalised
        values = values + pomdp.gamma * (joint @ solution.alphas[1].T).max(axis=2).sum(axis=1)
    return values


@njit(cache=True, inline="always")
def filter_belief(flat, kernel, belief, n_levels, n_actions, n_outcomes, a, o):
    """Bayes' rule in place: ``b'(f) = sum_e b(e) K[e, a, o, f] / P(o | b, a)``, the belief
    ``flat[belief:belief + E]`` unchanged when that probability is 0. ``K`` is the flat
    kernel ``(E, A, O, E)`` at ``flat[kernel:]``."""
    e_n = n_levels
    total = 0.0
    new = np.zeros(e_n)
    for e in range(e_n):
        be = flat[belief + e]
        if be != 0.0:
            row = kernel + ((e * n_actions + a) * n_outcomes + o) * e_n
            for f in range(e_n):
                new[f] += be * flat[row + f]
    for f in range(e_n):
        total += new[f]
    if total > 0.0:
        for f in range(e_n):
            flat[belief + f] = new[f] / total


@njit(cache=True, inline="always")
def best_alpha_action(flat, belief, alphas, actions, count, n_levels):
    """The first action of the vector among ``count`` (``flat[alphas:]`` (count, E), their
    actions at ``flat[actions:]``) best at the belief ``flat[belief:]``; lowest index of ties."""
    best = -np.inf
    choice = 0
    for i in range(count):
        v = 0.0
        for e in range(n_levels):
            v += flat[alphas + i * n_levels + e] * flat[belief + e]
        if v > best:
            best = v
            choice = i
    return int(flat[actions + choice])


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """The policy's action at the current turn and belief; observation ``s == 0`` (Q) starts
    a session (``s < R`` with readings: Q and the first reading s). ``q``: (O, A), ``stats``:
    the flat memory."""
    p = params
    flat = stats.reshape(stats.size)
    if s < p.n_readings:  # a session's first turn (observation Q, with reading s)
        flat[TURN] = 0.0
        for e in range(p.n_levels):
            flat[p.belief + e] = flat[p.start + e]
        if p.n_readings > 1:
            read_start(flat, p, s)
    t = min(int(flat[TURN]), p.n_turns - 1)
    return best_alpha_action(flat, p.belief, p.alphas + t * p.n_alphas * p.n_levels,
                             p.actions + t * p.n_alphas, int(flat[p.counts + t]), p.n_levels)


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """Bayes' rule on outcome ``s2`` (1..4: NF, RR, IR, NR; with readings ``o * R + r``, the
    outcome and the next reading), the next turn; returns 0 (it learns nothing)."""
    p = params
    flat = stats.reshape(stats.size)
    filter_belief(flat, p.kernel, p.belief, p.n_levels, p.n_actions, p.n_outcomes, a,
                  s2 - p.n_readings)
    flat[TURN] += 1.0
    if done:
        flat[TURN] = 0.0
        for e in range(p.n_levels):
            flat[p.belief + e] = flat[p.start + e]
    return 0.0


@njit(cache=True, inline="always")
def read_start(flat, p, r):
    """The first turn's reading ``r``: the belief times ``every[:, r]``, normalised
    (unchanged when that is 0)."""
    total = 0.0
    for e in range(p.n_levels):
        total += flat[p.belief + e] * flat[p.every + e * p.n_readings + r]
    if total > 0.0:
        for e in range(p.n_levels):
            flat[p.belief + e] = flat[p.belief + e] * flat[p.every + e * p.n_readings + r] / total


def robot(params: Params, q, stats, session):
    """The robot this learner is (``pwdsim.sim.exact.belief.BeliefRobot``; with readings seen,
    ``pwdsim.sim.exact.sensing.ReadingRobot``), for ``pwdsim session``, and its expected
    session return, the solver's value (the readings' costs paid)."""
    from pwdsim.sim.exact.belief import BeliefRobot

    sensed = getattr(session, "sensed", None)
    if sensed is not None and sensed.see:
        from pwdsim.sim.exact.sensing import ReadingRobot, readings_solution

        sensing, solution = readings_solution(session)
        return ReadingRobot.from_solution(sensing, solution), solution.lower
    pomdp, solution = solved(session)
    paid = 0.0 if sensed is None else sensed.cost * sum(
        pomdp.gamma ** k for k in range(pomdp.horizon))
    return BeliefRobot(pomdp, solution), solution.lower - paid
