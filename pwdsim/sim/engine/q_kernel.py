"""Q-learning's own kernel: the general kernel's numbers, bit for bit, about four times faster.

``pwdsim.sim.engine.kernel.run_epochs`` runs any learner through the learner contract (``select``
and ``update`` taking the generator). Q-learning, the paper's agent and the one most runs
train, gets this dedicated version of the same loop. It draws the same uniforms in the same
order, does the same arithmetic in the same order, and so gives the same numbers bit for bit
(a test compares the two on one-step models, longer dialogues, random starts and sessions);
what differs is only how the work is laid out:

- **the generator inlined**: the replica's PCG64 runs in the loop itself
  (``pwdsim.sim.engine.pcg64``), the same doubles numpy's ``rng.random()`` gives, one per draw as
  before, without a call through a function pointer each; the ``Generator`` is left where
  the general kernel leaves it. (Drawing blocks of uniforms into a reused buffer with
  ``rng.random()`` was measured first: it still paid one call per double.)
- **the greedy action kept up to date**: for each observation the highest value, the first
  action reaching it and the highest value of the others (``best``, ``first``, ``second``),
  changed after each update in O(1); the row is scanned again (``_rescan``) only when the
  greedy action falls to the runner-up, a tie forms, or the runner-up itself loses value.
  The greedy choice, the bootstrap ``max q[o']``, V(start) and the reported greedy action
  read them instead of scanning every action; a tie (``second == best``) is resolved by
  ``_tied`` as the general kernel resolves it. Beside saving the scan, the branches become
  predictable: the greedy action's value going up or down (a coin flip each step, which
  the scan's bookkeeping had to branch on) rarely changes which action leads. Measured:
  this took the one-step kernel from about 1.5 to about 3.5 times the general kernel's
  rate.
- **per-action outcome tables**: for each (episode slice, state, action) only the outcomes
  of positive probability, with their cumulative probabilities, next states and rewards
  (``outcome_tables``); the outcome is the number of thresholds at or below the draw, counted
  without branches over a fixed width (the first index whose threshold exceeds the draw, as
  the general kernel's scan finds it, since thresholds are non-decreasing).
- **a one-step path**: when every episode is one step from a certain start (the paper's
  model), the loop has no inner loop, no discount and no next observation.

The loop's pieces are written out in it, not called as inlined helpers: numba's
``inline="always"`` of helpers taking the row arrays made the loop three to four times
slower (measured: 6 against 23 M episodes per second for the same code), and plain calls
cost as much; only what runs rarely (``_rescan``, ``_tied``) is a function. What the two
paths share is therefore repeated, and a test holds both to the general kernel.

Its functions are declared through ``pwdsim.sim.jit.njit``, ``nogil``: replicas run in
threads (``pwdsim.sim.engine.threads``).
"""

from __future__ import annotations

import numpy as np

from pwdsim.sim.jit import njit
from pwdsim.sim.engine.pcg64 import advance, replica_states
from pwdsim.sim.engine.tables import Outcomes, Outputs

#: Threshold of a padding entry of the outcome tables: above every draw in [0, 1).
PAD = 2.0


def outcome_tables(cum: np.ndarray, reward: np.ndarray) -> Outcomes:
    """The outcomes of positive probability of each (slice k, state s, action a), for
    sampling, as ``Outcomes``: ``thresholds`` (K, S, A, M) their cumulative probabilities,
    padded with ``PAD``; ``following`` (K, S, A, M) int64 their next states; ``rewards`` (K,
    S, A, M) their rewards ``R[s, a, s']``. ``cum``: (K, S, A, S) as
    ``pwdsim.sim.model.mdp.cumulative`` makes it (each row 1.0 from its last positive entry
    on); ``reward`` (S, A, S). M is the most outcomes of positive probability of any row (at
    least 1).

    A zero-probability entry repeats the threshold before it (or is 0 first, or 1.0 after the
    last positive one), so it is never the first threshold above a draw: dropping it leaves
    every draw's outcome unchanged."""
    n_k, n_s, n_a, _ = cum.shape
    previous = np.concatenate([np.zeros((n_k, n_s, n_a, 1)), cum[..., :-1]], axis=-1)
    positive = cum > previous
    width = max(int(positive.sum(axis=-1).max()), 1)
    thresholds = np.full((n_k, n_s, n_a, width), PAD)
    following = np.zeros((n_k, n_s, n_a, width), dtype=np.int64)
    rewards = np.zeros((n_k, n_s, n_a, width))
    for k, s, a in np.ndindex(n_k, n_s, n_a):
        nxt = np.flatnonzero(positive[k, s, a])
        thresholds[k, s, a, : nxt.size] = cum[k, s, a, nxt]
        following[k, s, a, : nxt.size] = nxt
        rewards[k, s, a, : nxt.size] = reward[s, a, nxt]
    return Outcomes(thresholds, following, rewards)


@njit(cache=True)
def _rescan(q, o, best, first, second):
    """Set ``best[o]``, ``first[o]`` and ``second[o]`` from row ``o`` of ``q`` (O, A): its
    highest value, the first action with it, and the highest value of the other actions
    (``-inf`` if there are none; equal to ``best[o]`` when several actions tie for it). Not
    inlined: it runs only when the greedy action loses its lead, or a tie or the runner-up
    changes."""
    n_actions = q.shape[1]
    b = q[o, 0]
    f = 0
    for a in range(1, n_actions):
        if q[o, a] > b:
            b = q[o, a]
            f = a
    runner_up = -np.inf
    for a in range(n_actions):
        if a != f and q[o, a] > runner_up:
            runner_up = q[o, a]
    best[o] = b
    first[o] = f
    second[o] = runner_up


@njit(cache=True)
def _tied(q, o, b, u):
    """The greedy action one uniform ``u`` picks when several actions of row ``o`` of ``q``
    tie for its highest value ``b``: the ``min(floor(u k), k - 1)``-th of the ``k`` tied
    ones, in index order, as ``pwdsim.sim.learners.tabular.greedy_uniform_ties`` picks it."""
    n_actions = q.shape[1]
    count = 0
    for a in range(n_actions):
        count += q[o, a] == b
    k = min(int(u * count), count - 1)
    for a in range(n_actions):
        if q[o, a] == b:
            if k == 0:
                return a
            k -= 1
    return -1  # unreachable: b is in the row


@njit(cache=True, nogil=True)
def run_q_learning(params, tables, outcomes, scalars, q, state, out):
    """``pwdsim.sim.engine.kernel.run_epochs`` for Q-learning (``params`` its ``Params``), with
    the model's transitions read from its ``Outcomes`` (``outcome_tables``: (K, S, A, M))
    instead of ``tables.cum`` and ``tables.reward``, and the generator as its PCG64 ``state``
    (4,) uint64 (``pwdsim.sim.engine.seeding.pcg64_state``), advanced in place. Every other
    argument and every output as ``run_epochs``'s; the same draws, in the same order (one
    ``rng.random()`` each).

    The loop (``_run``) takes the arrays one by one: reading them from the tuples inside it
    cost the session path about 4% of its rate (paired timings); here they are read once
    per replica.
    """
    _run(params.epsilon, params.alpha, params.gamma, outcomes.thresholds, outcomes.following,
         outcomes.rewards, tables.terminal, tables.start, tables.start_cum, tables.observe,
         tables.gap, scalars.fixed_start, scalars.report_state, scalars.max_steps,
         scalars.gamma, scalars.episodes, q, state, out.average_return, out.v_question,
         out.sum_updates, out.sum_abs_updates, out.choice_regret, out.greedy)


@njit(cache=True, nogil=True)
def _run(epsilon, alpha, gamma_q, thresholds, following, rewards, terminal, start, start_cum,
         observe, gap, fixed_start, report_state, max_steps, gamma, episodes, q, state,
         out_return, out_v, out_updates, out_abs, out_choice_regret, out_greedy):
    """``run_q_learning``'s loop, its arguments the fields of its tuples."""
    n_sessions = thresholds.shape[0]
    width = thresholds.shape[3]
    gap_sessions = gap.shape[0]
    gap_steps = gap.shape[1]
    obs_steps = observe.shape[0]
    n_states = start.shape[0]
    n_obs, n_actions = q.shape
    hi, lo, inc_hi, inc_lo = state[0], state[1], state[2], state[3]
    # Per observation: the highest value, the first action with it, the runner-up's value.
    best = np.empty(n_obs)
    first = np.empty(n_obs, dtype=np.int64)
    second = np.empty(n_obs)
    for o in range(n_obs):
        _rescan(q, o, best, first, second)
    one_step = max_steps == 1 and fixed_start >= 0 and not terminal[fixed_start]
    n_done = 0
    for e in range(out_return.shape[0]):
        seen = 0.0
        for s0 in range(n_states):
            if start[s0] > 0.0:
                seen += start[s0] * best[observe[0, s0]]
        out_v[e] = seen
        total = 0.0
        updates = 0.0
        absolute = 0.0
        forgone = 0.0
        if one_step:  # the paper's model: one step from a certain start, then the end
            s = fixed_start
            o = observe[0, s]
            for _ in range(episodes):
                ks = min(n_done, n_sessions - 1)
                hi, lo, u = advance(hi, lo, inc_hi, inc_lo)
                if u < epsilon:
                    hi, lo, u = advance(hi, lo, inc_hi, inc_lo)
                    a = min(int(u * n_actions), n_actions - 1)
                elif second[o] < best[o]:
                    a = first[o]
                else:  # several greedy actions: the k-th of them, in index order
                    hi, lo, u = advance(hi, lo, inc_hi, inc_lo)
                    a = _tied(q, o, best[o], u)
                hi, lo, u = advance(hi, lo, inc_hi, inc_lo)
                j = 0
                for i in range(width):
                    j += thresholds[ks, s, a, i] <= u
                target = rewards[ks, s, a, j]
                old = q[o, a]
                change = alpha * (target - old)
                new = old + change
                q[o, a] = new
                if a == first[o]:
                    if new > second[o]:
                        best[o] = new
                    else:
                        _rescan(q, o, best, first, second)
                elif new > best[o]:
                    second[o] = best[o]
                    best[o] = new
                    first[o] = a
                elif new > second[o] and new != best[o]:
                    second[o] = new
                elif new == best[o] or (old == second[o] and new < old):
                    _rescan(q, o, best, first, second)
                updates += change
                absolute += abs(change)
                total += target
                forgone += gap[min(n_done, gap_sessions - 1), 0, s, a]
                n_done += 1
        else:
            for _ in range(episodes):
                ks = min(n_done, n_sessions - 1)
                kg = min(n_done, gap_sessions - 1)
                s = fixed_start
                if s < 0:
                    hi, lo, u = advance(hi, lo, inc_hi, inc_lo)
                    s = 0
                    while u >= start_cum[s]:
                        s += 1
                ret = 0.0
                discount = 1.0
                steps = 0
                while not terminal[s] and steps < max_steps:
                    o = observe[min(steps, obs_steps - 1), s]
                    hi, lo, u = advance(hi, lo, inc_hi, inc_lo)
                    if u < epsilon:
                        hi, lo, u = advance(hi, lo, inc_hi, inc_lo)
                        a = min(int(u * n_actions), n_actions - 1)
                    elif second[o] < best[o]:
                        a = first[o]
                    else:  # several greedy actions: the k-th of them, in index order
                        hi, lo, u = advance(hi, lo, inc_hi, inc_lo)
                        a = _tied(q, o, best[o], u)
                    hi, lo, u = advance(hi, lo, inc_hi, inc_lo)
                    j = 0
                    for i in range(width):
                        j += thresholds[ks, s, a, i] <= u
                    s2 = following[ks, s, a, j]
                    r = rewards[ks, s, a, j]
                    target = r
                    if not (terminal[s2] or steps + 1 >= max_steps):
                        target += gamma_q * best[observe[min(steps + 1, obs_steps - 1), s2]]
                    old = q[o, a]
                    change = alpha * (target - old)
                    new = old + change
                    q[o, a] = new
                    if a == first[o]:
                        if new > second[o]:
                            best[o] = new
                        else:
                            _rescan(q, o, best, first, second)
                    elif new > best[o]:
                        second[o] = best[o]
                        best[o] = new
                        first[o] = a
                    elif new > second[o] and new != best[o]:
                        second[o] = new
                    elif new == best[o] or (old == second[o] and new < old):
                        _rescan(q, o, best, first, second)
                    updates += change
                    absolute += abs(change)
                    ret += discount * r
                    forgone += discount * gap[kg, min(steps, gap_steps - 1), s, a]
                    discount *= gamma
                    s = s2
                    steps += 1
                total += ret
                n_done += 1
        out_return[e] = total / episodes
        out_updates[e] = updates
        out_abs[e] = absolute
        out_choice_regret[e] = forgone / episodes
        out_greedy[e] = first[observe[0, report_state]]
    state[0] = hi
    state[1] = lo


@njit(cache=True, nogil=True)
def run_q_learning_replicas(params, tables, outcomes, scalars, q0, run_words, first, out,
                            out_final_v, out_final_q):
    """``run_q_learning`` for replicas ``first..first+n-1`` in one call: replica ``first + i``
    from ``q0`` (O, A) on its own PCG64 (``replica_states`` of the root seed's ``run_words``),
    its outputs in row i of ``out`` (``Outputs`` of (n, E) arrays), ``out_final_v[i]`` the
    highest value of ``q[observe[0, report_state]]`` at its end and ``out_final_q[i]`` (O, A)
    its ``q``. Python is not entered between replicas, so threads running other parts keep
    running."""
    states = np.empty((out_final_v.shape[0], 4), dtype=np.uint64)
    replica_states(run_words, first, states)
    q = np.empty_like(q0)
    o = tables.observe[0, scalars.report_state]
    for i in range(states.shape[0]):
        q[:, :] = q0
        row = Outputs(out.average_return[i], out.v_question[i], out.sum_updates[i],
                      out.sum_abs_updates[i], out.choice_regret[i], out.greedy[i])
        run_q_learning(params, tables, outcomes, scalars, q, states[i], row)
        out_final_v[i] = q[o].max()
        out_final_q[i] = q
