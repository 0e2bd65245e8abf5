"""The constrained optimum with engagement visible: a finite-horizon constrained MDP, exactly.

The robot sees the turn and the engagement level; the safety limits (``safety.low_turns``,
``safety.calls``) bound the expected number of turns that start at the lowest level and of
caregiver calls in a session, undiscounted whatever ``gamma``. The best policy under them is
the solution of a linear program over occupation measures (Altman 1999, *Constrained Markov
Decision Processes*, ch. 3): ``y[t, e, a]``, the probability that turn ``t`` starts at level
``e`` and the robot plays ``a``,

    maximise   sum_t gamma^t sum_{e, a} y[t, e, a] r(e, a)
    subject to sum_a y[0, e, a] = start(e),
               sum_a y[t + 1, e', a] = sum_{e, a} y[t, e, a] P(e' | e, a),
               sum_{t, e, a} y[t, e, a] c_k(e, a) <= limit_k   (each limit k),
               y >= 0,

solved by HiGHS's dual simplex (``scipy.optimize.linprog(method="highs-ds")``). A basic
optimal solution has at most as many positive entries as equalities plus active limits, so
the policy ``y[t, e, a] / sum_a y[t, e, a]`` randomises in at most as many (turn, level) states
as there are active limits. The dual value of a limit is its multiplier: what one more allowed
low turn (or call) is worth, in points a session.

With engagement visible the last outcome does not change the future (every state of a level
has the same rows), so the LP's states are the levels: ``level_model`` reads them from the
compiled ``SessionModel`` (its first session).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.model.caregiver import call_cost, low_cost

#: An occupation below this counts as a state never reached; an action's share below it, as
#: not played (the simplex's own tolerances are about 1e-9).
ZERO = 1e-9


@dataclass(frozen=True, eq=False)
class LevelModel:
    """A session seen by level. E levels, A actions, T turns.

    ``transition`` (E, A, E) ``P(e' | e, a)``; ``reward`` (E, A) the expected reward of a turn;
    ``start`` (E,); ``costs`` {name: (E, A)} what each limit counts at a turn; ``turns``,
    ``gamma``; ``levels``, ``actions`` names."""

    transition: np.ndarray
    reward: np.ndarray
    start: np.ndarray
    costs: dict[str, np.ndarray]
    turns: int
    gamma: float
    levels: tuple[str, ...]
    actions: tuple


def level_model(session, number: int = 0) -> LevelModel:
    """The levels' chain of session ``number`` of a ``SessionModel``, with the costs of both
    limits: ``low_turns`` (1 at a turn that starts at the lowest level) and ``calls``."""
    n_e, n_o = len(session.levels), session.n_outcomes
    k = min(number, session.n_sessions - 1)
    rows = np.arange(n_e) * n_o  # the (level, Q) rows: every row of a level is alike
    p = session.transition[k][rows]  # (E, A, S)
    transition = p.reshape(n_e, session.n_actions, n_e, n_o).sum(axis=3)
    reward = (p * session.reward[rows]).sum(axis=2)
    costs = {"low_turns": np.repeat(low_cost(n_e)[:, None], session.n_actions, axis=1),
             "calls": np.repeat(call_cost(session.actions)[None, :], n_e, axis=0)}
    return LevelModel(transition, reward, session.start[rows], costs, session.turns,
                      session.gamma, session.levels, session.actions)


@dataclass(frozen=True, eq=False)
class ConstrainedPlan:
    """The constrained optimum with engagement visible. T turns, E levels, A actions.

    ``value`` the expected return of a session; ``policy`` (T, E, A) the probability of each
    action at each turn and level; ``occupation`` (T, E) the probability that turn t starts
    at level e; ``limits`` {name: limit}; ``expected`` {name: the expected count under the
    policy}; ``multipliers`` {name: the limit's dual value, >= 0}; ``randomised`` the (turn,
    level) pairs, 0-based, where the policy mixes two or more actions."""

    value: float
    policy: np.ndarray
    occupation: np.ndarray
    limits: dict[str, float]
    expected: dict[str, float]
    multipliers: dict[str, float]
    randomised: list[tuple[int, int]]

    @property
    def active(self) -> list[str]:
        """The limits that hold with equality (their multiplier positive)."""
        return [name for name, m in self.multipliers.items() if m > ZERO]


def _equalities(model: LevelModel):
    """The flow constraints ``A_eq y = b_eq`` of the occupation LP, sparse; y indexed
    ``(t * E + e) * A + a``."""
    from scipy.sparse import coo_matrix, eye, kron

    n_e, n_a, n_t = model.transition.shape[0], model.transition.shape[1], model.turns
    ones = np.ones((1, n_a))
    here = kron(eye(n_t * n_e), ones)  # sum_a y[t, e, a]
    flow = coo_matrix(model.transition.transpose(2, 0, 1).reshape(n_e, n_e * n_a))  # (e', (e, a))
    before = kron(coo_matrix((np.ones(n_t - 1), (np.arange(1, n_t), np.arange(n_t - 1))),
                             shape=(n_t, n_t)), flow)  # turn t's rows from turn t - 1's y
    b = np.zeros(n_t * n_e)
    b[:n_e] = model.start
    return (here - before).tocsr(), b


def _solve_lp(model: LevelModel, objective: np.ndarray, limits: dict[str, float]):
    """``linprog`` of ``max objective . y`` over occupations under ``limits``."""
    from scipy.optimize import linprog

    a_eq, b_eq = _equalities(model)
    names = list(limits)
    a_ub = np.array([np.tile(model.costs[n].ravel(), model.turns) for n in names]) if names \
        else None
    b_ub = np.array([float(limits[n]) for n in names]) if names else None
    return linprog(-objective, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, None),
                   method="highs-ds")


def _discounted(model: LevelModel) -> np.ndarray:
    """The LP's objective, ``gamma^t r(e, a)`` flattened like ``y``."""
    return (model.gamma ** np.arange(model.turns))[:, None, None] * model.reward[None]


def least(model: LevelModel, name: str, limits: dict[str, float] | None = None) -> float:
    """The least expected count of limit ``name`` any policy that sees engagement achieves
    (under the other ``limits``, when given): an LP of the same form."""
    others = {k: v for k, v in (limits or {}).items() if k != name}
    result = _solve_lp(model, -np.tile(model.costs[name][None], (model.turns, 1, 1)).ravel(),
                       others)
    if result.status != 0:
        return float("inf")
    return float(result.fun)


def constrained_plan(model: LevelModel, limits: dict[str, float]) -> ConstrainedPlan:
    """The best policy with engagement visible under ``limits`` ({"low_turns": L, "calls": C},
    either optional). ``SettingsError`` when no policy keeps them, with the least achievable
    count of low turns under the rest."""
    n_e, n_a, n_t = model.transition.shape[0], model.transition.shape[1], model.turns
    result = _solve_lp(model, _discounted(model).ravel(), limits)
    if result.status == 2:
        low = least(model, "low_turns", limits) if "low_turns" in limits else float("nan")
        raise SettingsError(
            f"no policy keeps these limits ({_limits_text(limits)}), even with engagement "
            f"visible: the least expected number of low turns a session under the rest is "
            f"{low:.3f} with these actions; raise safety.low_turns to at least {low:.3f}")
    if result.status != 0:  # pragma: no cover - HiGHS reports a bounded, feasible LP solved
        raise RuntimeError(f"the constrained LP was not solved: {result.message}")
    y = np.clip(result.x.reshape(n_t, n_e, n_a), 0.0, None)
    occupation = y.sum(axis=2)
    multipliers = {name: max(0.0, float(-m)) for name, m in
                   zip(limits, result.ineqlin.marginals if limits else [], strict=True)}
    policy = _lagrangian_policy(model, multipliers)
    reached = occupation > ZERO
    policy[reached] = y[reached] / occupation[reached][:, None]
    policy[policy < ZERO] = 0.0
    policy /= policy.sum(axis=2, keepdims=True)
    randomised = [(int(t), int(e)) for t, e in zip(*np.nonzero((policy > ZERO).sum(axis=2) > 1),
                                                    strict=True)]
    value, expected, occupation = evaluate(model, policy)
    return ConstrainedPlan(value, policy, occupation, dict(limits),
                           {name: expected[name] for name in model.costs}, multipliers,
                           randomised)


def _lagrangian_policy(model: LevelModel, multipliers: dict[str, float]) -> np.ndarray:
    """A deterministic policy (T, E, A) one-hot, greedy for ``r - sum_k lambda_k c_k`` by
    backward induction: what a state the LP never reaches plays (its choice changes nothing)."""
    n_e, n_a, n_t = model.transition.shape[0], model.transition.shape[1], model.turns
    policy = np.zeros((n_t, n_e, n_a))
    v = np.zeros(n_e)
    for t in range(n_t - 1, -1, -1):
        scale = model.gamma ** t  # the limits are undiscounted: in turn-t units of reward
        q = model.reward - sum(m * model.costs[n] / scale for n, m in multipliers.items()) \
            + model.gamma * model.transition @ v
        best = q.argmax(axis=1)
        policy[t, np.arange(n_e), best] = 1.0
        v = q[np.arange(n_e), best]
    return policy


def evaluate(model: LevelModel, policy: np.ndarray) -> tuple[float, dict[str, float], np.ndarray]:
    """A policy's (T, E, A) exact value, expected counts {name: ...} and occupation (T, E),
    by a forward pass over the turns."""
    d = model.start.astype(np.float64).copy()
    value, counts, occupation = 0.0, dict.fromkeys(model.costs, 0.0), []
    for t in range(model.turns):
        occupation.append(d)
        y = d[:, None] * policy[t]
        value += model.gamma ** t * float((y * model.reward).sum())
        for name, cost in model.costs.items():
            counts[name] += float((y * cost).sum())
        d = np.einsum("ea,eaf->f", y, model.transition)
    return value, counts, np.array(occupation)


def _limits_text(limits: dict[str, float]) -> str:
    words = {"low_turns": "low turns", "calls": "calls"}
    return ", ".join(f"at most {v:g} {words.get(k, k)}" for k, v in limits.items())


def safety_limits(profile) -> dict[str, float]:
    """The limits of ``profile.safety`` ({} without one): ``low_turns``, and ``calls`` when
    given."""
    safety = profile.safety
    if safety is None:
        return {}
    limits = {"low_turns": float(safety.low_turns)}
    if safety.calls is not None:
        limits["calls"] = float(safety.calls)
    return limits
