"""Shielded Q-learning: the paper's Q-learning inside a shield that keeps the low-turn limit.

Assumes: a session profile with ``safety.low_turns`` (docs/caregiver.md), learners seeing the
last outcome (``observe: outcome``). Behaviour: Q-learning's choice, replaced by the shield
when it could break the limit; update: Q-learning's. The learner is Q-learning over the last outcome, exactly
as ``q_learning`` (the same epsilon-greedy choice and update); the shield knows the person's
model (the profile's numbers, as the care team states them: the response tables, the
dynamics and the caregiver of the first session) and nothing else, and filters the hidden
engagement with it exactly (Bayes' rule after each outcome, as ``belief`` does).

The shield (a budget paced over the session). Let ``b_t`` be its belief over the level at
turn ``t`` (given the outcomes so far) and ``p_t(a) = sum_e b_t(e) P(turn t + 1 starts low |
e, a)``. It keeps a running charge ``C``: ``b_0(low)`` at a session's start, plus ``p_t(a_t)``
for each action played at turns ``0..T-2``. By the tower rule ``E[C] = sum_t P(turn t starts
low)``, the expected number of low turns, whatever the learner does. Let ``a_safe`` be the
action whose worst next-low probability over the levels, ``p_safe``, is least (the call, when
the profile has a caregiver), and ``beta = (L - b_0(low)) / (T - 1)`` the allowance a turn.
At turn ``t <= T - 2`` an action ``a`` is *allowed* when ``C + p_t(a) <= B_t = min(b_0(low) +
(t + 1) beta, L - (T - 2 - t) p_safe)``; the learner's action is played when allowed, else the
allowed action it values most (``q``; the lowest index of ties), ``a_safe`` being always
allowed: ``C <= B_{t-1}`` holds at every turn by induction (``p_t(a_safe) <= p_safe <= beta``
and ``B_t >= B_{t-1} + p_safe``), so ``C <= B_{T-2} <= L`` on every path at the end and **the
expected low turns of every session are at most L**, for any learner inside, from the first
episode on. Unspent allowance carries over to later turns; pacing it keeps the learner from
spending the whole budget in a session's first turns and then having to call at every turn
(``Params.allowance`` may be raised, up to ``L``, to leave only the reserve ``(T - 2 - t)
p_safe``: the guarantee holds for any allowance of at least ``p_safe``). It needs ``p_safe <= beta``, that is ``b_0(low) + (T - 1)
p_safe <= L`` (else ``params`` raises ``SettingsError``). The guarantee is exact for the model
the shield holds; a person who declines (``progression``) is shielded with the first
session's model.

Memory: ``q`` (O, A) Q-learning's values; ``stats`` one flat block (read through
``stats.reshape(-1)``): the turn, the charge, the POMDP kernel ``(E, A, O, E)``, the start
belief ``(E,)``, the belief ``(E,)``, and ``next_low`` (E, A) ``P(next turn low | e, a)``.
Draws: Q-learning's (one or two ``rng.random()`` a decision); the shield draws none.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.jit import njit
from pwdsim.sim.learners.belief import filter_belief
from pwdsim.sim.learners.tabular import epsilon_greedy, q_update, shaped_epsilon_greedy

#: A session model's learner: ``params`` and ``memory`` are given the ``SessionModel``.
SESSIONS = True

#: It can use a caregiver's suggestions (``select_advised``).
ADVICE = True

#: Indices of the turn counter and of the charge in the flat memory.
TURN, CHARGE = 0, 1


class Params(NamedTuple):
    """Q-learning's hyperparameters, the limit ``L``, the safe action and its worst next-low
    probability, sizes (E levels, A actions, O outcomes, T turns) and the flat memory's
    offsets."""

    epsilon: float
    alpha: float
    gamma: float
    limit: float
    allowance: float
    safe_action: int
    safe_low: float
    n_levels: int
    n_actions: int
    n_outcomes: int
    n_turns: int
    kernel: int
    start: int
    belief: int
    next_low: int
    size: int


def shield_tables(session):
    """The POMDP of ``session``'s first session, ``next_low`` (E, A) ``P(the next turn starts
    at the lowest level | level e, action a)``, the safe action (least worst-case next-low
    probability, lowest index of ties) and that probability."""
    from pwdsim.sim.model.pomdp import from_session

    pomdp = from_session(session, 0)
    next_low = pomdp.kernel[..., -1].sum(axis=2)  # (E, A): sum over outcomes
    worst = next_low.max(axis=0)
    safe = int(np.argmin(worst))
    return pomdp, next_low, safe, float(worst[safe])


def params(settings, model=None) -> Params:
    """The hyperparameters (Q-learning's, from the settings) and the shield's, from ``model``
    (a ``SessionModel`` whose profile has ``safety.low_turns``)."""
    from pwdsim.sim.learners.belief import check_session

    check_session("shielded", settings, model)
    limits = getattr(model, "limits", None) or {}
    if "low_turns" not in limits:
        raise SettingsError(f"shielded keeps a profile's limit on low turns, and profile "
                            f"{model.profile_name!r} has none: add 'safety: {{low_turns: N}}' "
                            "to it (docs/caregiver.md)")
    limit = float(limits["low_turns"])
    pomdp, next_low, safe, safe_low = shield_tables(model)
    e, a, o, _ = pomdp.kernel.shape
    t = pomdp.horizon
    least = float(pomdp.start[-1]) + (t - 1) * safe_low
    if least > limit:
        raise SettingsError(
            f"shielded cannot promise at most {limit:g} low turns on {model.profile_name!r}: "
            f"its safe action ({_action_text(model.actions[safe])}) still leaves "
            f"{least:.3f} in the worst case (the first turn's {pomdp.start[-1]:.3f} plus "
            f"{safe_low:.3f} a turn for {t - 1} turns); raise safety.low_turns to at least "
            f"{least:.3f}, or give the profile a caregiver")
    offsets = np.cumsum([2, e * a * o * e, e, e, e * a])
    allowance = (limit - float(pomdp.start[-1])) / max(t - 1, 1)
    return Params(float(settings.epsilon), float(settings.alpha), float(settings.gamma),
                  limit, allowance, safe, safe_low, e, a, o, t, *(int(x) for x in offsets))


def _action_text(action) -> str:
    from pwdsim.vocab import CALL_ACTION

    if tuple(action) == CALL_ACTION:
        return "calling the caregiver"
    rate, difficulty = action
    return f"[{rate}, {difficulty}]"


def memory(params: Params, model) -> tuple[np.ndarray, np.ndarray]:
    """``q`` (O, A) zeros and ``stats`` the flat memory, shaped (O, A, k)."""
    pomdp, next_low, _, _ = shield_tables(model)
    p = params
    n_obs, n_a = model.n_observations, model.n_actions
    per_row = -(-p.size // (n_obs * n_a))
    flat = np.zeros(n_obs * n_a * per_row)
    flat[p.kernel:p.start] = pomdp.kernel.ravel()
    flat[p.start:p.belief] = pomdp.start
    flat[p.belief:p.next_low] = pomdp.start
    flat[p.next_low:p.size] = next_low.ravel()
    return np.zeros((n_obs, n_a)), flat.reshape(n_obs, n_a, per_row)


@njit(cache=True, inline="always")
def _next_low(flat, p, a):
    """``p_t(a)``: the probability, at the current belief, that the next turn starts low."""
    v = 0.0
    for e in range(p.n_levels):
        v += flat[p.belief + e] * flat[p.next_low + e * p.n_actions + a]
    return v


@njit(cache=True, inline="always")
def shield(flat, p, q, o, a):
    """The action played when the learner, seeing ``o``, chooses ``a``: ``a`` if allowed,
    else the allowed action of highest ``q[o]`` (``q``: (O, A)), else the safe action; the
    charge grows by what the played action adds."""
    t = int(flat[TURN])
    if t >= p.n_turns - 1:  # the last turn: nothing after it is counted
        return a
    paced = flat[p.start + p.n_levels - 1] + (t + 1) * p.allowance
    budget = min(paced, p.limit - (p.n_turns - 2 - t) * p.safe_low) - flat[CHARGE]
    wanted = _next_low(flat, p, a)
    if wanted <= budget:
        flat[CHARGE] += wanted
        return a
    choice = p.safe_action
    cost = _next_low(flat, p, choice)
    best = -np.inf
    for b in range(p.n_actions):
        if q[o, b] > best:
            c = _next_low(flat, p, b)
            if c <= budget:
                best = q[o, b]
                choice = b
                cost = c
    flat[CHARGE] += cost
    return choice


@njit(cache=True, inline="always")
def _start(flat, p):
    flat[TURN] = 0.0
    for e in range(p.n_levels):
        flat[p.belief + e] = flat[p.start + e]
    flat[CHARGE] = flat[p.start + p.n_levels - 1]


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """Q-learning's epsilon-greedy action on the last outcome ``s``, through the shield;
    ``s == 0`` (Q) starts a session."""
    flat = stats.reshape(stats.size)
    if s == 0:
        _start(flat, params)
    return shield(flat, params, q, s, epsilon_greedy(q, s, params.epsilon, rng))


@njit(cache=True, inline="always")
def select_advised(q, stats, s, suggestion, consistency, params, rng):
    """The shaped choice (``pwdsim.sim.learners.tabular.shaped_epsilon_greedy``) through the
    shield."""
    flat = stats.reshape(stats.size)
    if s == 0:
        _start(flat, params)
    a = shaped_epsilon_greedy(q, s, params.epsilon, suggestion, consistency, rng)
    return shield(flat, params, q, s, a)


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """Q-learning's update of ``q`` on (s, a, r, s2); the shield's belief follows the
    outcome ``s2`` (1..O). Returns Q-learning's change."""
    p = params
    flat = stats.reshape(stats.size)
    filter_belief(flat, p.kernel, p.belief, p.n_levels, p.n_actions, p.n_outcomes, a, s2 - 1)
    flat[TURN] += 1.0
    return q_update(q, s, a, r, s2, done, p.alpha, p.gamma)


class ShieldedRobot:
    """The trained shielded learner as a robot, for ``pwdsim session``: Q-learning's greedy
    choice on the last outcome (``q`` (O, A), the lowest index of ties, no exploration)
    through the same shield, its belief and charge in a copy of the learner's memory. The
    interface of ``pwdsim.sim.exact.belief.BeliefRobot``: ``reset``, ``act``, ``observe``
    and ``belief`` (E,), the shield's belief over the level."""

    def __init__(self, params: Params, q: np.ndarray, stats: np.ndarray) -> None:
        self.params, self.q = params, np.ascontiguousarray(q, dtype=np.float64)
        self.flat = np.array(stats, dtype=np.float64).reshape(-1)
        self.reset()

    def reset(self) -> None:
        """A new session: the start belief, the first turn's charge, turn 0."""
        _start(self.flat, self.params)
        self.seen = 0  # Q: a session's start

    @property
    def belief(self) -> np.ndarray:
        p = self.params
        return self.flat[p.belief:p.belief + p.n_levels]

    @property
    def charge(self) -> float:
        """The expected low turns charged so far (the shield keeps it within the limit)."""
        return float(self.flat[CHARGE])

    def act(self, turn: int) -> int:
        """The action at ``turn`` (0-based): the greedy one, when the shield allows it."""
        wanted = int(np.argmax(self.q[self.seen]))
        return int(shield(self.flat, self.params, self.q, self.seen, wanted))

    def observe(self, action: int, outcome: int) -> None:
        """The belief follows ``outcome`` (an index of the POMDP's observations: NF first)."""
        p = self.params
        filter_belief(self.flat, p.kernel, p.belief, p.n_levels, p.n_actions, p.n_outcomes,
                      action, outcome)
        self.flat[TURN] += 1.0
        self.seen = outcome + 1


def robot(params: Params, q, stats, session):
    """The robot this learner is (``ShieldedRobot``), for ``pwdsim session``; its expected
    return is not computed exactly (None: ``pwdsim session`` estimates it)."""
    return ShieldedRobot(params, q, stats), None
