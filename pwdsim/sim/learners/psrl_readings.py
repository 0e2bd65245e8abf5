"""psrl-belief's every-turn readings: the blocks and steps it adds on a profile with sensors.

On a session model with every-turn readings seen (``pwdsim.sim.model.readings``: observation
``o * R + r``, R joint readings), ``psrl_belief`` takes each reading as evidence of the level
at its turn, independent of everything else given the level (the profile format's
semantics), through the rows ``every`` (E, R): ``psrl_readings: given``, the profile's rows
(the sensor is the robot's own, calibrated instrument); ``learned``, a Dirichlet per level
over the R joint readings, ``Dirichlet(1 + psrl_reading_strength at the reading that names
the level)``, learned with the person (one joint row per level: the sensors' independence
given the level is not used when there are several). Where the readings enter:

- the acting belief: the first turn's reading splits the drawn start belief
  (``b(e) every[e, r]``, normalised: ``read``), each later one follows the outcome's filter;
- the planner (``plan_readings``): the point-based backup of ``psrl_belief.plan`` over the
  observations (outcome, next reading), ``K[e, a, (o, r), f] = K[e, a, o, f] every[f, r]``
  (the outcomes the kernel's: CG among them with the caregiver's call),
  as the certified solver folds the readings into the observation
  (``pwdsim.sim.model.sensing.Sensing.observed``), at the grid, the drawn start and its R
  posteriors after the first reading (``q[r, a]``: the value there of asking ``a`` first);
- the posterior (``likelihood``, ``count``): each turn's forward-backward factor gains
  ``P(r_t | e_t)``; with learned rows the reading counts ``P(e_t | session)`` go to row
  ``(e_t, r_t)``, and the sweeps recount them as they recount the rest.

Without readings (R = 1) none of this runs and every block is empty: the learner is
``psrl_belief``'s as before, draw for draw. ``psrl_belief`` keeps its signatures: the
reading blocks of a history or of a set of counts are found from the blocks it passes
(``history_of``, ``counts_of``).
"""

from __future__ import annotations

import numpy as np

from pwdsim.sim.jit import njit
from pwdsim.sim.learners.posterior import gamma_variate

def readings_layout(at: int, n_levels: int, n_actions: int, n_points: int, n_turns: int,
                    n_readings: int, capacity: int, n_outcomes: int = 4) -> dict[str, int]:
    """The reading blocks after ``at`` (``psrl_belief.layout``'s size): the rows in use
    ``r_every`` (E, R); the Dirichlet parameters ``r_dir``, their prior ``r_prior``, a sweep's
    new counts ``r_fresh`` and the counts of sessions not kept ``r_extra`` (E, R each); the
    planner's scratch ``r_g`` (A, O R, P, E), O the kernel's outcomes (4, or 5 with the
    caregiver's CG); this session's readings ``r_hist`` (T,) and the kept sessions'
    ``r_sessions`` (capacity, T); and the new ``size``. All empty when R = 1."""
    e, r = n_levels, n_readings
    sizes = [("r_every", e * r), ("r_dir", e * r), ("r_prior", e * r), ("r_fresh", e * r),
             ("r_extra", e * r), ("r_g", n_actions * n_outcomes * r * n_points * e),
             ("r_hist", n_turns), ("r_sessions", capacity * n_turns)]
    offsets = {}
    for name, n in sizes:
        offsets[name] = at
        at += n if r > 1 else 0
    offsets["size"] = at
    return offsets


def reading_prior(names: tuple[str, ...], levels: tuple[str, ...], strength: float
                  ) -> np.ndarray:
    """(E, R): ``1 + strength`` at the joint reading that names each level (every sensor
    reading it: ``"low"``, or ``"low+low"`` for two sensors), 1 elsewhere."""
    prior = np.ones((len(levels), len(names)))
    for e, level in enumerate(levels):
        for r, name in enumerate(names):
            if all(part == level for part in name.split("+")):
                prior[e, r] += strength
    return prior


@njit(cache=True, inline="always")
def _row_total(flat, src, e, n_r):
    total = 0.0
    for r in range(n_r):
        total += flat[src + e * n_r + r]
    return total


@njit(cache=True)
def draw_readings(flat, p, rng):
    """After ``psrl_belief.draw_model``: with learned rows, a draw of each level's row from
    ``r_dir`` into ``r_every``; then the grid's R slots before the drawn start become the
    start's posteriors after each first reading."""
    e_n, n_r = p.n_levels, p.n_readings
    if p.learn_readings:
        for e in range(e_n):
            total = 0.0
            for r in range(n_r):
                x = gamma_variate(rng, flat[p.r_dir + e * n_r + r])
                flat[p.r_every + e * n_r + r] = x
                total += x
            for r in range(n_r):
                flat[p.r_every + e * n_r + r] /= total
    start = p.grid + (p.n_points - 1) * e_n
    for r in range(n_r):
        slot = p.grid + (p.n_points - 1 - n_r + r) * e_n
        total = 0.0
        for e in range(e_n):
            total += flat[start + e] * flat[p.r_every + e * n_r + r]
        for e in range(e_n):
            if total > 0.0:
                flat[slot + e] = flat[start + e] * flat[p.r_every + e * n_r + r] / total
            else:
                flat[slot + e] = flat[start + e]


@njit(cache=True, inline="always")
def read(flat, p, belief, r):
    """Bayes' rule on reading ``r`` of the belief at ``flat[belief:]`` under ``r_every``
    (unchanged when the reading has probability 0 there)."""
    e_n, n_r = p.n_levels, p.n_readings
    total = 0.0
    for e in range(e_n):
        total += flat[belief + e] * flat[p.r_every + e * n_r + r]
    if total > 0.0:
        for e in range(e_n):
            flat[belief + e] = flat[belief + e] * flat[p.r_every + e * n_r + r] / total


@njit(cache=True)
def plan_readings(flat, p, q):
    """``psrl_belief.plan`` with the readings: point-based value iteration on the drawn model
    over the observations (outcome o, next reading r), ``g[a, o R + r, i, e] = gamma sum_f
    K[e, a, o, f] every[f, r] alpha_{t+1, i}(f)``; each point's vector and action per turn.
    ``q[r, a]`` becomes the value of asking ``a`` first at the start's posterior after the
    first reading r."""
    e_n, a_n, n_p, n_r = p.n_levels, p.n_actions, p.n_points, p.n_readings
    k_n = p.n_outcomes  # the kernel's outcomes: 4, or 5 with the call's CG
    o_n = k_n * n_r
    for t in range(p.n_turns - 1, -1, -1):
        last = t == p.n_turns - 1
        nxt = p.alphas + (t + 1) * n_p * e_n
        n_next = 0 if last else int(flat[p.counts + t + 1])
        if not last:
            for a in range(a_n):
                for o in range(k_n):
                    for r in range(n_r):
                        for i in range(n_next):
                            for e in range(e_n):
                                row = p.kernel + ((e * a_n + a) * k_n + o) * e_n
                                v = 0.0
                                for f in range(e_n):
                                    v += (flat[row + f] * flat[p.r_every + f * n_r + r]
                                          * flat[nxt + i * e_n + f])
                                flat[p.r_g + ((a * o_n + o * n_r + r) * n_p + i) * e_n + e] = \
                                    p.gamma * v
        for j in range(n_p):
            point = p.grid + j * e_n
            best_value = -np.inf
            best_action = 0
            for a in range(a_n):
                value = backup(flat, p, p.r_g, a, o_n, n_next, point, last)
                slot = j - (n_p - 1 - n_r)
                if t == 0 and 0 <= slot < n_r:
                    q[slot, a] = value
                if value > best_value:
                    best_value = value
                    best_action = a
                    for e in range(e_n):
                        flat[p.best + e] = flat[p.vec + e]
            keep_vector(flat, p, t, j, n_p, e_n, best_action)


@njit(cache=True, inline="always")
def backup(flat, p, g, a, o_n, n_next, point, last):
    """The backup of action ``a`` at the grid point at ``flat[point:]`` (E,): into ``p.vec``
    (E,) the expected reward plus, unless it is the ``last`` turn, for each of the ``o_n``
    observations the next turn's vector (of ``n_next``) best there, from ``g`` (A, o_n, P, E)
    at offset ``g``; returns that vector's value at the point. The planners of
    ``psrl_belief.plan`` (observations: the outcomes) and ``plan_readings`` (outcome and
    reading pairs) share it."""
    e_n, a_n, n_p = p.n_levels, p.n_actions, p.n_points
    for e in range(e_n):
        flat[p.vec + e] = flat[p.expected + e * a_n + a]
    if not last:
        for o in range(o_n):
            top = -np.inf
            pick = 0
            for i in range(n_next):
                base = g + ((a * o_n + o) * n_p + i) * e_n
                v = 0.0
                for e in range(e_n):
                    v += flat[base + e] * flat[point + e]
                if v > top:
                    top = v
                    pick = i
            base = g + ((a * o_n + o) * n_p + pick) * e_n
            for e in range(e_n):
                flat[p.vec + e] += flat[base + e]
    value = 0.0
    for e in range(e_n):
        value += flat[p.vec + e] * flat[point + e]
    return value


@njit(cache=True, inline="always")
def keep_vector(flat, p, t, j, n_p, e_n, best_action):
    """Keep the vector at ``p.best`` (E,) and its action among turn ``t``'s vectors
    (``alphas`` (T, P, E), ``actions`` (T, P), the first ``counts[t]`` distinct), unless an
    identical one (the same plan) is kept already; ``j`` the grid point it was backed up at
    (the first, ``j == 0``, starts the turn afresh). The planners of ``psrl_belief.plan`` and
    ``plan_readings`` both end each point's backup with it."""
    kept = int(flat[p.counts + t]) if j > 0 else 0
    same = False
    for i in range(kept):
        other = p.alphas + (t * n_p + i) * e_n
        same = True
        for e in range(e_n):
            if flat[other + e] != flat[p.best + e]:
                same = False
                break
        if same:
            break
    if not same:
        out = p.alphas + (t * n_p + kept) * e_n
        for e in range(e_n):
            flat[out + e] = flat[p.best + e]
        flat[p.actions + t * n_p + kept] = best_action
        kept += 1
    flat[p.counts + t] = kept


@njit(cache=True, inline="always")
def history_of(p, hist):
    """The readings block of the history at ``hist``: this session's (``history``) or kept
    session i's (``sessions + i 2T``)."""
    if hist == p.history:
        return p.r_hist
    return p.r_sessions + ((hist - p.sessions) // (2 * p.n_turns)) * p.n_turns


@njit(cache=True, inline="always")
def counts_of(p, dst_resp):
    """The reading counts that go with the response counts at ``dst_resp``: the posterior's
    (``resp``), the sessions not kept (``extra``) or a sweep's (``fresh``)."""
    if dst_resp == p.extra:
        return p.r_extra
    if dst_resp == p.fresh:
        return p.r_fresh
    return p.r_dir


@njit(cache=True, inline="always")
def likelihood(flat, p, rhist, t, e):
    """``P(r_t | e)``, the reading of turn ``t`` at level ``e``: the given rows, or the mean of
    the learned Dirichlet row (1 without readings)."""
    if p.n_readings <= 1:
        return 1.0
    n_r = p.n_readings
    r = int(flat[rhist + t])
    if p.learn_readings:
        return flat[p.r_dir + e * n_r + r] / _row_total(flat, p.r_dir, e, n_r)
    return flat[p.r_every + e * n_r + r]


@njit(cache=True)
def count(flat, p, rhist, n, dst):
    """With learned rows, ``P(e_t | session)`` (``backward`` once ``learn_session`` has made it
    the levels' posteriors) added to row ``(e_t, r_t)`` of the counts at ``dst``."""
    if p.n_readings <= 1 or not p.learn_readings:
        return
    n_r, e_n = p.n_readings, p.n_levels
    for t in range(n):
        r = int(flat[rhist + t])
        for e in range(e_n):
            flat[dst + e * n_r + r] += flat[p.backward + t * e_n + e]


@njit(cache=True)
def keep(flat, p, slot):
    """This session's readings into kept session ``slot``'s block."""
    if p.n_readings <= 1:
        return
    for t in range(p.n_turns):
        flat[p.r_sessions + slot * p.n_turns + t] = flat[p.r_hist + t]


@njit(cache=True)
def sweep_start(flat, p):
    """A sweep begins: the reading counts start from the prior and the sessions not kept."""
    if p.n_readings <= 1 or not p.learn_readings:
        return
    for k in range(p.n_levels * p.n_readings):
        flat[p.r_fresh + k] = flat[p.r_prior + k] + flat[p.r_extra + k]


@njit(cache=True)
def sweep_end(flat, p):
    """A sweep ends: its reading counts become the posterior."""
    if p.n_readings <= 1 or not p.learn_readings:
        return
    for k in range(p.n_levels * p.n_readings):
        flat[p.r_dir + k] = flat[p.r_fresh + k]
