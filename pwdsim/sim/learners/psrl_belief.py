"""Posterior sampling (PSRL) over sessions with hidden engagement: learn the person, plan.

Why the name: this is posterior sampling for reinforcement learning (Osband, Russo and Van Roy
2013), not Thompson sampling of an action's value as ``thompson`` does: once per session (or
fewer, below) it draws a whole model of the person from its posterior and plays that model's
belief-space policy for the whole session.

Assumes: the number of engagement levels, that engagement is hidden and each turn's outcome
seen (``observe: outcome``), the reward of each outcome and each action's rate and difficulty
(the robot's own design), and the model's form: the outcome depends on the level and the
difficulty asked (no follow-up with probability 1 - rate), the next level on the level, the
outcome and the difficulty. It does not know the numbers.

Prior: independent Dirichlets over each response row ``(level, difficulty) -> (relevant,
irrelevant, none)``, each dynamics row ``(level, outcome, difficulty) -> next level`` and the
start row. Response rows are ``Dirichlet(1 + psrl_prior_strength * c)``, ``c`` the built-in
user of the person's stated cognition at that level (``users/<cognition>.yaml``, the paper's
tables; a flat row where it has no such level); dynamics and start rows are flat,
``Dirichlet(1, ..., 1)``, since no built-in user has dynamics. A centred response prior is also
what tells the levels apart: with a flat prior every level is alike, and so is every update
below, so the levels are never told apart.

Posterior: exact updating is intractable (each hidden turn multiplies the mixture's
components), so it is variational Bayes for hidden Markov models with Dirichlet rows (MacKay
1997; Beal 2003), with the posterior mean in place of the geometric mean in the E-step. At a
session's end a forward-backward pass over its turns under the posterior mean gives the
expected counts, which are added: the start row gets ``P(e_0 | session)``, the response row
(level, difficulty) of each turn with a follow-up ``P(e_t | session)`` (no follow-up says
nothing of the responses), the dynamics row (e_t, outcome_t, difficulty_t) the pair
``P(e_t, e_t+1 | session)``. Before each draw, ``psrl_sweeps`` sweeps re-count every session
kept under the current posterior (the posterior becomes the prior plus those counts: one EM
iteration on the counts each), since the counts of early sessions, taken under a poor model,
would otherwise stay (docs/hidden.md measures both). The levels it learns are identified
only as far as the outcomes tell them apart, not as the profile's.

Behaviour: at the first turn of a session, when the turns seen have grown by the factor
``psrl_resample`` since the last draw (at once at the start; then at 20, 40, 80, ... turns on
a 20-turn profile: the doubling schedule of lazy PSRL), or when the turns that asked some
difficulty exceed ``psrl_count_resample`` times their number at the last draw, it draws a
model from the posterior (one normalised gamma variate per entry of every row) and
plans on it: point-based value iteration (Pineau et al. 2003) over the ``psrl_grid``
resolution grid of the simplex and the sampled start belief, the same backup as
``pwdsim.sim.exact.belief.solve_pomdp`` without its reachable points and pruning, compiled. Each
turn it plays the action of the vector best at its belief under the sampled model, and filters
that belief after each outcome by Bayes' rule under the sampled model. The planner's loss
against the exact solver on the true model is measured in docs/hidden.md.

Why two criteria: they are the two of TSDE (Thompson sampling with dynamic episodes, Ouyang,
Gagrani, Nayyar and Jain 2017, "Learning unknown Markov decision processes: a Thompson
sampling approach"), which ends an episode when it is longer than the last one or when the
visits of some state-action pair have doubled since it began (the count criterion of UCRL2,
Jaksch, Ortner and Auer 2010); its regret bound needs both. Here the episodes grow by a
factor instead (lazy PSRL) and may end only at a session's start, and since the level is
hidden, the visible count of the rows the turns inform, (level, difficulty) and (level,
outcome, difficulty), is that of the difficulty asked. The count criterion is what ends a
draw that keeps asking a question it had seldom asked before (say [1.0, D] of a severe
person) within a few sessions, not at the next doubling of all turns; at most 3 log2(turns)
more draws, most of them early, when the sweeps are cheap.

The caregiver (a profile with a ``caregiver`` section, docs/caregiver.md): the call is the last
action, CG a fifth outcome of the kernel. Assumes, besides the above: that the call asks no
question, that its reward is the no-follow-up reward minus ``cost`` whatever happens (the
robot's design: known, read from the model's rewards), and the call's form: the caregiver
comes with a probability that does not depend on the level (``comes``), the level after a
visit does not depend on the level before it (``after``), the level after an unanswered call
may (``otherwise``, one row per level: a profile that leaves it out uses the no-follow-up
row of each level). It does not know those numbers: ``comes`` is a ``Dirichlet(1, 1)`` (a
flat Beta), ``after`` and each ``otherwise`` row a flat ``Dirichlet(1, ..., 1)``, as the
dynamics rows (no built-in user has a caregiver). A call's turn adds one to ``comes`` (came
or not: it is seen) and its pair ``P(e_t, e_t+1 | session)`` to ``after`` or to ``otherwise``
of ``e_t``; it says nothing of the responses. The planner and the filter use the call's rows
of the sampled kernel like any action's; the count criterion has a slot for the call's turns.

Advice (``--advice RATE,ACCURACY``, docs/caregiver.md): policy shaping (Griffith et al. 2013)
between its own action ``a`` and the caregiver's suggestion ``s``, when they differ. Its
policy is deterministic given the model it drew, so its own evidence of which is better is
taken from its posterior: over the model it plays and ``ADVICE_DRAWS`` more draws (made with
it), the value at its belief of playing each then following its plan (``lookahead``); ``P``,
the posterior probability that ``s`` is better, is Phi(mean / sd) of their difference. It
plays ``s`` with probability ``P C / (P C + (1 - P)(1 - C) / (A - 1))``, ``C`` the trust the
engine gives (the chance a suggestion is the caregiver's policy's action). So it follows a
sure caregiver (C = 1) always and an uninformative one (C = 1/A) with its own probability
``P`` (probability matching, as posterior sampling does); as its posterior narrows a
suggestion it knows to be worse is overridden, whatever C < 1. Without advice nothing of this
is drawn or kept.

Memory: ``q[0, a]`` the sampled model's value of asking ``a`` first at its start belief (the
reported action is its first question); the other rows 0. ``stats`` is one flat block (read
through ``stats.reshape(-1)``), laid out by ``layout``: the counters, the action tables, the
Dirichlet parameters, the belief, the sampled model, the grid, the vectors, the sessions
kept and scratch (and, with advice, the draws that weigh a suggestion).

Readings: on a profile with every-turn sensors (``observe: readings``) it sees ``o * R + r``
and takes each reading as evidence of the level, with the profile's rows or rows it learns
(``psrl_readings``); what that adds (blocks after the others, a planner over the
readings, a factor in the forward-backward pass) is in ``psrl_readings``. With the caregiver
too, the planner's outcomes include the call's CG; advice with readings is refused (its
``lookahead`` does not sum over the next reading).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from pwdsim.sim.jit import njit
from pwdsim.sim.learners.belief import check_session
from pwdsim.sim.learners.posterior import gamma_variate
from pwdsim.sim.learners import psrl_readings as readings

#: A session model's learner: ``params`` and ``memory`` are given the ``SessionModel``.
SESSIONS = True

#: The counters at the start of the flat memory: the turn of the session, the turns seen at
#: the last draw, the turns seen, the draws made.
TURN, DRAWN_AT, SEEN, DRAWS, STORED = range(5)

#: The most sessions it keeps for its sweeps (20 turns each: 9.6 MB); later ones are counted
#: once, as they end, and kept as counts.
CAPACITY = 30_000

#: Outcomes of a follow-up: no follow-up, relevant, irrelevant, none (``pwdsim.sim.model.pomdp.
#: OUTCOMES``); the kernel adds CG (``CG``) with the caregiver.
N_OUTCOMES = 4

#: Responses to a follow-up: relevant, irrelevant, none.
N_RESPONSES = 3

#: With advice: the posterior draws, besides the one it plays, that weigh a suggestion
#: (``better_probability``); drawn with it, at each new draw.
ADVICE_DRAWS = 16


class Params(NamedTuple):
    """Sizes, settings and the offsets of the flat memory (see ``layout``)."""

    n_levels: int
    n_actions: int
    n_difficulties: int
    n_turns: int
    n_points: int
    gamma: float
    resample: float
    count_resample: float
    strength: float
    sweeps: int
    rate: int
    difficulty: int
    reward: int
    resp: int
    dyn: int
    start: int
    acting: int
    s_resp: int
    s_dyn: int
    s_start: int
    kernel: int
    expected: int
    grid: int
    alphas: int
    actions: int
    counts: int
    history: int
    forward: int
    backward: int
    xi: int
    g: int
    vec: int
    best: int
    asked: int
    asked_at: int
    prior: int
    fresh: int
    extra: int
    sessions: int
    size: int
    posterior: int
    capacity: int
    # the caregiver call (``call_model``) and advice (``select_advised``); at the end, so
    # that the fields above keep their places
    n_outcomes: int  # the kernel's outcomes: 4, or 5 with the call (CG last)
    call: int  # the call's action index (the last), or -1 without a caregiver
    n_asked: int  # the counters of ``asked``: one per difficulty, and one for the call
    c_dir: int  # the call's Dirichlet rows: comes (2), after (E), otherwise (E, E)
    s_call: int  # their draw
    draws: int  # the posterior draws kept for weighing advice (0 without advice)
    ensemble: int  # their kernels (draws, E, A, O, E) and expected rewards (draws, E, A)
    # every-turn readings (``psrl_readings``): their blocks follow all of the above
    n_readings: int
    learn_readings: bool
    r_every: int
    r_dir: int
    r_prior: int
    r_fresh: int
    r_extra: int
    r_g: int
    r_hist: int
    r_sessions: int
    reading_strength: float


def layout(n_levels: int, n_actions: int, n_difficulties: int, n_turns: int,
           n_points: int, capacity: int, call: bool = False,
           draws: int = 0) -> dict[str, int]:
    """The offsets of each block of the flat memory, and its ``size``. E levels, A actions,
    D difficulties, O = 4 outcomes, T turns, P points: ``rate`` (A,), ``difficulty`` (A,)
    index, ``reward`` (A, O); the Dirichlet parameters ``resp`` (E, D, 3), ``dyn`` (E, O, D,
    E), ``start`` (E,); the belief under the sampled model ``acting`` (E,); the sampled rows
    ``s_resp``, ``s_dyn``, ``s_start``; the sampled model's ``kernel`` (E, A, O, E) and
    ``expected`` reward (E, A); the ``grid`` (P, E), its last point the sampled start; the
    vectors ``alphas`` (T, P, E) and their ``actions`` (T, P), the first ``counts[t]`` of turn
    t distinct; this session's ``history`` (T, 2) of (action, outcome), and scratch for its
    pass, ``forward``, ``backward`` (T, E), ``xi`` (T, E, E); scratch ``g`` (A, O, P, E),
    ``vec``, ``best`` (E,); the turns that asked each difficulty, ``asked`` (D,), and their
    number at the last draw, ``asked_at`` (D,); the prior ``prior``, a sweep's new counts
    ``fresh`` and the counts of the sessions not kept ``extra``, each laid out as ``resp``,
    ``dyn``, ``start`` are (``posterior`` numbers); the sessions kept, ``sessions``
    (capacity, T, 2).

    With the caregiver call (``call``; ``call_model``), A counts the call, the kernel, the
    rewards and ``g`` have O' = 5 outcomes (CG last), the call's Dirichlet rows ``c_dir``
    (2 + E + E * E) follow ``start`` (and are part of the posterior, so of ``prior``,
    ``fresh``, ``extra``), their draw is ``s_call``, and ``asked``, ``asked_at`` have a slot
    for the call (D + 1). With advice (``draws`` > 0; ``select_advised``), ``ensemble``
    holds that many more posterior draws' kernels and expected rewards."""
    e, a, d, t, p, o = n_levels, n_actions, n_difficulties, n_turns, n_points, N_OUTCOMES
    ko = o + 1 if call else o  # the kernel's outcomes
    c = 2 + e + e * e if call else 0
    n_asked = d + 1 if call else d
    sizes = [("rate", a), ("difficulty", a), ("reward", a * ko),
             ("resp", e * d * N_RESPONSES),
             ("dyn", e * o * d * e), ("start", e), ("c_dir", c), ("acting", e),
             ("s_resp", e * d * N_RESPONSES), ("s_dyn", e * o * d * e), ("s_start", e),
             ("s_call", c),
             ("kernel", e * a * ko * e), ("expected", e * a), ("grid", p * e),
             ("alphas", t * p * e), ("actions", t * p), ("counts", t), ("history", 2 * t),
             ("forward", t * e),
             ("backward", t * e), ("xi", t * e * e), ("g", a * ko * p * e), ("vec", e),
             ("best", e), ("asked", n_asked), ("asked_at", n_asked)]
    posterior = e * d * N_RESPONSES + e * o * d * e + e + c
    sizes += [("prior", posterior), ("fresh", posterior), ("extra", posterior),
              ("sessions", capacity * 2 * t),
              ("ensemble", draws * (e * a * ko * e + e * a))]
    offsets, at = {}, 5
    for name, n in sizes:
        offsets[name] = at
        at += n
    offsets["size"] = at
    offsets["posterior"] = posterior
    offsets["capacity"] = capacity
    offsets.update(n_outcomes=ko, call=a - 1 if call else -1, n_asked=n_asked, draws=draws)
    return offsets


def params(settings, model=None) -> Params:
    """The sizes of ``model`` (a ``SessionModel``) and the settings ``gamma``,
    ``psrl_resample``, ``psrl_count_resample``, ``psrl_prior_strength``, ``psrl_sweeps`` and
    ``psrl_grid``."""
    from pwdsim.sim.exact.belief import simplex_grid
    from pwdsim.vocab import DIFFICULTIES

    check_session("psrl-belief", settings, model)
    from pwdsim.errors import SettingsError
    from pwdsim.sim.learners.belief import reading_rows
    from pwdsim.sim.model.caregiver import has_call

    e = len(model.levels)
    n_r = reading_rows(model).shape[1]
    advised = getattr(settings, "advice", None) is not None
    if n_r > 1 and advised:
        raise SettingsError(
            "psrl-belief does not yet combine every-turn readings with a caregiver's advice: "
            "its weighing of a suggestion looks one turn ahead without the next reading. Train "
            "it with advice on the profile without its sensors section, or here without advice "
            "(docs/caregiver.md, docs/sensing.md)")
    p = len(simplex_grid(e, int(settings.psrl_grid))) + 1 + (n_r if n_r > 1 else 0)
    capacity = min(int(settings.epochs) * int(settings.episodes_per_epoch), CAPACITY)
    draws = ADVICE_DRAWS if advised else 0
    kept = capacity if settings.psrl_sweeps > 0 else 0
    offsets = layout(e, model.n_actions, len(DIFFICULTIES), model.turns, p, kept,
                     has_call(model), draws)
    offsets.update(readings.readings_layout(offsets["size"], e, model.n_actions, p,
                                            model.turns, n_r, kept, offsets["n_outcomes"]))
    return Params(e, model.n_actions, len(DIFFICULTIES), model.turns, p, float(settings.gamma),
                  float(settings.psrl_resample), float(settings.psrl_count_resample),
                  float(settings.psrl_prior_strength),
                  int(settings.psrl_sweeps), **offsets, n_readings=n_r,
                  learn_readings=settings.psrl_readings == "learned",
                  reading_strength=float(settings.psrl_reading_strength))


def prior_centre(model) -> np.ndarray | None:
    """(E, D, 3): the built-in user of ``model``'s cognition (its responses by level), NaN
    rows for levels it lacks; None when there is no built-in user of that cognition."""
    from pwdsim.profiles.builtin import builtin_profiles
    from pwdsim.profiles.check import load_profile

    path = builtin_profiles().get(model.cognition)
    if path is None:
        return None
    user = load_profile(path)
    return np.array([user.table(lvl) if lvl in user.levels else np.full((3, 3), np.nan)
                     for lvl in model.levels])


def memory(params: Params, model) -> tuple[np.ndarray, np.ndarray]:
    """``q`` (5, A) zeros and ``stats`` (5, A, k), the flat memory of ``layout`` with the
    prior."""
    from pwdsim.vocab import DIFFICULTIES

    p = params
    strength = p.strength
    n_obs, n_a = model.n_observations, model.n_actions
    per_row = -(-p.size // (n_obs * n_a))
    flat = np.zeros(n_obs * n_a * per_row)
    flat[p.rate:p.rate + n_a] = [rate for rate, _ in model.actions]
    flat[p.difficulty:p.difficulty + n_a] = [  # the call's slot of ``asked`` is D
        DIFFICULTIES.index(d) if i != p.call else p.n_difficulties
        for i, (_, d) in enumerate(model.actions)]
    own = model if getattr(model, "sensed", None) is None else model.sensed.base
    o = p.n_outcomes  # the rewards of a turn from level 0 (they depend on the outcome only)
    flat[p.reward:p.reward + n_a * o] = own.reward[0, :, 1:1 + o].ravel()
    resp = np.ones((p.n_levels, p.n_difficulties, N_RESPONSES))
    centre = prior_centre(model)
    if centre is not None and strength > 0:
        resp += strength * np.nan_to_num(centre, nan=0.0)
    flat[p.resp:p.dyn] = resp.ravel()
    flat[p.dyn:p.start] = 1.0
    flat[p.start:p.c_dir] = 1.0
    flat[p.c_dir:p.acting] = 1.0  # the call's rows: flat, as the dynamics' (no user has them)
    flat[p.prior:p.prior + p.posterior] = flat[p.resp:p.resp + p.posterior]
    grid = _grid_of(p)
    flat[p.grid:p.grid + grid.size] = grid.ravel()
    if p.n_readings > 1:
        _readings_memory(flat, p, model)
    return np.zeros((n_obs, n_a)), flat.reshape(n_obs, n_a, per_row)


def _readings_memory(flat: np.ndarray, p: Params, model) -> None:
    """The reading blocks (``psrl_readings``): the given rows, or the learned rows' prior
    (and its mean as the rows in use until the first draw)."""
    from pwdsim.sim.learners.belief import reading_rows
    from pwdsim.sim.model.readings import seen_readings

    size = p.n_levels * seen_readings(model)
    prior = readings.reading_prior(model.sensed.names, model.levels, p.reading_strength)
    if p.learn_readings:
        flat[p.r_dir:p.r_dir + size] = prior.ravel()
        flat[p.r_prior:p.r_prior + size] = prior.ravel()
        rows = prior / prior.sum(axis=1, keepdims=True)
    else:
        rows = reading_rows(model)
    flat[p.r_every:p.r_every + size] = rows.ravel()


def _grid_of(params: Params) -> np.ndarray:
    """The grid (P, E): the simplex grid whose size is P - 1, then the start slot (uniform
    until a model is drawn)."""
    from math import comb

    from pwdsim.sim.exact.belief import simplex_grid

    e = params.n_levels
    slots = params.n_readings if params.n_readings > 1 else 0  # the start's posteriors
    r = 0
    while comb(r + e - 1, e - 1) < params.n_points - 1 - slots:
        r += 1
    return np.vstack([simplex_grid(e, r), np.full((1 + slots, e), 1.0 / e)])


@njit(cache=True, inline="always")
def _draw_row(flat, src, dst, n, rng):
    """A Dirichlet draw with parameters ``flat[src:src + n]`` into ``flat[dst:dst + n]``."""
    total = 0.0
    for i in range(n):
        x = gamma_variate(rng, flat[src + i])
        flat[dst + i] = x
        total += x
    for i in range(n):
        flat[dst + i] /= total


@njit(cache=True)
def draw_model(flat, p, rng):
    """Draw a model from the posterior into the sampled rows and build its ``kernel`` (E, A,
    O, E) ``P(o, f | e, a)`` and ``expected`` reward (E, A); the grid's last point becomes its
    start belief. With the caregiver, the call's rows are drawn last (``call_model``)."""
    e_n, d_n, o_n, ko = p.n_levels, p.n_difficulties, N_OUTCOMES, p.n_outcomes
    for row in range(e_n * d_n):
        _draw_row(flat, p.resp + row * N_RESPONSES, p.s_resp + row * N_RESPONSES, N_RESPONSES,
                  rng)
    for row in range(e_n * o_n * d_n):
        _draw_row(flat, p.dyn + row * e_n, p.s_dyn + row * e_n, e_n, rng)
    _draw_row(flat, p.start, p.s_start, e_n, rng)
    for e in range(e_n):
        flat[p.grid + (p.n_points - 1) * e_n + e] = flat[p.s_start + e]
        for a in range(p.n_actions):
            if a == p.call:
                continue
            rate = flat[p.rate + a]
            d = int(flat[p.difficulty + a])
            mean = 0.0
            for o in range(o_n):
                if o == 0:
                    po = 1.0 - rate
                else:
                    po = rate * flat[p.s_resp + (e * d_n + d) * N_RESPONSES + o - 1]
                mean += po * flat[p.reward + a * ko + o]
                dyn = p.s_dyn + ((e * o_n + o) * d_n + d) * e_n
                row = p.kernel + ((e * p.n_actions + a) * ko + o) * e_n
                for f in range(e_n):
                    flat[row + f] = po * flat[dyn + f]
            flat[p.expected + e * p.n_actions + a] = mean
    if p.call >= 0:
        draw_call(flat, p, rng)


# --- the caregiver call: the model's 13th action and CG outcome --------------------------------
#
# ``c_dir`` holds, in this order, ``comes`` (2: the caregiver came, did not), ``after`` (E: the
# level after a visit) and ``otherwise`` (E, E: the level after an unanswered call, by the
# level the turn started at). The same layout holds for the draw (``s_call``) and in the
# posterior's copies (``prior``, ``fresh``, ``extra``: it follows ``start`` in each).

#: The caregiver's outcome in the kernel's and the history's outcomes (after NF, RR, IR, NR).
CG = N_OUTCOMES


@njit(cache=True)
def draw_call(flat, p, rng):
    """Draw the call's rows (``comes``, ``after``, ``otherwise``) into ``s_call`` and build
    the call's ``kernel`` rows, ``P(CG, f | e) = comes after(f)`` and ``P(NF, f | e) = (1 -
    comes) otherwise(e, f)``, and its ``expected`` reward (the reward of NF and of CG: the
    robot's known price of a call)."""
    e_n, ko, a = p.n_levels, p.n_outcomes, p.call
    _draw_row(flat, p.c_dir, p.s_call, 2, rng)
    _draw_row(flat, p.c_dir + 2, p.s_call + 2, e_n, rng)
    for e in range(e_n):
        _draw_row(flat, p.c_dir + 2 + (1 + e) * e_n, p.s_call + 2 + (1 + e) * e_n, e_n, rng)
    comes = flat[p.s_call]
    for e in range(e_n):
        row = p.kernel + (e * p.n_actions + a) * ko * e_n
        for f in range(e_n):
            flat[row + CG * e_n + f] = comes * flat[p.s_call + 2 + f]
            flat[row + f] = (1.0 - comes) * flat[p.s_call + 2 + (1 + e) * e_n + f]
        flat[p.expected + e * p.n_actions + a] = (
            (1.0 - comes) * flat[p.reward + a * ko] + comes * flat[p.reward + a * ko + CG])


@njit(cache=True, inline="always")
def outcome_probability(flat, p, resp, e, a, o):
    """P(outcome ``o`` | level ``e``, action ``a``) under the mean of the Dirichlets at
    ``flat[resp:]`` (``response_probability``); for the call, the mean of ``comes`` (the
    call's rows follow ``start`` wherever the posterior is copied: ``resp + (c_dir - resp)``),
    the same at every level."""
    if a != p.call:
        return response_probability(flat, p, resp, e, a, o)
    c = resp + (p.c_dir - p.resp)
    came = flat[c] / (flat[c] + flat[c + 1])
    return came if o == CG else 1.0 - came


@njit(cache=True, inline="always")
def next_row(flat, p, resp, dyn, e, a, o):
    """The offset of the Dirichlet row of the next level after level ``e``, action ``a`` and
    outcome ``o``, in the posterior copy whose response rows are at ``resp`` and dynamics rows
    at ``dyn``: the dynamics row (e, o, difficulty) of a follow-up; ``after`` after a visit;
    ``otherwise[e]`` after an unanswered call."""
    e_n = p.n_levels
    if a != p.call:
        return dyn + ((e * N_OUTCOMES + o) * p.n_difficulties + int(flat[p.difficulty + a])) * e_n
    c = resp + (p.c_dir - p.resp)
    return c + 2 if o == CG else c + 2 + (1 + e) * e_n


@njit(cache=True)
def plan(flat, p, q):
    """Point-based value iteration on the sampled model over the grid, backward over the
    turns: each point's vector and action per turn (``alphas``, ``actions``). ``q[0, a]``
    becomes the value at the start point of asking ``a`` first."""
    e_n, a_n, o_n, n_p = p.n_levels, p.n_actions, p.n_outcomes, p.n_points
    for t in range(p.n_turns - 1, -1, -1):
        last = t == p.n_turns - 1
        nxt = p.alphas + (t + 1) * n_p * e_n
        n_next = 0 if last else int(flat[p.counts + t + 1])
        if not last:  # g[a, o, i, e] = gamma sum_f K[e, a, o, f] alpha_{t+1, i}(f)
            for a in range(a_n):
                for o in range(o_n):
                    for i in range(n_next):
                        for e in range(e_n):
                            row = p.kernel + ((e * a_n + a) * o_n + o) * e_n
                            v = 0.0
                            for f in range(e_n):
                                v += flat[row + f] * flat[nxt + i * e_n + f]
                            flat[p.g + ((a * o_n + o) * n_p + i) * e_n + e] = p.gamma * v
        for j in range(n_p):
            point = p.grid + j * e_n
            best_value = -np.inf
            best_action = 0
            for a in range(a_n):
                value = readings.backup(flat, p, p.g, a, o_n, n_next, point, last)
                if t == 0 and j == n_p - 1:
                    q[0, a] = value
                if value > best_value:
                    best_value = value
                    best_action = a
                    for e in range(e_n):
                        flat[p.best + e] = flat[p.vec + e]
            # keep the vector unless an identical one (the same plan) is kept already
            readings.keep_vector(flat, p, t, j, n_p, e_n, best_action)


@njit(cache=True, inline="always")
def due(flat, p):
    """Whether a new model is due at this session's start: at the first; once the turns seen
    have grown by ``resample`` since the last draw; or (with ``count_resample`` > 0) once the
    turns that asked some difficulty exceed ``count_resample`` times their number at the last
    draw (TSDE's second criterion: see the module's docstring)."""
    if flat[DRAWS] == 0.0 or flat[SEEN] >= p.resample * flat[DRAWN_AT]:
        return True
    if p.count_resample > 0.0:
        for d in range(p.n_asked):
            if flat[p.asked + d] > p.count_resample * flat[p.asked_at + d]:
                return True
    return False


@njit(cache=True, inline="always")
def _start_session(q, flat, p, rng):
    """A session begins: draw and plan when due; the belief to the sampled start."""
    if due(flat, p):
        for _ in range(p.sweeps if flat[STORED] > 0 else 0):
            sweep(flat, p)
        draw_ensemble(flat, p, rng)  # with advice only, before the model it plays
        draw_model(flat, p, rng)
        if p.n_readings > 1:
            readings.draw_readings(flat, p, rng)
            readings.plan_readings(flat, p, q)
        else:
            plan(flat, p, q)
        flat[DRAWN_AT] = flat[SEEN]
        flat[DRAWS] += 1.0
        for d in range(p.n_asked):
            flat[p.asked_at + d] = flat[p.asked + d]
    flat[TURN] = 0.0
    for e in range(p.n_levels):
        flat[p.acting + e] = flat[p.s_start + e]


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """The sampled model's policy at the current turn and acting belief; observation ``s ==
    0`` (Q) starts a session. ``q``: (5, A), ``stats``: the flat memory."""
    p = params
    flat = stats.reshape(stats.size)
    _observe_first(q, flat, p, s, rng)
    return planned_action(flat, p)


@njit(cache=True, inline="always")
def _observe_first(q, flat, p, s, rng):
    """On a session's first turn (observation ``s < R``: Q, with the first reading ``s``
    when there are readings), start the session and read the first reading."""
    if s < p.n_readings:
        _start_session(q, flat, p, rng)
        if p.n_readings > 1:
            readings.read(flat, p, p.acting, s)
            flat[p.r_hist] = s


@njit(cache=True, inline="always")
def planned_action(flat, p):
    """The sampled model's policy at the current turn and acting belief: the action of the
    vector best there."""
    t = min(int(flat[TURN]), p.n_turns - 1)
    e_n = p.n_levels
    best = -np.inf
    choice = 0
    for j in range(int(flat[p.counts + t])):
        base = p.alphas + (t * p.n_points + j) * e_n
        v = 0.0
        for e in range(e_n):
            v += flat[base + e] * flat[p.acting + e]
        if v > best:
            best = v
            choice = j
    return int(flat[p.actions + t * p.n_points + choice])


@njit(cache=True, inline="always")
def response_probability(flat, p, resp, e, a, o):
    """P(outcome ``o`` | level ``e``, action ``a``): under the mean of the Dirichlet response
    rows at ``flat[resp:]``, or, with ``resp < 0``, the sampled rows."""
    rate = flat[p.rate + a]
    if o == 0:
        return 1.0 - rate
    row = (e * p.n_difficulties + int(flat[p.difficulty + a])) * N_RESPONSES
    if resp >= 0:
        return rate * flat[resp + row + o - 1] / (
            flat[resp + row] + flat[resp + row + 1] + flat[resp + row + 2])
    return rate * flat[p.s_resp + row + o - 1]


@njit(cache=True)
def learn_session(flat, p, hist, n, src_resp, src_dyn, src_start, dst_resp, dst_dyn,
                  dst_start):
    """One session's expected counts: the forward-backward pass over its ``n`` turns
    (``flat[hist:]`` (n, 2): each turn's action and outcome) under the mean of the
    Dirichlets at ``src_resp``, ``src_dyn``, ``src_start`` (``forward``, ``backward``
    (n, E) and ``xi`` (n - 1, E, E) as scratch), then the counts added to those at
    ``dst_*`` (which may be the same: every posterior is computed before any is added):
    the start row gets ``P(e_0 | session)``, the response row of (level, difficulty) at each
    turn with a follow-up ``P(e_t | session)``, the dynamics row of (e_t, outcome_t,
    difficulty_t) the pair ``P(e_t, e_t+1 | session)``. A call's turn (``outcome_probability``,
    ``next_row``) adds one to ``comes`` (came or not: the same at every level) and its pair to
    ``after`` or ``otherwise``; it says nothing of the responses."""
    e_n, d_n = p.n_levels, p.n_difficulties
    fw, bw = p.forward, p.backward
    rhist = readings.history_of(p, hist)
    total = 0.0
    for e in range(e_n):
        total += flat[src_start + e]
    for e in range(e_n):
        flat[p.vec + e] = flat[src_start + e] / total  # the prior of e_0
    for t in range(n):  # forward, normalised at each turn
        a = int(flat[hist + 2 * t])
        o = int(flat[hist + 2 * t + 1])
        norm = 0.0
        for e in range(e_n):
            x = flat[p.vec + e] * (outcome_probability(flat, p, src_resp, e, a, o)
                                   * readings.likelihood(flat, p, rhist, t, e))
            flat[fw + t * e_n + e] = x
            norm += x
        for e in range(e_n):
            flat[fw + t * e_n + e] /= norm
        for f in range(e_n):
            flat[p.vec + f] = 0.0
        for e in range(e_n):
            dyn = next_row(flat, p, src_resp, src_dyn, e, a, o)
            row = 0.0
            for f in range(e_n):
                row += flat[dyn + f]
            for f in range(e_n):
                flat[p.vec + f] += flat[fw + t * e_n + e] * flat[dyn + f] / row
    for e in range(e_n):
        flat[bw + (n - 1) * e_n + e] = 1.0
    for t in range(n - 2, -1, -1):  # backward, normalised at each turn
        a = int(flat[hist + 2 * t])
        o = int(flat[hist + 2 * t + 1])
        a2 = int(flat[hist + 2 * t + 2])
        o2 = int(flat[hist + 2 * t + 3])
        for f in range(e_n):
            flat[p.best + f] = (outcome_probability(flat, p, src_resp, f, a2, o2)
                                * readings.likelihood(flat, p, rhist, t + 1, f)
                                * flat[bw + (t + 1) * e_n + f])
        norm = 0.0
        for e in range(e_n):
            dyn = next_row(flat, p, src_resp, src_dyn, e, a, o)
            row = 0.0
            x = 0.0
            for f in range(e_n):
                row += flat[dyn + f]
                x += flat[dyn + f] * flat[p.best + f]
            flat[bw + t * e_n + e] = x / row
            norm += x / row
        for e in range(e_n):
            flat[bw + t * e_n + e] /= norm
    xi = p.xi
    for t in range(n - 1):  # the pairs, before any count changes the means
        a = int(flat[hist + 2 * t])
        o = int(flat[hist + 2 * t + 1])
        a2 = int(flat[hist + 2 * t + 2])
        o2 = int(flat[hist + 2 * t + 3])
        for f in range(e_n):
            flat[p.best + f] = (outcome_probability(flat, p, src_resp, f, a2, o2)
                                * readings.likelihood(flat, p, rhist, t + 1, f)
                                * flat[bw + (t + 1) * e_n + f])
        norm = 0.0
        for e in range(e_n):
            dyn = next_row(flat, p, src_resp, src_dyn, e, a, o)
            row = 0.0
            for f in range(e_n):
                row += flat[dyn + f]
            for f in range(e_n):
                x = flat[fw + t * e_n + e] * flat[dyn + f] / row * flat[p.best + f]
                flat[xi + (t * e_n + e) * e_n + f] = x
                norm += x
        for k in range(e_n * e_n):
            flat[xi + t * e_n * e_n + k] /= norm
    for t in range(n):  # the levels' posteriors, into backward
        norm = 0.0
        for e in range(e_n):
            norm += flat[fw + t * e_n + e] * flat[bw + t * e_n + e]
        for e in range(e_n):
            flat[bw + t * e_n + e] = flat[fw + t * e_n + e] * flat[bw + t * e_n + e] / norm
    for t in range(n):  # the counts
        a = int(flat[hist + 2 * t])
        o = int(flat[hist + 2 * t + 1])
        d = int(flat[p.difficulty + a])
        if a == p.call:
            flat[dst_resp + (p.c_dir - p.resp) + (0 if o == CG else 1)] += 1.0
        for e in range(e_n):
            g = flat[bw + t * e_n + e]
            if t == 0:
                flat[dst_start + e] += g
            if o > 0 and a != p.call:
                flat[dst_resp + (e * d_n + d) * N_RESPONSES + o - 1] += g
            if t + 1 < n:
                dyn = next_row(flat, p, dst_resp, dst_dyn, e, a, o)
                for f in range(e_n):
                    flat[dyn + f] += flat[xi + (t * e_n + e) * e_n + f]
    readings.count(flat, p, rhist, n, readings.counts_of(p, dst_resp))


@njit(cache=True)
def end_session(flat, p, n):
    """A session of ``n`` turns ended: its counts, by one pass under the current posterior
    mean, added to the posterior (and to ``extra`` when it cannot be kept for the sweeps);
    kept in ``sessions`` while there is room."""
    if p.sweeps > 0 and flat[STORED] < p.capacity and n == p.n_turns:
        kept = p.sessions + int(flat[STORED]) * 2 * p.n_turns
        for k in range(2 * n):
            flat[kept + k] = flat[p.history + k]
        readings.keep(flat, p, int(flat[STORED]))
        flat[STORED] += 1.0
    elif p.sweeps > 0:
        learn_session(flat, p, p.history, n, p.resp, p.dyn, p.start, p.extra,
                      p.extra + (p.dyn - p.resp), p.extra + (p.start - p.resp))
    learn_session(flat, p, p.history, n, p.resp, p.dyn, p.start, p.resp, p.dyn, p.start)


@njit(cache=True)
def sweep(flat, p):
    """One sweep of variational Bayes over every session kept: the posterior becomes the
    prior, plus the counts of the sessions not kept, plus each kept session's expected
    counts under the current posterior mean (one EM iteration on the Dirichlets' counts)."""
    m = p.posterior
    for k in range(m):
        flat[p.fresh + k] = flat[p.prior + k] + flat[p.extra + k]
    dyn = p.fresh + (p.dyn - p.resp)
    start = p.fresh + (p.start - p.resp)
    readings.sweep_start(flat, p)
    for i in range(int(flat[STORED])):
        learn_session(flat, p, p.sessions + i * 2 * p.n_turns, p.n_turns, p.resp, p.dyn,
                      p.start, p.fresh, dyn, start)
    for k in range(m):
        flat[p.resp + k] = flat[p.fresh + k]
    readings.sweep_end(flat, p)


# --- the caregiver's advice (docs/caregiver.md) ---------------------------------------------------

#: It can use a caregiver's suggestions (``select_advised``).
ADVICE = True


@njit(cache=True)
def draw_ensemble(flat, p, rng):
    """``p.draws`` posterior draws (``draw_model``), each one's ``kernel`` and ``expected``
    copied into its slot of ``ensemble``; none without advice (the draws are then those of a
    run before advice existed). The model it plays is drawn after them."""
    n_k = p.n_levels * p.n_actions * p.n_outcomes * p.n_levels
    n_r = p.n_levels * p.n_actions
    for k in range(p.draws):
        draw_model(flat, p, rng)
        at = p.ensemble + k * (n_k + n_r)
        for i in range(n_k):
            flat[at + i] = flat[p.kernel + i]
        for i in range(n_r):
            flat[at + n_k + i] = flat[p.expected + i]


@njit(cache=True, inline="always")
def lookahead(flat, p, kernel, expected, t, a):
    """The value at the acting belief of playing ``a`` at turn ``t`` under the model whose
    kernel and expected rewards are at ``flat[kernel:]``, ``flat[expected:]``, then following
    the played model's plan (its vectors of turn ``t + 1``): ``sum_e b(e) r(e, a) + gamma
    sum_o max_i alpha_{t+1,i} . sum_e b(e) K(e, a, o, .)``."""
    e_n, a_n, ko = p.n_levels, p.n_actions, p.n_outcomes
    value = 0.0
    for e in range(e_n):
        value += flat[p.acting + e] * flat[expected + e * a_n + a]
    if t + 1 >= p.n_turns:
        return value
    n_next = int(flat[p.counts + t + 1])
    nxt = p.alphas + (t + 1) * p.n_points * e_n
    for o in range(ko):
        for f in range(e_n):
            flat[p.vec + f] = 0.0
        for e in range(e_n):
            row = kernel + ((e * a_n + a) * ko + o) * e_n
            for f in range(e_n):
                flat[p.vec + f] += flat[p.acting + e] * flat[row + f]
        top = -np.inf
        for i in range(n_next):
            v = 0.0
            for f in range(e_n):
                v += flat[nxt + i * e_n + f] * flat[p.vec + f]
            top = max(top, v)
        value += p.gamma * (top if n_next > 0 else 0.0)
    return value


@njit(cache=True)
def better_probability(flat, p, suggestion, own):
    """The learner's posterior probability that ``suggestion`` is better than its ``own``
    action here: over the model it plays and the ``draws`` of ``ensemble``, the difference
    of their ``lookahead`` values has mean m and standard deviation s, and the probability is
    Phi(m / s) (a normal approximation of the posterior of the difference; 1, 1/2 or 0 by the
    sign of m when every draw agrees)."""
    t = min(int(flat[TURN]), p.n_turns - 1)
    n_k = p.n_levels * p.n_actions * p.n_outcomes * p.n_levels
    n_r = p.n_levels * p.n_actions
    total = 0.0
    square = 0.0
    n = p.draws + 1
    for k in range(n):
        if k == 0:
            kernel, expected = p.kernel, p.expected
        else:
            kernel = p.ensemble + (k - 1) * (n_k + n_r)
            expected = kernel + n_k
        d = (lookahead(flat, p, kernel, expected, t, suggestion)
             - lookahead(flat, p, kernel, expected, t, own))
        total += d
        square += d * d
    mean = total / n
    var = max(square - n * mean * mean, 0.0) / max(n - 1, 1)
    if var <= 0.0:
        return 1.0 if mean > 0.0 else (0.5 if mean == 0.0 else 0.0)
    return 0.5 * math.erfc(-mean / math.sqrt(2.0 * var))


@njit(cache=True, inline="always")
def shaped_choice(flat, p, own, suggestion, consistency, rng):
    """Policy shaping (Griffith et al. 2013) between its ``own`` action and the caregiver's
    ``suggestion``: the learner's probability that each is the better, ``P`` for the
    suggestion (``better_probability``) and ``1 - P`` for its own, times the advice's
    likelihood that each is the best, ``C`` (``consistency``) and ``(1 - C) / (A - 1)``; the
    action is drawn from the normalised product. Its own action when they agree, the
    suggestion when C = 1, each without a draw; else one ``rng.random()``."""
    if suggestion == own:
        return own
    if consistency >= 1.0:
        return suggestion
    better = better_probability(flat, p, suggestion, own)
    follow = better * consistency
    stay = (1.0 - better) * (1.0 - consistency) / (p.n_actions - 1)
    if follow + stay <= 0.0:
        return own
    return suggestion if rng.random() * (follow + stay) < follow else own


@njit(cache=True, inline="always")
def select_advised(q, stats, s, suggestion, consistency, params, rng):
    """Its own planned action (``select``) shaped by the caregiver's ``suggestion``
    (``shaped_choice``); a session's first observation starts it (``select``)."""
    p = params
    flat = stats.reshape(stats.size)
    _observe_first(q, flat, p, s, rng)
    return shaped_choice(flat, p, planned_action(flat, p), suggestion, consistency, rng)


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """Learn from outcome ``s2`` (1..4: NF, RR, IR, NR; 5: CG, with the caregiver), filter the
    acting belief under the sampled model, count the turn; returns 0 (``q`` changes only when
    it plans)."""
    p = params
    flat = stats.reshape(stats.size)
    o = s2 // p.n_readings - 1  # with readings s2 = (o + 1) R + r
    t = min(int(flat[TURN]), p.n_turns - 1)
    flat[p.history + 2 * t] = a
    flat[p.history + 2 * t + 1] = o
    e_n = p.n_levels
    total = 0.0
    for f in range(e_n):
        flat[p.vec + f] = 0.0
    for e in range(e_n):
        be = flat[p.acting + e]
        row = p.kernel + ((e * p.n_actions + a) * p.n_outcomes + o) * e_n
        for f in range(e_n):
            flat[p.vec + f] += be * flat[row + f]
    for f in range(e_n):
        total += flat[p.vec + f]
    if total > 0.0:
        for f in range(e_n):
            flat[p.acting + f] = flat[p.vec + f] / total
    if p.n_readings > 1:  # the next turn's reading
        readings.read(flat, p, p.acting, s2 % p.n_readings)
        if t + 1 < p.n_turns:
            flat[p.r_hist + t + 1] = s2 % p.n_readings
    flat[TURN] += 1.0
    flat[SEEN] += 1.0
    flat[p.asked + int(flat[p.difficulty + a])] += 1.0
    if done:
        end_session(flat, p, t + 1)
        flat[TURN] = 0.0
    return 0.0


def sampled_pomdp(params: Params, stats, session):
    """The model last drawn, as a ``pwdsim.sim.model.pomdp.Pomdp``, and its planned policy as a
    ``BeliefSolution`` (``lower``: its value at its own start belief; ``upper``: NaN)."""
    from pwdsim.sim.model.pomdp import OUTCOMES, Pomdp
    from pwdsim.sim.exact.belief import BeliefSolution

    p = params
    flat = np.asarray(stats).reshape(-1)
    own = session if getattr(session, "sensed", None) is None else session.sensed.base
    e, a, t, n = p.n_levels, p.n_actions, p.n_turns, p.n_points
    o = p.n_outcomes
    kernel = flat[p.kernel:p.kernel + e * a * o * e].reshape(e, a, o, e)
    pomdp = Pomdp(kernel.copy(), flat[p.expected:p.expected + e * a].reshape(e, a).copy(),
                  flat[p.s_start:p.s_start + e].copy(), t, p.gamma, session.levels,
                  session.actions, OUTCOMES if p.call < 0 else tuple(own.outcomes[1:]))
    alphas = flat[p.alphas:p.alphas + t * n * e].reshape(t, n, e)
    actions = flat[p.actions:p.actions + t * n].reshape(t, n).astype(np.int64)
    counts = flat[p.counts:p.counts + t].astype(np.int64)
    kept = [alphas[k, :counts[k]].copy() for k in range(t)]
    start = kept[0] @ pomdp.start
    solution = BeliefSolution(float(start.max()), float("nan"), kept,
                              [actions[k, :counts[k]].copy() for k in range(t)],
                              flat[p.grid:p.grid + n * e].reshape(n, e).copy())
    return pomdp, solution


def robot(params: Params, q, stats, session):
    """The robot this learner is after training: its last drawn model's belief and policy
    (``pwdsim.sim.exact.belief.BeliefRobot``; with readings,
    ``pwdsim.sim.exact.sensing.ReadingRobot`` on the drawn model and rows), for ``pwdsim
    session``; its expected return on the person is not known exactly (None)."""
    from pwdsim.sim.exact.belief import BeliefRobot

    pomdp, solution = sampled_pomdp(params, stats, session)
    if params.n_readings <= 1:
        return BeliefRobot(pomdp, solution), None
    from pwdsim.sim.exact.sensing import ReadingRobot
    from pwdsim.sim.model.pomdp import Pomdp

    p = params
    flat = np.asarray(stats).reshape(-1)
    every = flat[p.r_every:p.r_every + p.n_levels * p.n_readings].reshape(p.n_levels, -1)
    kernel = (pomdp.kernel[:, :, :, None, :] * every.T[None, None, None, :, :])
    names = tuple(f"{o}/{r}" for o in pomdp.observations for r in session.sensed.names)
    observed = Pomdp(np.ascontiguousarray(kernel.reshape(*kernel.shape[:2], -1, p.n_levels)),
                     pomdp.reward, pomdp.start, pomdp.horizon, pomdp.gamma, pomdp.states,
                     pomdp.actions, names)
    return ReadingRobot(observed, solution, every.copy()), None
