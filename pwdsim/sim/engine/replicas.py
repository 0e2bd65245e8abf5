"""Running replicas: the work a process does for one chunk of replica indices.

A ``Job`` holds everything a replica needs (plain arrays and numbers, so it pickles to a
worker process); ``run_chunk`` runs replicas ``start..stop-1`` of it, each on its own
generator from ``pwdsim.sim.engine.seeding``. The compiled kernel is imported here lazily, so that
importing pwdsim does not import numba.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from dataclasses import replace as dataclass_replace
from functools import cached_property

import numpy as np

from pwdsim.sim.learners import LEARNERS
from pwdsim.sim.engine.metrics import convergence_epoch, optimal_from_epoch
from pwdsim.sim.engine.tables import Outcomes, Outputs, Scalars, Tables, empty_outputs
from pwdsim.sim.engine.seeding import (
    entropy_words,
    pcg64_state,
    replica_generator,
    set_pcg64_state,
)

#: The per-epoch metrics the kernel records, in the order of its outputs.
KERNEL_METRICS: tuple[str, ...] = Outputs._fields[:-1]


@dataclass(frozen=True, eq=False)
class Job:
    """One level's training, as a worker needs it. S true states, O observations, A actions.

    ``tables`` the model's arrays and ``scalars`` the run's numbers, as the kernels take them
    (``pwdsim.sim.engine.tables``); ``params`` the learner's hyperparameters; ``seed`` the
    root seed; ``optimal`` (A,) bool, the exactly optimal actions in ``scalars.report_state``;
    ``q0`` (O, A) and ``stats0`` (O, A, k) the learner's memory before its first episode.
    """

    learner: str
    params: tuple
    tables: Tables
    scalars: Scalars
    epochs: int
    seed: int
    optimal: np.ndarray
    q0: np.ndarray
    stats0: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.tables.cum.shape[1], self.tables.cum.shape[2]

    @cached_property
    def outcome_tables(self) -> Outcomes:
        """``pwdsim.sim.engine.q_kernel.outcome_tables`` of this job, for Q-learning's kernel."""
        from pwdsim.sim.engine.q_kernel import outcome_tables

        return outcome_tables(self.tables.cum, self.tables.reward)

    def final_value(self, q: np.ndarray) -> float:
        """The highest value of ``q`` (O, A) in what the learner sees of the reported state."""
        return q[self.tables.observe[0, self.scalars.report_state]].max()


@dataclass(frozen=True, eq=False)
class ReplicaRun:
    """One replica's record. E epochs: ``curves[metric]`` (E,), ``greedy`` (E,) int64, and its
    learner's memory at the end, ``q`` (S, A) and ``stats`` (S, A, N_STATS)."""

    curves: dict[str, np.ndarray]
    greedy: np.ndarray
    q: np.ndarray
    stats: np.ndarray


def run_replica(job: Job, rng: np.random.Generator, general: bool = False) -> ReplicaRun:
    """Train one replica of ``job`` on ``rng`` (its state advances).

    A learner whose registry entry names Q-learning's kernel (Q-learning) runs, on a PCG64
    generator, in that kernel (``pwdsim.sim.engine.q_kernel``), every other learner in the
    general one (``pwdsim.sim.engine.kernel``); ``general=True`` runs it in the general one
    too. Both give the same numbers bit for bit, and leave ``rng`` in the same state."""
    q, stats = job.q0.copy(), job.stats0.copy()
    out = empty_outputs(job.epochs)
    state = None if general or not _fast(job) else pcg64_state(rng)
    if state is not None:
        from pwdsim.sim.engine.q_kernel import run_q_learning

        args = (job.params, job.tables, job.outcome_tables, job.scalars, q, state, out)
        _compiled_for(run_q_learning, args)(*args)
        set_pcg64_state(rng, state)
    else:
        from pwdsim.sim.engine.kernel import run_epochs

        args = (job.params, job.tables, job.scalars, q, stats, rng, out)
        _compiled_for(run_epochs, args)(*args)
    curves = {m: getattr(out, m) for m in KERNEL_METRICS}
    return ReplicaRun(curves, out.greedy, q, stats)


def _fast(job: Job) -> bool:
    """Whether ``job``'s learner runs in Q-learning's own kernel (its registry entry's
    ``kernel``, ``pwdsim.sim.learners.LearnerSpec``), else in the general one."""
    return LEARNERS[job.learner].kernel == "q-learning"


#: The kernel compiled for each learner's argument types, in this process.
_EXACT: dict[tuple, object] = {}


def _compiled_for(dispatcher, args):
    """The version of ``dispatcher`` compiled for exactly the types of ``args`` (from numba's
    cache if it can), called directly.

    Calling the dispatcher would let numba reuse a version compiled for another learner whose
    ``Params`` has the same field types (it converts one named tuple into the other), and so
    run the wrong learner: SARSA's, Expected SARSA's and Q-learning's ``Params`` are all three
    floats (a test runs them in one process and checks each against its textbook self).
    Cached per argument classes, a named tuple's with its fields' (the ``Params`` class is
    one of them): ``pwdsim.sim.jobs.make_job`` always builds the same array kinds
    (C-contiguous, writeable).
    """
    from numba import typeof

    key = tuple((type(a), tuple(map(type, a))) if isinstance(a, tuple) else type(a)
                for a in args)
    if key not in _EXACT:
        signature = tuple(typeof(a) for a in args)
        if signature not in dispatcher.overloads:
            dispatcher.compile(signature)
        _EXACT[key] = dispatcher.overloads[signature].entry_point
    return _EXACT[key]


@dataclass(frozen=True, eq=False)
class ChunkResult:
    """Replicas ``start..start+n-1``: ``curves[metric]`` (n, E); ``final_action`` (n,) the
    greedy action at the end (ties to the lowest index); ``final_v`` (n,) ``max Q(start, .)``
    at the end; ``converged_epoch`` (n,) 1-based; ``correct`` (n, E) bool, whether the greedy
    action at the end of each epoch is exactly optimal; ``optimal_epoch`` (n,) float, the
    first epoch (1-based) from which it stays optimal, ``inf`` if it is not optimal at the end;
    ``final_q`` (n, O, A) each replica's ``q`` at the end (what its greedy policy is read from)."""

    start: int
    curves: dict[str, np.ndarray]
    final_action: np.ndarray
    final_v: np.ndarray
    converged_epoch: np.ndarray
    correct: np.ndarray
    optimal_epoch: np.ndarray
    final_q: np.ndarray | None = None


class Cancelled(Exception):
    """A chunk stopped before its end: the run it belongs to was interrupted."""


@dataclass(frozen=True, eq=False)
class Replicas:
    """The raw records of replicas ``start..start+n-1``, before their summaries: ``curves``
    (n, E) per metric, ``greedy`` (n, E) int64, ``final_v`` (n,), ``final_q`` (n, O, A)."""

    start: int
    curves: dict[str, np.ndarray]
    greedy: np.ndarray
    final_v: np.ndarray
    final_q: np.ndarray


def run_replicas(
    job: Job, start: int, stop: int, cancelled: Callable[[], bool] | None = None
) -> Replicas:
    """Run replicas ``start..stop-1`` of ``job``, each on its own generator.

    ``cancelled()``, when given, is asked before each replica (before each ``BATCH`` of
    them for Q-learning, which runs them in one call each), and raises ``Cancelled`` when
    true: how a worker process or thread stops soon after Ctrl-C (``pwdsim.sim.engine.pool``,
    ``pwdsim.sim.engine.threads``).
    """
    n = stop - start
    out = empty_outputs(n, job.epochs)
    final_v = np.empty(n)
    final_q = np.empty((n, *job.q0.shape))
    if _fast(job):
        for a in range(0, n, BATCH):
            if cancelled is not None and cancelled():
                raise Cancelled(f"replicas {start + a}..{stop - 1} not run: the run was "
                                "interrupted")
            b = min(a + BATCH, n)
            _q_learning_batch(job, start + a, Outputs(*(x[a:b] for x in out)), final_v[a:b],
                              final_q[a:b])
    else:
        for i in range(n):
            if cancelled is not None and cancelled():
                raise Cancelled(f"replicas {start + i}..{stop - 1} not run: the run was "
                                "interrupted")
            run = run_replica(job, replica_generator(job.seed, start + i))
            for m in KERNEL_METRICS:
                getattr(out, m)[i] = run.curves[m]
            out.greedy[i] = run.greedy
            final_v[i] = job.final_value(run.q)
            final_q[i] = run.q
    return Replicas(start, {m: getattr(out, m) for m in KERNEL_METRICS}, out.greedy, final_v,
                    final_q)


#: Q-learning's replicas per call of its kernel in ``run_replicas``: few enough that a Ctrl-C
#: is answered within about 20 ms, many enough that Python's share is small.
BATCH = 16


def _q_learning_batch(job: Job, start: int, out: Outputs, final_v: np.ndarray,
                      final_q: np.ndarray) -> None:
    """Replicas ``start..start+n-1`` of a Q-learning ``job`` in one call of
    ``run_q_learning_replicas``, into ``out`` (``Outputs`` of (n, E) rows), ``final_v`` (n,)
    and ``final_q`` (n, O, A). The same numbers as ``run_replica``'s: the kernel seeds each
    replica's PCG64 itself (``pwdsim.sim.engine.pcg64.replica_states``), as
    ``replica_generator`` would, and Python is not entered between replicas."""
    from pwdsim.sim.engine.q_kernel import run_q_learning_replicas

    args = (job.params, job.tables, job.outcome_tables, job.scalars, job.q0,
            entropy_words(job.seed), start, out, final_v, final_q)
    _compiled_for(run_q_learning_replicas, args)(*args)


def chunk_of(job: Job, parts: list[Replicas]) -> ChunkResult:
    """The ``ChunkResult`` of consecutive ``parts`` (in index order, the first's ``start``
    the chunk's): the same, value for value, whichever way the chunk was split."""
    if len(parts) == 1:
        curves, greedy, final_v = parts[0].curves, parts[0].greedy, parts[0].final_v
        final_q = parts[0].final_q
    else:
        curves = {m: np.concatenate([p.curves[m] for p in parts]) for m in KERNEL_METRICS}
        greedy = np.concatenate([p.greedy for p in parts])
        final_v = np.concatenate([p.final_v for p in parts])
        final_q = np.concatenate([p.final_q for p in parts])
    correct = job.optimal[greedy]
    return ChunkResult(parts[0].start, curves, greedy[:, -1].copy(), final_v,
                       convergence_epoch(greedy), correct, optimal_from_epoch(correct), final_q)


def run_chunk(
    job: Job, start: int, stop: int, cancelled: Callable[[], bool] | None = None
) -> ChunkResult:
    """Run replicas ``start..stop-1`` of ``job``, each on its own generator, and summarise
    them (``cancelled`` as for ``run_replicas``)."""
    return chunk_of(job, [run_replicas(job, start, stop, cancelled)])


def prepare(job: Job) -> None:
    """Compile (or load from numba's cache) the kernel ``job`` runs in, in this thread, so
    that threads running its replicas find it ready (and a Ctrl-C while compiling stops
    this thread, not a worker)."""
    run_replicas(dataclass_replace(job, epochs=1, scalars=job.scalars._replace(episodes=1)), 0, 1)
