"""The compiled kernels' arguments, as named tuples: the model's tables, the run's scalars,
Q-learning's outcome tables and the per-epoch outputs.

Each is defined once here and used by every call site (``pwdsim.sim.jobs.make_job`` builds
the first two into a ``pwdsim.sim.engine.replicas.Job``, ``replicas`` passes them to the
kernels), so adding a field means adding it here, where the jobs are made and where a kernel
reads it, not at every call. numba compiles a ``NamedTuple`` of arrays and numbers as a
structure: reading a field is free, and the kernels read theirs once, before their loops.
This module imports numpy only, so that a job can be made without numba.

S true states, O observations, A actions, K distinct episodes (sessions of a declining
person; 1 otherwise), T' the steps ``observe`` distinguishes, E epochs, n replicas.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Tables(NamedTuple):
    """The model, as the kernels read it (never written).

    ``cum`` (K, S, A, S) cumulative transition rows, each ending in exactly 1.0
    (``pwdsim.sim.model.mdp.cumulative``), episode ``n`` of a replica using slice
    ``min(n, K - 1)``; ``reward`` (S, A, S); ``terminal`` (S,) bool; ``start`` (S,) and
    ``start_cum`` (S,) the start distribution and its cumulative sums; ``observe`` (T', S)
    int64 what the learner sees of true state ``s`` at step ``t``, read at row ``min(t, T' -
    1)`` (T' = 1 and the identity on a model whose learner sees the state); ``gap`` (K', T',
    S, A) ``V*_t(s) - Q*_t(s, a)`` of the exact solution, indexed at ``min(n, K' - 1)`` and
    ``min(t, T' - 1)`` (K' = T' = 1 for a stationary model)."""

    cum: np.ndarray
    reward: np.ndarray
    terminal: np.ndarray
    start: np.ndarray
    start_cum: np.ndarray
    observe: np.ndarray
    gap: np.ndarray


class Scalars(NamedTuple):
    """The run's numbers: ``fixed_start`` the start state when it is certain, else -1;
    ``report_state`` the start state whose greedy action is reported; ``max_steps`` T, the
    longest episode (a session's turns); ``gamma`` the discount of the reported return;
    ``episodes`` per epoch. Always ``int``, ``int``, ``int``, ``float``, ``int``: one
    compilation of each kernel per learner."""

    fixed_start: int
    report_state: int
    max_steps: int
    gamma: float
    episodes: int


class Outcomes(NamedTuple):
    """Q-learning's kernel's view of ``Tables.cum`` and ``Tables.reward``
    (``pwdsim.sim.engine.q_kernel.outcome_tables``): for each (slice k, state s, action a)
    its outcomes of positive probability, ``thresholds`` (K, S, A, M) their cumulative
    probabilities padded with 2.0, ``following`` (K, S, A, M) int64 their next states,
    ``rewards`` (K, S, A, M) their rewards."""

    thresholds: np.ndarray
    following: np.ndarray
    rewards: np.ndarray


class Outputs(NamedTuple):
    """What a kernel fills in, per epoch: (E,) for one replica, (n, E) for n. The first five
    are ``pwdsim.sim.engine.replicas.KERNEL_METRICS``, in that order: ``average_return`` the
    mean return of its episodes; ``v_question`` ``sum_s start[s] max q[observe[0, s]]`` at
    its start (V(Question) on the paper's model); ``sum_updates`` and ``sum_abs_updates`` the
    sum of the learner's changes to ``q`` and of their absolute values; ``choice_regret`` the
    mean over its episodes of ``sum_t gamma^t gap[s_t, a_t]``; then ``greedy`` (int64)
    ``argmax q[observe[0, report_state]]`` at its end, ties to the lowest index."""

    average_return: np.ndarray
    v_question: np.ndarray
    sum_updates: np.ndarray
    sum_abs_updates: np.ndarray
    choice_regret: np.ndarray
    greedy: np.ndarray


def empty_outputs(*shape: int) -> Outputs:
    """Fresh ``Outputs`` of ``shape`` ((E,) or (n, E)), to be filled by a kernel."""
    floats = [np.empty(shape) for _ in Outputs._fields[:-1]]
    return Outputs(*floats, np.empty(shape, dtype=np.int64))
