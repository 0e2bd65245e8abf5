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


@njit(cache=True)
def sample_row(cum_row, u):
    """The first index ``j`` with ``u < cum_row[j]``; ``cum_row``: (K,) ending in 1.0. The
    kernel's rule for every draw: the start state here, the next state written out in its
    loop (a call there cost the general kernel about 4%, measured)."""
    j = 0
    while u >= cum_row[j]:
        j += 1
    return j


@njit(cache=True, nogil=True)
def run_epochs(params, tables, scalars, q, stats, rng, out):
    """Train a learner for ``E = out.average_return.shape[0]`` epochs of ``scalars.episodes``
    episodes each. S true states, O observations, A actions.

    ``params`` the learner's ``Params`` (its type chooses the learner); ``tables`` the model
    (``pwdsim.sim.engine.tables.Tables``: the transitions of episode ``n`` of the replica,
    counted over all epochs from 0, are slice ``min(n, K - 1)``); ``scalars`` the run's
    numbers (``Scalars``: when ``fixed_start`` is -1, one ``rng.random()`` draws the start
    state each episode). ``q`` (O, A) and ``stats`` (O, A, N_STATS) are the learner's memory,
    changed in place. ``out`` (``Outputs`` of (E,) arrays) is filled in place; its
    ``choice_regret``, the mean over an epoch's episodes of ``sum_t gamma^t gap[s_t, a_t]``,
    has expectation ``V*(start) - E[return]`` (the regret decomposition), without the
    outcomes' noise.

    The learner is told an episode is done at a terminal state or at its last step (a session
    ends after T turns: nothing follows to bootstrap from). Draws per step: the learner's, then
    one ``rng.random()`` for the next state.
    """
    cum = tables.cum
    reward = tables.reward
    terminal = tables.terminal
    start = tables.start
    start_cum = tables.start_cum
    observe = tables.observe
    gap = tables.gap
    fixed_start = scalars.fixed_start
    report_state = scalars.report_state
    max_steps = scalars.max_steps
    gamma = scalars.gamma
    episodes = scalars.episodes
    out_return = out.average_return
    out_v = out.v_question
    out_updates = out.sum_updates
    out_abs = out.sum_abs_updates
    out_choice_regret = out.choice_regret
    out_greedy = out.greedy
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
                while u >= cum[k, s, a, s2]:  # sample_row's rule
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
