"""The compiled simulation kernel: one replica's epochs of episodes on a ``DialogueModel``.

The loop is the general one: start in a state drawn from the start distribution; while the
state is not terminal, the learner selects an action, the next state is drawn from
``P[s, a]``, the reward ``R[s, a, s']`` is received and the learner updates. Nothing in it
assumes one step or one kind of learner; every random draw comes from the generator passed in.
This module imports numba; only the engine imports it, and only when a run simulates.

Its functions, like the learners', are declared through ``pwdsim.sim.jit.njit``, which
drops numba's cached machine code when any compiled source has changed since it was written,
so an edited learner is never run from an old compilation.
"""

from __future__ import annotations

import numpy as np

from pwdsim.sim.jit import njit
from pwdsim.sim.learners import dispatch


@njit(cache=True, inline="always")
def sample_next(cum, s, a, u):
    """The next state after action ``a`` in state ``s``: the first ``j`` with ``u < cum[s, a,
    j]``. ``cum``: (S, A, S), each row ending in exactly 1.0 (``pwdsim.sim.model.mdp.cumulative``);
    ``u`` in [0, 1)."""
    j = 0
    while u >= cum[s, a, j]:
        j += 1
    return j


@njit(cache=True)
def sample_row(cum_row, u):
    """The first index ``j`` with ``u < cum_row[j]``; ``cum_row``: (K,) ending in 1.0."""
    j = 0
    while u >= cum_row[j]:
        j += 1
    return j


@njit(cache=True, nogil=True)
def run_epochs(
    params, cum, reward, terminal, start, start_cum, fixed_start, observe, report_state,
    max_steps, gamma, episodes, q, stats, rng, out_return, out_v, out_updates, out_abs,
    out_greedy, gap, out_choice_regret,
):
    """Train a learner for ``E = out_return.shape[0]`` epochs of ``episodes`` episodes.
    S true states, O observations, A actions, K distinct episodes (sessions), T turns.

    Inputs: ``params`` the learner's ``Params`` (its type chooses the learner); ``cum``
    (K, S, A, S) cumulative transition rows, episode ``n`` of the replica (counted over all
    epochs from 0) using slice ``min(n, K - 1)`` (a person who declines across sessions; K = 1
    otherwise); ``reward`` (S, A, S); ``terminal`` (S,) bool; ``start`` (S,) and ``start_cum``
    (S,) the start distribution and its cumulative sums; ``fixed_start`` the start state when
    it is certain, else -1 (then one ``rng.random()`` draws it each episode); ``observe`` (T',
    S) int64 what the learner sees of true state ``s`` at step ``t``, read at row ``min(t, T'
    - 1)`` (T' = 1 and the identity on a model whose learner sees the state); ``report_state`` the start state whose greedy action is
    reported; ``max_steps`` T, the longest episode (a session's turns); ``gamma`` the discount
    of the reported return. ``q`` (O, A) and ``stats`` (O, A, N_STATS) are the learner's
    memory, changed in place. ``gap`` (K', T', S, A): ``V*_t(s) - Q*_t(s, a)``, what each
    choice forgoes against the exact optimum of its episode and step, indexed at ``min(n, K' -
    1)`` and ``min(t, T' - 1)`` (K' = T' = 1 for a stationary model).

    Outputs, per epoch, filled in place: ``out_return`` (E,) the mean return of its episodes;
    ``out_v`` (E,) ``sum_s start[s] max q[observe[0, s]]`` at its start (V(Question) on the
    paper's model); ``out_updates`` and ``out_abs`` (E,) the sum of the learner's changes to
    ``q`` and of their absolute values; ``out_greedy`` (E,) ``argmax q[observe[0,
    report_state]]`` at its end, ties to the lowest index; ``out_choice_regret`` (E,) the
    mean over its episodes of ``sum_t gamma^t gap[s_t, a_t]``, whose expectation is ``V*(start)
    - E[return]`` (the regret decomposition), without the outcomes' noise.

    The learner is told an episode is done at a terminal state or at its last step (a session
    ends after T turns: nothing follows to bootstrap from). Draws per step: the learner's, then
    one ``rng.random()`` for the next state.
    """
    n_sessions = cum.shape[0]
    gap_sessions = gap.shape[0]
    gap_steps = gap.shape[1]
    obs_steps = observe.shape[0]
    n_states = start.shape[0]
    n_done = 0
    for e in range(out_return.shape[0]):
        seen = 0.0
        for s0 in range(n_states):
            if start[s0] > 0.0:
                seen += start[s0] * np.max(q[observe[0, s0]])
        out_v[e] = seen
        total = 0.0
        updates = 0.0
        absolute = 0.0
        forgone = 0.0
        for _ in range(episodes):
            k = min(n_done, n_sessions - 1)
            kg = min(n_done, gap_sessions - 1)
            s = fixed_start
            if s < 0:
                s = sample_row(start_cum, rng.random())
            ret = 0.0
            discount = 1.0
            steps = 0
            while not terminal[s] and steps < max_steps:
                o = observe[min(steps, obs_steps - 1), s]
                a = dispatch.select(params, q, stats, o, rng)
                u = rng.random()
                s2 = 0
                while u >= cum[k, s, a, s2]:
                    s2 += 1
                r = reward[s, a, s2]
                last = steps + 1 >= max_steps
                o2 = observe[min(steps if last else steps + 1, obs_steps - 1), s2]
                change = dispatch.update(params, q, stats, o, a, r, o2, terminal[s2] or last)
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
        out_greedy[e] = np.argmax(q[observe[0, report_state]])


@njit(cache=True)
def count_outcomes(cum, s, a, n, rng, counts):
    """Draw ``n`` next states of action ``a`` in state ``s`` with the kernel's own sampler,
    adding them to ``counts`` (S,) int64. ``cum``: (S, A, S). For testing the sampler."""
    for _ in range(n):
        counts[sample_next(cum, s, a, rng.random())] += 1
