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
    j]``. ``cum``: (S, A, S), each row ending in exactly 1.0 (``pwdsim.sim.mdp.cumulative``);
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


@njit(cache=True)
def run_epochs(
    params, cum, reward, terminal, start_cum, fixed_start, report_state, max_steps,
    gamma, episodes, q, stats, rng, out_return, out_v, out_updates, out_abs, out_greedy,
    gap, out_choice_regret,
):
    """Train a learner for ``E = out_return.shape[0]`` epochs of ``episodes`` episodes.
    S states, A actions.

    Inputs: ``params`` the learner's ``Params`` (its type chooses the learner); ``cum``
    (S, A, S) cumulative transition rows; ``reward`` (S, A, S); ``terminal`` (S,) bool; ``start_cum`` (S,)
    cumulative start distribution; ``fixed_start`` the start state when it is certain, else -1
    (then one ``rng.random()`` draws it each episode); ``report_state`` the state whose value is
    reported (V(Question)); ``max_steps`` the longest episode; ``gamma`` the discount of the
    reported return. ``q`` (S, A) and ``stats`` (S, A, N_STATS) are the learner's memory,
    changed in place. ``gap`` (S, A): ``V*(s) - Q*(s, a)``, what each choice forgoes against
    the exact optimum (0 for optimal actions and at terminal states).

    Outputs, per epoch, filled in place: ``out_return`` (E,) the mean return of its episodes;
    ``out_v`` (E,) ``max q[report_state]`` at its start; ``out_updates`` and ``out_abs`` (E,)
    the sum of the learner's changes to ``q`` and of their absolute values; ``out_greedy`` (E,)
    ``argmax q[report_state]`` at its end, ties to the lowest index; ``out_choice_regret`` (E,)
    the mean over its episodes of ``sum_t gamma^t gap[s_t, a_t]``, whose expectation is
    ``V*(start) - E[return]`` (the regret decomposition), without the outcomes' noise.

    Draws per step: the learner's, then one ``rng.random()`` for the next state.
    """
    for e in range(out_return.shape[0]):
        out_v[e] = np.max(q[report_state])
        total = 0.0
        updates = 0.0
        absolute = 0.0
        forgone = 0.0
        for _ in range(episodes):
            s = fixed_start
            if s < 0:
                s = sample_row(start_cum, rng.random())
            ret = 0.0
            discount = 1.0
            steps = 0
            while not terminal[s] and steps < max_steps:
                a = dispatch.select(params, q, stats, s, rng)
                s2 = sample_next(cum, s, a, rng.random())
                r = reward[s, a, s2]
                change = dispatch.update(params, q, stats, s, a, r, s2, terminal[s2])
                updates += change
                absolute += abs(change)
                ret += discount * r
                forgone += discount * gap[s, a]
                discount *= gamma
                s = s2
                steps += 1
            total += ret
        out_return[e] = total / episodes
        out_updates[e] = updates
        out_abs[e] = absolute
        out_choice_regret[e] = forgone / episodes
        out_greedy[e] = np.argmax(q[report_state])


@njit(cache=True)
def count_outcomes(cum, s, a, n, rng, counts):
    """Draw ``n`` next states of action ``a`` in state ``s`` with the kernel's own sampler,
    adding them to ``counts`` (S,) int64. ``cum``: (S, A, S). For testing the sampler."""
    for _ in range(n):
        counts[sample_next(cum, s, a, rng.random())] += 1
