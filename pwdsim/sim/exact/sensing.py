"""The certified solver of the hidden-engagement POMDP with sensors (``pwdsim.sim.model.sensing``).

A turn has layers. With ``S`` the set of on-request sensors read so far this turn (a bitmask
over the m of them), the value after the every-turn readings is

    W_t(b, S) = max( max_a Q_t(b, a),  max_{j not in S} -c_j + sum_r P(r | b, j) W_t(b_r, S + j) )
    Q_t(b, a) = b . reward[:, a] + gamma sum_{o, r'} P(o, r' | b, a) W_{t+1}(b', {})

(``r'`` the next turn's every-turn reading, folded into the observation), and the optimum is
``sum_r P(r | start) W_0(start_r, {}) - every_cost * sum_t gamma^t``. Every layer is a max of
piecewise-linear convex functions of the belief, so both bounds of ``pwdsim.sim.exact.belief``
carry over, layer by layer:

- **lower bound**: point-based backups (Pineau, Gordon and Thrun 2003), an alpha-vector per
  point and layer, each the value of an actual conditional plan (an action, or a look and a
  plan per reading), so the value at the start is that of a policy the robot can play. Each
  vector carries its plan's expected number of reads of each on-request sensor (``reads``,
  linear in the belief as the value is), which gives the reads per session of that policy;
- **upper bound**: the Freudenthal triangulation (Lovejoy 1991), the same layers backed up at
  its points from the interpolation of the layer after; the start's posteriors get exact
  backups over the interpolated next turn.

Both take an ``Objective``: by default the profile's reward and the sensors' costs, or any
reward that changes from turn to turn (a Lagrangian ``r - lambda . c`` of the safety limits,
``pwdsim.sim.exact.constrained_sensing``), with components carried beside the value (the
reward's and each count's), so that the plan behind the lower bound has an exact value of
each, as it has exact reads.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from pwdsim.sim.exact.belief import FreudenthalBound, reachable, simplex_grid
from pwdsim.sim.exact.plans import best_plans
from pwdsim.sim.model.sensing import Sensing

#: Rows of successor beliefs located in the triangulation at once (bounds the memory).
_CHUNK = 200_000


@dataclass(frozen=True, eq=False)
class Objective:
    """What the backups maximise, turn by turn, and what the plans carry beside it. T turns, E
    levels, A actions, m on-request sensors, C components.

    ``reward`` (T, E, A): turn t's reward in turn t's units (each backup discounts the turn
    after by gamma); ``looks`` (T, m): what reading on-request sensor j costs at turn t, in
    the same units; ``offset``: subtracted from the value at the start (the every-turn
    readings' costs, paid whatever the robot does). ``parts`` (T, C, E, A), ``part_looks``
    (T, C, m) and ``part_offsets`` (C,): the same for each component carried, in a session's
    units (what a turn adds to the session's total: no discount is applied to them)."""

    reward: np.ndarray
    looks: np.ndarray
    offset: float
    parts: np.ndarray
    part_looks: np.ndarray
    part_offsets: np.ndarray

    @property
    def n_parts(self) -> int:
        return int(self.parts.shape[1])


def profile_objective(sensing: Sensing) -> Objective:
    """The objective of ``sensing`` itself: its reward at every turn, each read's cost, the
    every-turn readings' costs; no component carried."""
    base, m = sensing.base, len(sensing.looks)
    t_, (n_e, n_a) = base.horizon, base.reward.shape
    return Objective(np.broadcast_to(base.reward, (t_, n_e, n_a)),
                     np.broadcast_to(np.array([s.cost for s in sensing.looks], dtype=np.float64),
                                     (t_, m)),
                     sensing.every_cost * sensing.discounted_turns(),
                     np.zeros((t_, 0, n_e, n_a)), np.zeros((t_, 0, m)), np.zeros(0))


@dataclass(frozen=True, eq=False)
class Layer:
    """The alpha-vectors of one turn and one set of on-request sensors read. n vectors.

    ``alphas`` (n, E) values; ``tags`` (n,) the first decision of each plan: an action index
    (>= 0), or ``-(j + 1)`` to read on-request sensor j; ``reads`` (n, m + C, E) the plan's
    expected reads of each on-request sensor for the rest of the session, by level, then its
    expected total of each component of the ``Objective`` (C = 0 for the profile's own)."""

    alphas: np.ndarray
    tags: np.ndarray
    reads: np.ndarray

    def best(self, belief: np.ndarray) -> int:
        """The index of the vector best at ``belief`` (E,) (unnormalised beliefs too)."""
        return int(np.argmax(self.alphas @ belief))


@dataclass(frozen=True, eq=False)
class SensingSolution:
    """The certified solution with sensors. T turns, m on-request sensors.

    ``lower`` the value of the policy of ``layers`` at the start (every cost paid), ``upper``
    an upper bound of the optimum; ``reads`` (m,) that policy's expected reads of each
    on-request sensor a session; ``layers[t][mask]`` the ``Layer`` of turn t with the
    on-request sensors of ``mask`` read; ``points`` (P, E) the belief points used; ``parts``
    (C,) that policy's expected total of each component of the objective (none by default).
    ``upper`` is None when only the lower bound was asked for."""

    lower: float
    upper: float | None
    reads: np.ndarray
    layers: list[dict[int, Layer]]
    points: np.ndarray
    sensing: Sensing
    parts: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def gap(self) -> float:
        return self.upper - self.lower

    def decide(self, turn: int, belief: np.ndarray, mask: int = 0) -> int:
        """The policy's next decision at ``turn`` (0-based) in ``belief`` after the readings so
        far, with the on-request sensors of ``mask`` read: an action index, or ``-(j + 1)``
        to read on-request sensor j."""
        layer = self.layers[turn][mask]
        return int(layer.tags[layer.best(belief)])


def _masks(m: int) -> list[int]:
    """Every subset of m sensors, those with more sensors first (a layer needs its
    supersets)."""
    return sorted(range(2 ** m), key=lambda s: -bin(s).count("1"))


def _unique(alphas: np.ndarray, tags: np.ndarray, reads: np.ndarray) -> Layer:
    _, first = np.unique(np.round(alphas, 12), axis=0, return_index=True)
    first = np.sort(first)
    return Layer(alphas[first], tags[first], reads[first])


def _posteriors(beliefs: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For beliefs (B, E) and a reading's rows (E, R): the probability of each reading (B, R)
    and the belief after it (B, R, E) (the belief itself where the probability is 0)."""
    joint = beliefs[:, None, :] * rows.T[None, :, :]
    p = joint.sum(axis=2)
    safe = np.where(p > 0, p, 1.0)
    post = np.where(p[..., None] > 0, joint / safe[..., None], beliefs[:, None, :])
    return p, post


def belief_points(sensing: Sensing, resolution: int) -> np.ndarray:
    """The points of ``pwdsim.sim.exact.belief.solve_pomdp`` (the grid of ``resolution`` and
    the beliefs the base POMDP reaches in two turns: so that an uninformative sensor gives
    its value exactly), the start's posteriors and their posteriors after the on-request
    readings: (P, E). (Adding every belief a turn after them multiplied the points, and the
    time, by up to 20 with two every-turn sensors, for a gap already under 0.01%.)"""
    n = sensing.base.n_states
    _, start = sensing.start_readings()
    found = [simplex_grid(n, resolution), reachable(sensing.base, 2), start]
    frontier = start
    for spec in sensing.looks:
        p, post = _posteriors(frontier, spec.rows)
        frontier = np.vstack([frontier, post[p > 0]])
    found.append(frontier)
    return np.unique(np.round(np.vstack(found), 12), axis=0)


def _act_layer(sensing: Sensing, kernel: np.ndarray, after: Layer, points: np.ndarray,
               gamma: float, reward: np.ndarray, parts: np.ndarray) -> Layer:
    """The point-based backup of acting now, over ``after`` (the next turn's first layer), for
    this turn's ``reward`` (E, A) and components ``parts`` (C, E, A)."""
    n_e, n_a, n_o, _ = kernel.shape
    m = len(sensing.looks) + len(parts)
    # g[a, o, i, e] = gamma sum_e' kernel[e, a, o, e'] alpha_i(e'); the same for the reads.
    n_i = len(after.alphas)
    g = gamma * (kernel.reshape(-1, n_e) @ after.alphas.T).reshape(n_e, n_a, n_o, n_i)
    g = np.ascontiguousarray(g.transpose(1, 2, 3, 0))  # (A, O, I, E)
    gr = np.einsum("eaof,ijf->aoije", kernel, after.reads) if m else None
    n_p = len(points)
    reads = np.zeros((n_p, n_a, m, n_e))
    # u[p, a, o, e'] = sum_e p(e) kernel[e, a, o, e']: each successor, unnormalised.
    u = np.ascontiguousarray((points @ kernel.reshape(n_e, -1)).reshape(-1, n_e))
    best = best_plans(u, np.ascontiguousarray(after.alphas)).reshape(n_p, n_a, n_o)
    a_idx, o_idx = np.meshgrid(np.arange(n_a), np.arange(n_o), indexing="ij")
    vectors = reward.T[None] + g[a_idx[None], o_idx[None], best].sum(axis=2)  # (P, A, E)
    if m:
        reads = gr[a_idx[None], o_idx[None], best].sum(axis=2)  # (P, A, m + C, E)
        if len(parts):
            reads[:, :, m - len(parts):, :] += parts.transpose(2, 0, 1)[None]
    pick = np.einsum("pae,pe->pa", vectors, points).argmax(axis=1)
    return _unique(vectors[np.arange(n_p), pick], pick.astype(np.int64),
                   reads[np.arange(n_p), pick])


def _look_vectors(spec_rows: np.ndarray, cost: float, j: int, m: int, after: Layer,
                  points: np.ndarray, part_looks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """At each point, the plan: read sensor j (rows (E, R)), then the best vector of
    ``after`` for each reading. Values (P, E) and reads (P, m + C, E) (``part_looks`` (C,):
    what the read adds to each component)."""
    # score[p, r, i] = alpha_i . (p * rows[:, r])
    weighted = points[:, None, :] * spec_rows.T[None, :, :]  # (P, R, E)
    best = np.einsum("pre,ie->pri", weighted, after.alphas).argmax(axis=2)  # (P, R)
    values = -cost + np.einsum("er,pre->pe", spec_rows, after.alphas[best])
    reads = np.einsum("er,prje->pje", spec_rows, after.reads[best])
    reads[:, j, :] += 1.0
    if len(part_looks):
        reads[:, m:, :] += part_looks[None, :, None]
    return values, reads


def _look_layers(sensing: Sensing, act: Layer, points: np.ndarray, looks: np.ndarray,
                 part_looks: np.ndarray) -> dict[int, Layer]:
    """Every layer of a turn, from the act layer: at each point and set of sensors read, the
    best of acting and reading each sensor not yet read (at ``looks`` (m,) a read, adding
    ``part_looks`` (C, m) to the components)."""
    m = len(sensing.looks)
    layers: dict[int, Layer] = {}
    act_at = act.alphas[np.einsum("ie,pe->pi", act.alphas, points).argmax(axis=1)]
    act_idx = np.einsum("ie,pe->pi", act.alphas, points).argmax(axis=1)
    for mask in _masks(m):
        cand_v = [act_at]
        cand_t = [act.tags[act_idx]]
        cand_r = [act.reads[act_idx]]
        for j, spec in enumerate(sensing.looks):
            if mask & (1 << j):
                continue
            v, r = _look_vectors(spec.rows, float(looks[j]), j, m, layers[mask | (1 << j)],
                                 points, part_looks[:, j])
            cand_v.append(v)
            cand_t.append(np.full(len(points), -(j + 1), dtype=np.int64))
            cand_r.append(r)
        values = np.stack(cand_v, axis=1)  # (P, C, E)
        pick = np.einsum("pce,pe->pc", values, points).argmax(axis=1)
        rows = np.arange(len(points))
        layers[mask] = _unique(values[rows, pick], np.stack(cand_t, axis=1)[rows, pick],
                               np.stack(cand_r, axis=1)[rows, pick])
        if mask == 0:
            # Keep the act layer's own vectors too: a valid plan each, and what the start
            # posteriors may need where the points did not reach.
            layers[mask] = _unique(np.vstack([layers[mask].alphas, act.alphas]),
                                   np.concatenate([layers[mask].tags, act.tags]),
                                   np.concatenate([layers[mask].reads, act.reads]))
    return layers


class _Weights:
    """A fixed linear map from the grid's values to expectations over located successors:
    ``apply(values)[row] = sum over the row's successors s of prob[s] * interp(values, s)``,
    (rows,). A scipy sparse matrix when scipy is installed (duplicated vertices merged once),
    else the same sum by gathering."""

    def __init__(self, vw: tuple[np.ndarray, np.ndarray], prob: np.ndarray, rows: int,
                 n_grid: int) -> None:
        vertices, weights = vw  # (N, n) each; successor s belongs to row s // (N / rows)
        per_row = len(vertices) // rows
        coef = weights * prob.reshape(-1)[:, None]
        try:
            from scipy.sparse import csr_matrix
        except ImportError:  # pragma: no cover - scipy is installed where the suite runs
            self.matrix = None
            self.vertices, self.coef = vertices.reshape(rows, -1), coef.reshape(rows, -1)
            return
        row = np.repeat(np.arange(rows), per_row * vertices.shape[1])
        self.matrix = csr_matrix((coef.ravel(), (row, vertices.ravel())), shape=(rows, n_grid))
        self.matrix.sum_duplicates()

    def apply(self, values: np.ndarray) -> np.ndarray:
        if self.matrix is not None:
            return self.matrix @ values
        return (values[self.vertices] * self.coef).sum(axis=1)  # pragma: no cover


class LayeredUpper:
    """The Freudenthal upper bound with layers (see the module): the grid and its
    interpolation weights built once, backed up for ``objective`` (``backup`` for another)."""

    def __init__(self, sensing: Sensing, kernel: np.ndarray, resolution: int,
                 objective: Objective | None = None) -> None:
        base = sensing.base
        self.sensing, self.kernel = sensing, kernel
        self.grid = FreudenthalBound.__new__(FreudenthalBound)
        grid = self.grid
        n, mres = base.n_states, resolution
        grid.n, grid.m = n, mres
        grid.points = simplex_grid(n, mres)
        grid.xs = grid._x(grid.points).round().astype(np.int64)
        grid.index = np.full((mres + 1,) * max(n - 1, 1), -1, dtype=np.int64)
        grid.index[tuple(grid.xs[:, 1:].T)] = np.arange(len(grid.points))
        pts = grid.points
        n_p, n_a = len(pts), kernel.shape[1]
        joint = np.einsum("be,eaof->baof", pts, kernel)
        p = joint.sum(axis=3)  # (P, A, O)
        safe = np.where(p > 0, p, 1.0)
        tau = np.where(p[..., None] > 0, joint / safe[..., None], pts[:, None, None, :])
        self.act = _Weights(self._locate(tau.reshape(-1, n)), p, n_p * n_a, n_p)
        self.looks = []
        for spec in sensing.looks:
            pj, post = _posteriors(pts, spec.rows)
            self.looks.append(_Weights(self._locate(post.reshape(-1, n)), pj, n_p, n_p))
        self.backup(objective if objective is not None else profile_objective(sensing))

    def backup(self, objective: Objective) -> None:
        """Every layer's values at the grid's points for ``objective``."""
        horizon, pts = self.sensing.base.horizon, self.grid.points
        self.objective = objective
        values = {mask: np.zeros(len(pts)) for mask in range(2 ** len(self.looks))}
        self.turns = [values]  # turns[j]: the layers with j turns to go
        for t in range(horizon - 1, -1, -1):
            act = self._act(values[0], pts @ objective.reward[t])
            values = self._layers(act, objective.looks[t])
            self.turns.append(values)

    def _locate(self, beliefs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        parts = [self.grid.simplex(beliefs[i:i + _CHUNK]) for i in range(0, len(beliefs), _CHUNK)]
        return (np.vstack([v for v, _ in parts]), np.vstack([w for _, w in parts]))

    @staticmethod
    def _interp(values: np.ndarray, vw: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        vertices, weights = vw
        return (values[vertices] * weights).sum(axis=1)

    def _act(self, after: np.ndarray, immediate: np.ndarray) -> np.ndarray:
        future = self.act.apply(after).reshape(immediate.shape)
        return (immediate + self.sensing.base.gamma * future).max(axis=1)

    def _layers(self, act: np.ndarray, costs: np.ndarray) -> dict[int, np.ndarray]:
        values: dict[int, np.ndarray] = {}
        for mask in _masks(len(self.looks)):
            best = act.copy()
            for j, weights in enumerate(self.looks):
                if not mask & (1 << j):
                    best = np.maximum(best, -costs[j] + weights.apply(values[mask | (1 << j)]))
            values[mask] = best
        return values

    def start(self) -> float:
        """The bound at the start, before the first every-turn reading, its costs paid."""
        p, post = self.sensing.start_readings()
        return sum(float(p[r]) * self.at(post[r]) for r in range(len(p)) if p[r] > 0) \
            - self.objective.offset

    def at(self, belief: np.ndarray, mask: int = 0) -> float:
        """The bound at ``belief`` (E,) after the first turn's every-turn reading, with the
        sensors of ``mask`` read: exact backups at the belief over the interpolated next
        turn (and over the exact layers after each look)."""
        base = self.sensing.base
        if base.horizon == 0:
            return 0.0
        joint = np.einsum("e,eaof->aof", belief, self.kernel)
        p = joint.sum(axis=2)
        safe = np.where(p > 0, p, 1.0)
        tau = np.where(p[..., None] > 0, joint / safe[..., None], belief[None, None, :])
        vw = self._locate(tau.reshape(-1, base.n_states))
        future = self._interp(self.turns[base.horizon - 1][0], vw).reshape(p.shape)
        best = float((belief @ self.objective.reward[0]
                      + base.gamma * (p * future).sum(axis=1)).max())
        for j, spec in enumerate(self.sensing.looks):
            if not mask & (1 << j):
                pj, post = _posteriors(belief[None], spec.rows)
                look = -float(self.objective.looks[0, j]) + sum(float(pj[0, r]) * self.at(post[0, r], mask | (1 << j))
                                        for r in range(pj.shape[1]) if pj[0, r] > 0)
                best = max(best, look)
        return best


#: The upper bound's grid: ``solve_pomdp``'s resolution while the every-turn sensors give at
#: most this many joint readings (one sensor of three levels), else ``FINE_UPPER // 2``: the
#: successors to locate grow with the readings, and the coarser grid's gap stays under 0.01%
#: of the value on the shipped profiles (0.1% is asked).
FINE_UPPER, FINE_READINGS = 96, 3


def upper_resolution_for(sensing: Sensing) -> int:
    """The upper bound's default grid: ``FINE_UPPER``, halved past ``FINE_READINGS`` joint
    every-turn readings."""
    return FINE_UPPER if sensing.n_readings <= FINE_READINGS else FINE_UPPER // 2


def solve_sensing(sensing: Sensing, resolution: int = 12,
                  upper_resolution: int | None = None, *, objective: Objective | None = None,
                  points: np.ndarray | None = None, upper: bool = True) -> SensingSolution:
    """The certified interval of the optimum with sensors (see the module): the lower bound by
    point-based backups over the grid of ``resolution``, the points of ``solve_pomdp`` and the
    start's posteriors (or the belief ``points`` given, (P, E)); the upper by the Freudenthal
    grid of ``upper_resolution`` (default: ``upper_resolution_for``), skipped without
    ``upper``. ``objective``: what to maximise (default: the profile's, ``profile_objective``)."""
    base = sensing.base
    kernel = sensing.observed()
    if upper_resolution is None:
        upper_resolution = upper_resolution_for(sensing)
    if objective is None:
        objective = profile_objective(sensing)
    if points is None:
        points = belief_points(sensing, resolution)
    n_e, m = base.n_states, len(sensing.looks)
    k = m + objective.n_parts
    after = Layer(np.zeros((1, n_e)), np.zeros(1, dtype=np.int64), np.zeros((1, k, n_e)))
    layers: list[dict[int, Layer]] = []
    for t in range(base.horizon - 1, -1, -1):
        act = _act_layer(sensing, kernel, after, points, base.gamma, objective.reward[t],
                         objective.parts[t])
        turn = _look_layers(sensing, act, points, objective.looks[t], objective.part_looks[t])
        layers.insert(0, turn)
        after = turn[0]
    weighted = sensing.every.T * base.start[None, :]  # (R, E): unnormalised posteriors
    first = after
    best = (weighted @ first.alphas.T).argmax(axis=1)  # (R,)
    lower = float(np.einsum("re,re->", weighted, first.alphas[best])) - objective.offset
    carried = np.einsum("re,rje->j", weighted, first.reads[best]) if k else np.zeros(0)
    reads, parts = carried[:m], carried[m:] - objective.part_offsets
    if not upper:
        return SensingSolution(lower, None, reads, layers, points, sensing, parts)
    bound = LayeredUpper(sensing, kernel, upper_resolution, objective).start()
    # Both bounds are exact computations in floating point: where they meet, rounding can put
    # the upper a few ulps below the lower; the interval is then the point.
    return SensingSolution(lower, max(bound, lower), reads, layers, points, sensing, parts)


@functools.lru_cache(maxsize=4)
def readings_solution(session) -> tuple[Sensing, SensingSolution]:
    """The sensing POMDP of a session model with every-turn readings (``session.sensed``,
    ``pwdsim.sim.model.readings``) and its certified solution, first session (kept for the
    last four, by identity: a learner's ``params``, ``memory`` and robot ask for it)."""
    from pwdsim.sim.model.pomdp import from_session

    sensed = session.sensed
    sensing = Sensing(from_session(sensed.base), np.ascontiguousarray(sensed.every),
                      float(sensed.cost), (), tuple(sensed.names), ())
    return sensing, solve_sensing(sensing)


def observed_belief(sensing: Sensing, solution: SensingSolution):
    """The every-turn part of ``solution`` (``SettingsError`` with on-request sensors: their
    looks are decisions a belief policy over actions cannot make) as the blind robot's
    objects: a ``Pomdp`` whose observation is the outcome and the next turn's joint reading
    (kernel (E, A, O * R, E), observation ``o * R + r``, ``Sensing.observed``) and a
    ``BeliefSolution`` of each turn's first layer (the vectors at a turn's start, after its
    readings; ``lower`` the value with the costs paid). Played from the start belief split
    by the first reading, it is the solver's policy."""
    from pwdsim.errors import SettingsError
    from pwdsim.sim.exact.belief import BeliefSolution
    from pwdsim.sim.model.pomdp import Pomdp

    if sensing.looks:
        raise SettingsError("a belief policy over questions cannot decide to look at an "
                            "on-request sensor (docs/sensing.md)")
    base = sensing.base
    names = tuple(f"{o}/{r}" for o in base.observations for r in sensing.every_readings)
    pomdp = Pomdp(sensing.observed(), base.reward, base.start, base.horizon, base.gamma,
                  base.states, base.actions, names)
    layers = [turn[0] for turn in solution.layers]
    return pomdp, BeliefSolution(solution.lower, solution.upper,
                                 [layer.alphas for layer in layers],
                                 [layer.tags for layer in layers], solution.points)


class ReadingRobot:
    """The blind robot with every-turn readings: ``pwdsim.sim.exact.belief.BeliefRobot``'s
    interface (``reset``, ``act``, ``observe``, ``belief``) plus ``read(r)``, the first turn's
    joint reading, which splits the start belief by Bayes' rule; each later reading comes
    with the outcome (``observe(action, o * R + r)``). ``pomdp`` and ``solution`` as
    ``observed_belief`` gives them, ``every`` (E, R) the joint reading's rows. With the
    solver's (``from_solution``) its expected session return is the solver's ``lower``."""

    def __init__(self, pomdp, solution, every: np.ndarray) -> None:
        from pwdsim.sim.exact.belief import BeliefRobot

        self.pomdp, self.solution, self.every = pomdp, solution, np.asarray(every)
        self._robot = BeliefRobot(pomdp, solution)
        self.reset()

    @classmethod
    def from_solution(cls, sensing: Sensing, solution: SensingSolution) -> ReadingRobot:
        """The robot that plays the certified solver's policy with the readings."""
        return cls(*observed_belief(sensing, solution), sensing.every)

    @property
    def belief(self) -> np.ndarray:
        return self._robot.belief

    def reset(self) -> None:
        """A new session: the start belief (before the first reading), turn 0."""
        self._robot.reset()

    def read(self, reading: int) -> None:
        """The first turn's joint every-turn reading ``reading`` (an index of R)."""
        joint = self._robot.belief * self.every[:, reading]
        total = float(joint.sum())
        if total > 0:
            self._robot.belief = joint / total

    def act(self, turn: int) -> int:
        return self._robot.act(turn)

    def observe(self, action: int, outcome: int) -> None:
        """Bayes' rule on observation ``outcome`` = o * R + r (the outcome, the next reading)."""
        self._robot.observe(action, outcome)
