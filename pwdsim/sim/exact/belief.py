"""The hidden-engagement POMDP's certified solver, and the robot that plays its policy.

The POMDP itself (``Pomdp``, its Bayes filter ``update``) is ``pwdsim.sim.model.pomdp``.

Bounds
    ``solve_pomdp`` returns a certified interval for the optimal value at the start belief,
    both ends exact computations, not simulations:
    - the **lower bound** is point-based value iteration (Pineau, Gordon and Thrun 2003) over a
      grid of the simplex and the beliefs the start reaches in the first turns: each backup at
      a point builds an alpha-vector that is the value of an actual conditional plan (an
      action, then for each outcome a plan of the next turn), so its value at the start is the
      value of a policy the robot can play, and no more than the optimum;
    - the **upper bound** (``FreudenthalBound``) backs up values at the points of the
      Freudenthal triangulation of the simplex (Lovejoy 1991) from the linear interpolation of
      the next turn's values; the optimal value is convex, so interpolation is never below it,
      and by induction every value is an upper bound.
    The gap at the start belief is what is left unknown; finer grids shrink it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.sim.model.pomdp import Pomdp, update


def simplex_grid(n: int, resolution: int) -> np.ndarray:
    """Every point of the simplex in ``n`` dimensions whose coordinates are multiples of
    ``1 / resolution``: (C(resolution + n - 1, n - 1), n), the corners among them."""
    points = []

    def fill(prefix: list[int], left: int) -> None:
        if len(prefix) == n - 1:
            points.append([*prefix, left])
            return
        for i in range(left, -1, -1):
            fill([*prefix, i], left - i)

    fill([], resolution)
    return np.array(points, dtype=np.float64) / resolution


def successors(pomdp: Pomdp, beliefs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For beliefs (B, E): every next belief ``tau`` (B, A, O, E) and its probability ``p``
    (B, A, O) (``tau`` is the belief itself where ``p`` is 0)."""
    joint = np.einsum("be,eaof->baof", beliefs, pomdp.kernel)
    p = joint.sum(axis=3)
    safe = np.where(p > 0, p, 1.0)
    tau = np.where(p[..., None] > 0, joint / safe[..., None], beliefs[:, None, None, :])
    return tau, p


def reachable(pomdp: Pomdp, depth: int) -> np.ndarray:
    """The start belief and every belief reachable from it within ``depth`` turns (with
    positive probability), rounded to 12 digits and without repeats: (N, E)."""
    found = [pomdp.start]
    frontier = pomdp.start[None, :]
    for _ in range(depth):
        tau, p = successors(pomdp, frontier)
        frontier = np.unique(np.round(tau[p > 0], 12), axis=0)
        found.append(frontier)
    return np.unique(np.round(np.vstack([np.atleast_2d(f) for f in found]), 12), axis=0)


@dataclass(frozen=True, eq=False)
class BeliefSolution:
    """The certified solution. T turns.

    ``lower`` the value at the start belief of the policy ``alphas`` describes (a lower bound
    of the optimum); ``upper`` an upper bound of the optimum; ``alphas[t]`` (n_t, E) and
    ``alpha_actions[t]`` (n_t,) the alpha-vectors of turn t and the action each begins with;
    ``points`` (P, E) the belief points used.
    """

    lower: float
    upper: float
    alphas: list[np.ndarray]
    alpha_actions: list[np.ndarray]
    points: np.ndarray

    @property
    def gap(self) -> float:
        return self.upper - self.lower

    def action(self, turn: int, belief: np.ndarray) -> int:
        """The action the lower bound's policy takes at ``turn`` (0-based) in ``belief``."""
        values = self.alphas[turn] @ belief
        return int(self.alpha_actions[turn][int(np.argmax(values))])


def solve_pomdp(pomdp: Pomdp, resolution: int = 12, reach_depth: int = 2,
                upper_resolution: int = 96) -> BeliefSolution:
    """The certified interval of ``pomdp``'s optimal value at its start belief: the lower
    bound by point-based backups over the grid of ``resolution`` and the beliefs reachable
    within ``reach_depth`` turns; the upper bound by backups over the Freudenthal grid of
    ``upper_resolution``."""
    n = pomdp.n_states
    points = np.unique(np.round(np.vstack([simplex_grid(n, resolution),
                                           reachable(pomdp, reach_depth)]), 12), axis=0)
    alphas = [np.zeros((1, n))]  # after the last turn: worth 0
    actions = [np.zeros(1, dtype=np.int64)]
    a_idx, o_idx = np.meshgrid(np.arange(pomdp.kernel.shape[1]), np.arange(pomdp.kernel.shape[2]),
                               indexing="ij")
    for _ in range(pomdp.horizon):
        # g[a, o, i, e] = gamma * sum_e' kernel[e, a, o, e'] alpha_i(e'): plan i after (a, o)
        g = pomdp.gamma * np.einsum("eaof,if->aoie", pomdp.kernel, alphas[0])
        best = np.einsum("aoie,pe->paoi", g, points).argmax(axis=3)  # (P, A, O)
        vectors = pomdp.reward.T[None] + g[a_idx[None], o_idx[None], best].sum(axis=2)  # (P, A, E)
        pick = np.einsum("pae,pe->pa", vectors, points).argmax(axis=1)
        new = vectors[np.arange(len(points)), pick]
        _, first = np.unique(np.round(new, 12), axis=0, return_index=True)
        alphas.insert(0, new[first])
        actions.insert(0, pick[first])
    lower = float((alphas[0] @ pomdp.start).max())
    # Both are exact bounds computed in floating point: where they meet, rounding can put the
    # upper a few ulps below the lower; the interval is then the point.
    upper = max(FreudenthalBound(pomdp, upper_resolution).value(pomdp.start), lower)
    return BeliefSolution(lower, upper, alphas[:-1], actions[:-1], points)


class FreudenthalBound:
    """An upper bound of the optimal value: values at the points of the Freudenthal
    triangulation of the simplex (Lovejoy 1991) at ``resolution``, backed up turn by turn from
    the linear interpolation of the next turn's values over the simplex of the triangulation
    that holds each next belief. The optimal value is convex, so it is never above its
    interpolation between points where it is bounded: by induction every value is an upper
    bound, and so is the interpolation at the start belief.

    Grid points in ``x``-coordinates: integers ``m = x_0 >= x_1 >= ... >= x_{n-1} >= 0``,
    ``b_j = (x_j - x_{j+1}) / m`` (``x_n = 0``)."""

    def __init__(self, pomdp: Pomdp, resolution: int) -> None:
        n, m = pomdp.n_states, resolution
        self.n, self.m = n, m
        self.points = simplex_grid(n, m)
        self.xs = self._x(self.points).round().astype(np.int64)  # (P, n)
        self.index = np.full((m + 1,) * max(n - 1, 1), -1, dtype=np.int64)
        self.index[tuple(self.xs[:, 1:].T)] = np.arange(len(self.points))
        tau, p = successors(pomdp, self.points)
        vertices, weights = self.simplex(tau.reshape(-1, n))
        immediate = self.points @ pomdp.reward
        values = np.zeros(len(self.points))
        self.turn_values = [values]  # turn_values[j]: with j turns to go
        for _ in range(pomdp.horizon):
            future = (values[vertices] * weights).sum(axis=1).reshape(p.shape)
            values = (immediate + pomdp.gamma * (p * future).sum(axis=2)).max(axis=1)
            self.turn_values.append(values)
        self.values = values
        self.pomdp = pomdp

    def _x(self, beliefs: np.ndarray) -> np.ndarray:
        """x_i = m * sum_{j >= i} b_j, (N, n)."""
        return self.m * np.cumsum(beliefs[:, ::-1], axis=1)[:, ::-1]

    def simplex(self, beliefs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For beliefs (N, n): the grid points of the triangulation's simplex holding each
        (N, n) indices, and the barycentric weights (N, n) that interpolate it."""
        x = self._x(beliefs)
        base = np.floor(x + 1e-9)
        frac = np.clip(x - base, 0.0, 1.0)
        frac[:, 0] = 0.0
        order = np.argsort(-frac[:, 1:], axis=1, kind="stable") + 1  # (N, n - 1)
        d = np.take_along_axis(frac, order, axis=1)  # descending
        n_q = len(beliefs)
        weights = np.empty((n_q, self.n))
        weights[:, 0] = 1.0 - (d[:, 0] if self.n > 1 else 0.0)
        for k in range(1, self.n):
            nxt = d[:, k] if k < self.n - 1 else 0.0
            weights[:, k] = d[:, k - 1] - nxt
        vertices = np.empty((n_q, self.n), dtype=np.int64)
        current = base.astype(np.int64)
        vertices[:, 0] = self._lookup(current)
        rows = np.arange(n_q)
        for k in range(1, self.n):
            current[rows, order[:, k - 1]] += 1
            vertices[:, k] = self._lookup(current)
        # A vertex off the grid (past a tie of fractional parts) always has weight 0.
        off = vertices < 0
        if (weights[off] > 1e-9).any():  # pragma: no cover - a belief outside the simplex
            raise ValueError("a belief outside the simplex")
        weights[off] = 0.0
        vertices[off] = 0
        return vertices, weights

    def _lookup(self, x: np.ndarray) -> np.ndarray:
        """Grid indices of integer x-coordinates (N, n); -1 off the grid."""
        inside = ((x[:, 1:] >= 0) & (x[:, 1:] <= self.m)).all(axis=1)
        found = np.full(len(x), -1, dtype=np.int64)
        found[inside] = self.index[tuple(x[inside, 1:].T)]
        return found

    def interpolate(self, belief: np.ndarray, to_go: int | None = None) -> float:
        """The interpolated bound at ``belief`` (E,) with ``to_go`` turns left (all)."""
        values = self.values if to_go is None else self.turn_values[to_go]
        vertices, weights = self.simplex(belief[None])
        return float((values[vertices] * weights).sum())

    def value(self, belief: np.ndarray) -> float:
        """The upper bound at ``belief`` (E,) over the whole horizon: one exact backup at the
        belief itself over the interpolated values of the turn after (tighter than
        interpolating, and exact on one turn)."""
        pomdp = self.pomdp
        if pomdp.horizon == 0:
            return 0.0
        tau, p = successors(pomdp, belief[None])
        vertices, weights = self.simplex(tau.reshape(-1, self.n))
        future = (self.turn_values[pomdp.horizon - 1][vertices] * weights).sum(axis=1)
        q = belief @ pomdp.reward + pomdp.gamma * (p[0] * future.reshape(p.shape[1:])).sum(axis=1)
        return float(q.max())


class BeliefRobot:
    """A robot that does not see engagement: it keeps the exact belief (Bayes' rule after
    each outcome) and plays the certified solution's policy on it (``BeliefSolution.action``).
    Its expected session return is the solution's ``lower`` bound."""

    def __init__(self, pomdp: Pomdp, solution: BeliefSolution) -> None:
        self.pomdp, self.solution = pomdp, solution
        self.reset()

    def reset(self) -> None:
        """A new session: the start belief, turn 0."""
        self.belief = self.pomdp.start.copy()
        self.turn = 0

    def act(self, turn: int) -> int:
        """The action at ``turn`` (0-based) from the current belief."""
        self.turn = turn
        return self.solution.action(turn, self.belief)

    def observe(self, action: int, outcome: int) -> None:
        """Update the belief on ``outcome`` (an index of ``pomdp.observations``)."""
        self.belief, _ = update(self.pomdp, self.belief, action, outcome)
