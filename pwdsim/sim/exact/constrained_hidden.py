"""The constrained optimum with engagement hidden: a certified interval, by Lagrangian duality.

The robot sees only the outcomes (``pwdsim.sim.model.pomdp``) and must keep the safety limits
in expectation. For multipliers ``lambda >= 0`` (one per limit), the POMDP with reward
``r - sum_k lambda_k c_k`` (``c_k`` a turn's count of limit k, undiscounted) is an ordinary
POMDP, and the machinery of ``pwdsim.sim.exact.belief`` bounds it:

- **lower bound**: point-based value iteration on the Lagrangian POMDP, each alpha-vector
  carried with its components (the reward's and each count's: the vector of a conditional
  plan is the sum of its components' vectors), so that the plan chosen at the start belief
  has an exact value and exact expected counts. Plans found for several multipliers (column
  generation: each new multiplier is the dual of the best mixture so far) are mixed, once per
  session, by a small linear program: the best mixture that keeps every limit. A mixture of
  plans, drawn at a session's start, is a policy the robot can play, so its value is a lower
  bound of the constrained optimum.
- **upper bound**: weak duality. For every policy ``pi`` that keeps the limits and every
  ``lambda >= 0``, ``R(pi) <= R(pi) - sum_k lambda_k (C_k(pi) - L_k) <= U(lambda) + sum_k
  lambda_k L_k``, where ``U(lambda)`` is the Freudenthal upper bound of the Lagrangian POMDP's
  optimum (``FreudenthalBound``'s backups, with the time-dependent reward). So the minimum
  over ``lambda`` of the right side bounds the constrained optimum from above; it is convex
  in ``lambda`` (each grid value is a maximum of affine functions of it), and a golden-section
  search finds it. That ``lambda`` is reported: the multiplier of the hidden case need not be
  unique.

Values and counts are in a session's units: the reward discounted by ``gamma`` from the first
turn, the counts undiscounted (a turn-t count enters the Lagrangian reward divided by
``gamma^t``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix

from pwdsim.sim.exact.belief import FreudenthalBound, reachable, simplex_grid, successors
from pwdsim.sim.model.caregiver import call_cost, low_cost
from pwdsim.sim.model.pomdp import Pomdp

#: Grids: the lower bound's points (as ``solve_pomdp``'s) and the upper bound's resolution.
RESOLUTION, REACH_DEPTH, UPPER_RESOLUTION = 8, 2, 96

#: The upper bound's grid while searching over the multipliers: coarser, so each try is
#: cheap; the bound reported is the final grid's at the multipliers found (valid at any).
SEARCH_RESOLUTION = 48

#: Column generation stops after this many Lagrangian plans, or when no plan improves the
#: mixture's Lagrangian by more than ``IMPROVEMENT`` of its value (at least 1 point).
MAX_PLANS, IMPROVEMENT = 16, 1e-4

#: Golden-section steps of the upper bound's search over one multiplier (the bracket shrinks
#: by 0.618 a step), and rounds over the multipliers when there are two limits.
GOLDEN_STEPS, ROUNDS = 20, 3


def pomdp_costs(pomdp: Pomdp) -> dict[str, np.ndarray]:
    """What each limit counts at a turn, (E, A): ``low_turns`` (a turn that starts at the
    lowest level) and ``calls`` (a caregiver call)."""
    n_e, n_a = pomdp.reward.shape
    return {"low_turns": np.repeat(low_cost(n_e)[:, None], n_a, axis=1),
            "calls": np.repeat(call_cost(pomdp.actions)[None, :], n_e, axis=0)}


@dataclass(frozen=True, eq=False)
class Plan:
    """A conditional plan from the start belief: its exact ``value`` and expected ``counts``
    {name: count}, found for the multipliers ``multipliers``; with sensors, ``reads`` its
    expected reads a session of each on-request sensor {name: reads}."""

    value: float
    counts: dict[str, float]
    multipliers: dict[str, float]
    reads: dict[str, float] = field(default_factory=dict)

    def multipliers_nonzero(self) -> bool:
        return any(m != 0 for m in self.multipliers.values())


@dataclass(frozen=True, eq=False)
class HiddenConstrained:
    """The certified interval of the constrained optimum with engagement hidden.

    ``lower`` the value of ``mixture`` (weights over ``plans``), which keeps every limit and
    has expected counts ``counts``; ``upper`` the weak-duality bound at ``multipliers`` (the
    lambda of the bound); ``feasible`` False when no plan found keeps the limits (then
    ``lower`` is None), with ``least`` the interval of the least expected low turns a blind
    robot achieves; ``upper`` is then None when that interval shows no blind robot keeps the
    limits. With sensors, ``reads`` the mixture's expected reads a session of each on-request
    sensor."""

    limits: dict[str, float]
    lower: float | None
    upper: float | None
    multipliers: dict[str, float]
    mixture: np.ndarray
    plans: list[Plan]
    counts: dict[str, float]
    feasible: bool
    least: tuple[float, float]
    reads: dict[str, float] = field(default_factory=dict)

    @property
    def gap(self) -> float:
        return float("inf") if self.lower is None else self.upper - self.lower


class Counts:
    """What a Lagrangian solver of ``pomdp`` weighs and carries: ``counted`` every count of
    ``pomdp_costs`` (each carried, its expected value reported), ``costs`` (K', E, A) their
    arrays, ``limited`` the indices of the limits ``names`` (weighed by the multipliers),
    ``scale`` (T,) gamma^t of turn t, ``reward_weight`` 1 (0 for the least count,
    ``least_hidden``). A solver adds ``plan(lam) -> Plan`` and ``upper(lam, which) -> float``
    (``which``: ``"search"`` or ``"final"``), as ``solve_constrained_hidden`` uses them."""

    def __init__(self, pomdp: Pomdp, names: list[str]) -> None:
        all_costs = pomdp_costs(pomdp)
        self.names, self.counted = list(names), list(all_costs)
        self.costs = np.array([all_costs[name] for name in self.counted])  # (K', E, A)
        self.limited = np.array([self.counted.index(name) for name in names], dtype=np.int64)
        self.scale = pomdp.gamma ** np.arange(pomdp.horizon)  # gamma^t of turn t
        self.reward_weight = 1.0

    def with_limits(self, names: list[str]):
        """This solver (the same grids) for limits ``names``."""
        import copy

        other = copy.copy(self)
        other.names = list(names)
        other.limited = np.array([self.counted.index(n) for n in names], dtype=np.int64)
        return other


class LagrangianSolver(Counts):
    """Both bounds of a POMDP's Lagrangian relaxations, for any multipliers; the grids and
    the upper bound's simplices are built once."""

    def __init__(self, pomdp: Pomdp, names: list[str], resolution: int = RESOLUTION,
                 reach_depth: int = REACH_DEPTH, upper_resolution: int = UPPER_RESOLUTION,
                 search_resolution: int = SEARCH_RESOLUTION):
        super().__init__(pomdp, names)
        n = pomdp.n_states
        self.pomdp = pomdp
        self.points = np.unique(np.round(np.vstack([simplex_grid(n, resolution),
                                                    reachable(pomdp, reach_depth)]), 12), axis=0)
        self.resolutions = {"search": search_resolution, "final": upper_resolution}
        self._grids: dict[str, _UpperGrid] = {}

    def grid(self, which: str) -> _UpperGrid:
        """The upper bound's grid ``"search"`` (coarse, for the search over multipliers) or
        ``"final"`` (the bound reported), built on first use."""
        if which not in self._grids:
            self._grids[which] = _UpperGrid(self.pomdp, self.resolutions[which])
        return self._grids[which]

    def _immediate(self, t: int, lam: np.ndarray) -> np.ndarray:
        """The Lagrangian reward of turn t in a session's units, (E, A)."""
        return self.reward_weight * self.scale[t] * self.pomdp.reward - np.tensordot(lam, self.costs[self.limited],
                                                                axes=1)

    def plan(self, lam: np.ndarray) -> Plan:
        """The point-based plan of the Lagrangian POMDP at ``lam`` chosen at the start
        belief, with its exact value and counts (its alpha-vector's components)."""
        pomdp, points = self.pomdp, self.points
        n_e, n_a = pomdp.reward.shape
        k = len(self.counted)
        # alphas (n, 2 + K, E): components Lagrangian, reward, each count; session units.
        alphas = np.zeros((1, 2 + k, n_e))
        a_idx, o_idx = np.meshgrid(np.arange(n_a), np.arange(pomdp.kernel.shape[2]),
                                   indexing="ij")
        for t in range(pomdp.horizon - 1, -1, -1):
            immediate = np.concatenate([self._immediate(t, lam)[None],
                                        self.scale[t] * pomdp.reward[None],
                                        self.costs])  # (C, E, A)
            g = np.einsum("eaof,icf->aoice", pomdp.kernel, alphas)  # (A, O, n, C, E)
            scores = points @ np.ascontiguousarray(g[:, :, :, 0].transpose(0, 1, 3, 2))
            best = scores.argmax(axis=3).transpose(2, 0, 1)  # (P, A, O): the plan after o
            vectors = (immediate.transpose(2, 0, 1)[None]
                       + g[a_idx[None], o_idx[None], best].sum(axis=2))  # (P, A, C, E)
            pick = np.einsum("pae,pe->pa", vectors[:, :, 0], points).argmax(axis=1)
            new = vectors[np.arange(len(points)), pick]  # (P, C, E)
            _, first = np.unique(np.round(new.reshape(len(points), -1), 12), axis=0,
                                 return_index=True)
            alphas = new[first]
        chosen = alphas[int(np.argmax(alphas[:, 0] @ pomdp.start))] @ pomdp.start  # (C,)
        return Plan(float(chosen[1]), {n: float(chosen[2 + i]) for i, n in enumerate(self.counted)},
                    dict(zip(self.names, map(float, lam), strict=True)))

    def upper(self, lam: np.ndarray, which: str = "final") -> float:
        """``U(lam)``: the Freudenthal upper bound of the Lagrangian POMDP's optimum at the
        start belief on grid ``which`` (one exact backup at the start over the interpolated
        next turn)."""
        pomdp = self.pomdp
        if pomdp.horizon == 0:
            return 0.0
        grid = self.grid(which)
        points = grid.points
        values = np.zeros(len(points))
        for t in range(pomdp.horizon - 1, 0, -1):
            future = (grid.ahead @ values).reshape(len(points), -1)
            values = (points @ self._immediate(t, lam) + future).max(axis=1)
        future = (grid.start_ahead @ values).reshape(-1)
        return float((pomdp.start @ self._immediate(0, lam) + future).max())


class _UpperGrid:
    """The Freudenthal grid of ``resolution`` and, as sparse matrices, the interpolation of
    the next turn's values: ``ahead[(q, a), q'] = sum_o P(o | q, a) w_q'(tau(q, a, o))`` for
    each grid point q (``points``) and for the start belief (``start_ahead``, (A, Q))."""

    def __init__(self, pomdp: Pomdp, resolution: int) -> None:
        n = pomdp.n_states
        bound = FreudenthalBound(_zero_horizon(pomdp), resolution)
        self.points = bound.points

        def ahead(beliefs: np.ndarray):
            tau, p = successors(pomdp, beliefs)
            vertices, weights = bound.simplex(tau.reshape(-1, n))
            n_q, n_a, n_o = p.shape
            rows = np.repeat(np.arange(n_q * n_a), n_o * n)
            return coo_matrix(((p[..., None] * weights.reshape(n_q, n_a, n_o, n)).ravel(),
                               (rows, vertices.ravel())),
                              shape=(n_q * n_a, len(bound.points))).tocsr()

        self.ahead = ahead(self.points)
        self.start_ahead = ahead(pomdp.start[None])


def _zero_horizon(pomdp: Pomdp) -> Pomdp:
    """``pomdp`` with no turns: for building the Freudenthal grid without its backups."""
    return Pomdp(pomdp.kernel, pomdp.reward, pomdp.start, 0, pomdp.gamma, pomdp.states,
                 pomdp.actions, pomdp.observations)


def _mixture(plans: list[Plan], names: list[str], limits: np.ndarray):
    """The best mixture of ``plans`` keeping ``limits``: ``(weights, value, duals)``, or None
    when none keeps them. A linear program over the plans (HiGHS)."""
    from scipy.optimize import linprog

    values = np.array([p.value for p in plans])
    counts = np.array([[p.counts[n] for n in names] for p in plans])  # (N, K)
    result = linprog(-values, A_ub=counts.T, b_ub=limits, A_eq=np.ones((1, len(plans))),
                     b_eq=[1.0], bounds=(0, None), method="highs-ds")
    if result.status != 0:
        return None
    weights = np.clip(result.x, 0.0, None)
    weights /= weights.sum()
    return weights, float(values @ weights), np.maximum(-result.ineqlin.marginals, 0.0)


def solve_constrained_hidden(pomdp: Pomdp, limits: dict[str, float],
                             start_multipliers: dict[str, float] | None = None,
                             solver: Counts | None = None,
                             pool: list[Plan] | None = None,
                             improvement: float = IMPROVEMENT) -> HiddenConstrained:
    """The certified interval of the constrained optimum of ``pomdp`` under ``limits``
    ({"low_turns": L, "calls": C}); ``start_multipliers`` a first guess (the visible LP's);
    ``solver`` one already built for these limits' names (a ``LagrangianSolver`` by default;
    ``pwdsim.sim.exact.constrained_sensing``'s with sensors); ``pool`` plans found before (any
    plan's mixture is a policy, whatever limits it was found for), extended in place;
    ``improvement`` the column generation's relative stopping tolerance."""
    names = list(limits)
    bound = np.array([limits[n] for n in names], dtype=np.float64)
    solver = solver or LagrangianSolver(pomdp, names)
    plans = pool if pool is not None else []
    guess = np.array([(start_multipliers or {}).get(n, 1.0) for n in names])
    if not plans:
        plans.append(solver.plan(np.zeros(len(names))))
    plans.append(solver.plan(guess))
    found = None
    new_plans = 0
    while new_plans < MAX_PLANS:
        new_plans += 1
        found = _mixture(plans, names, bound)
        if found is None:  # no mixture keeps the limits yet: weigh the counts more
            if (guess > 1e6).any():
                break
            guess = 2 * guess + 1.0
            plans.append(solver.plan(guess))
            continue
        weights, value, duals = found
        new = solver.plan(duals)
        lagrangian = new.value - sum(d * (new.counts[n] - limits[n])
                                     for d, n in zip(duals, names, strict=True))
        plans.append(new)
        if lagrangian <= value + improvement * max(1.0, abs(value)):
            break
    found = _mixture(plans, names, bound)
    named = lambda lam: dict(zip(names, map(float, lam), strict=True))  # noqa: E731
    if found is None:
        least = least_hidden(solver, names)
        certain = "low_turns" in limits and least[0] > limits["low_turns"]
        lam, upper = (guess, None) if certain else _minimise_upper(solver, bound, guess)
        return HiddenConstrained(dict(limits), None, upper, named(lam), np.zeros(len(plans)),
                                 list(plans), {}, False, least)
    weights, value, duals = found
    free = plans[0].counts
    if all(free[n] <= limits[n] for n in names) and not plans[0].multipliers_nonzero():
        # the plan without multipliers keeps the limits: they do not bind, and the bound of
        # the problem without them (lambda = 0) is the tightest weak duality gives
        lam, upper = np.zeros(len(names)), solver.upper(np.zeros(len(names)))
    else:
        lam, upper = _minimise_upper(solver, bound, duals)
    counts = {n: float(sum(w * p.counts[n] for w, p in zip(weights, plans, strict=True)))
              for n in solver.counted}
    reads = {n: float(sum(w * p.reads[n] for w, p in zip(weights, plans, strict=True)))
             for n in plans[0].reads}
    return HiddenConstrained(dict(limits), value, max(upper, value), named(lam), weights,
                             list(plans), counts, True, (float("nan"), float("nan")), reads)


def _minimise_upper(solver: Counts, bound: np.ndarray, guess: np.ndarray):
    """The multipliers minimising ``U(lam) + lam . limits`` (convex), by golden-section
    searches over each multiplier in turn, from ``guess``: ``(lam, value)``."""
    def dual(lam: np.ndarray) -> float:
        return solver.upper(lam, "search") + float(lam @ bound)

    lam = np.maximum(np.asarray(guess, dtype=np.float64), 0.0)
    ratio = (np.sqrt(5) - 1) / 2
    for _ in range(ROUNDS if len(lam) > 1 else 1):
        for i in range(len(lam)):
            def along(x: float, i: int = i) -> float:
                trial = lam.copy()
                trial[i] = x
                return dual(trial)

            start = lam[i]
            hi = max(3 * lam[i], 1.0)
            while along(hi) < along(hi / 2) and hi < 1e6:  # the minimum is past the bracket
                hi *= 2
            lo = 0.0
            x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
            f1, f2 = along(x1), along(x2)
            for _ in range(GOLDEN_STEPS):
                if f1 <= f2:
                    hi, x2, f2 = x2, x1, f1
                    x1 = hi - ratio * (hi - lo)
                    f1 = along(x1)
                else:
                    lo, x1, f1 = x1, x2, f2
                    x2 = lo + ratio * (hi - lo)
                    f2 = along(x2)
            # the multiplier it started from too (the mixture's dual): never worse than it
            candidates = [(along(x), x) for x in (lo, hi, x1, x2, 0.0, start)]
            lam[i] = min(candidates)[1]
    return lam, solver.upper(lam, "final") + float(lam @ bound)


def least_hidden(solver: Counts, names: list[str]) -> tuple[float, float]:
    """The interval of the least expected low turns a robot that cannot see engagement
    achieves (whatever it calls): minus the upper bound of the POMDP whose reward is ``-low``
    (certified: no blind robot does better), and the count of that POMDP's plan (achieved)."""
    import copy

    heavy = np.array([1.0 if n == "low_turns" else 0.0 for n in names])
    blind = copy.copy(solver)  # the same grids, the reward weighed 0
    blind.reward_weight = 0.0
    return -blind.upper(heavy), blind.plan(heavy).counts["low_turns"]
