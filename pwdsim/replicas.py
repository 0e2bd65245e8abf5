"""Running replicas: the work a process does for one chunk of replica indices.

A ``Job`` holds everything a replica needs (plain arrays and numbers, so it pickles to a
worker process); ``run_chunk`` runs replicas ``start..stop-1`` of it, each on its own
generator from ``pwdsim.seeding``. The compiled kernel is imported here lazily, so that
importing pwdsim does not import numba.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.learners import load as load_learner
from pwdsim.mdp import DialogueModel, cumulative
from pwdsim.metrics import convergence_epoch
from pwdsim.seeding import replica_generator

#: The per-epoch metrics the kernel records, in the order of its outputs.
KERNEL_METRICS: tuple[str, ...] = ("average_return", "v_question", "sum_updates", "sum_abs_updates")


@dataclass(frozen=True, eq=False)
class Job:
    """One level's training, as a worker needs it. S states, A actions.

    ``cum`` (S, A, S) cumulative transitions; ``reward`` (S, A, S); ``terminal`` (S,) bool;
    ``start_cum`` (S,); ``fixed_start`` the certain start state or -1; ``params`` the learner's
    hyperparameters; ``seed`` the root seed.
    """

    learner: str
    params: tuple
    cum: np.ndarray
    reward: np.ndarray
    terminal: np.ndarray
    start_cum: np.ndarray
    fixed_start: int
    report_state: int
    max_steps: int
    gamma: float
    epochs: int
    episodes: int
    seed: int

    @property
    def shape(self) -> tuple[int, int]:
        return self.cum.shape[0], self.cum.shape[1]


def make_job(model: DialogueModel, settings) -> Job:
    """The job of training ``settings.agent`` on ``model`` with ``settings``."""
    certain = np.flatnonzero(model.start == 1.0)
    return Job(
        learner=settings.agent,
        params=load_learner(settings.agent).params(settings),
        cum=cumulative(model.transition),
        reward=np.array(model.reward, dtype=np.float64),
        terminal=np.array(model.terminal, dtype=np.bool_),
        start_cum=cumulative(model.start),
        fixed_start=int(certain[0]) if certain.size else -1,
        report_state=int(model.start_state),
        max_steps=int(model.max_steps),
        gamma=float(settings.gamma),
        epochs=int(settings.epochs),
        episodes=int(settings.episodes_per_epoch),
        seed=int(settings.seed),
    )


@dataclass(frozen=True, eq=False)
class ReplicaRun:
    """One replica's record. E epochs: ``curves[metric]`` (E,), ``greedy`` (E,) int64, and its
    learner's memory at the end, ``q`` (S, A) and ``stats`` (S, A, N_STATS)."""

    curves: dict[str, np.ndarray]
    greedy: np.ndarray
    q: np.ndarray
    stats: np.ndarray


def run_replica(job: Job, rng: np.random.Generator) -> ReplicaRun:
    """Train one replica of ``job`` on ``rng`` (its state advances)."""
    from pwdsim.kernel import run_epochs

    learner = load_learner(job.learner)
    n_s, n_a = job.shape
    q = np.zeros((n_s, n_a))
    stats = np.zeros((n_s, n_a, learner.N_STATS))
    out = {m: np.empty(job.epochs) for m in KERNEL_METRICS}
    greedy = np.empty(job.epochs, dtype=np.int64)
    run_epochs(
        job.params, job.cum, job.reward, job.terminal, job.start_cum,
        job.fixed_start, job.report_state, job.max_steps, job.gamma, job.episodes, q, stats,
        rng, *out.values(), greedy,
    )
    return ReplicaRun(out, greedy, q, stats)


@dataclass(frozen=True, eq=False)
class ChunkResult:
    """Replicas ``start..start+n-1``: ``curves[metric]`` (n, E); ``final_action`` (n,) the
    greedy action at the end (ties to the lowest index); ``final_v`` (n,) ``max Q(start, .)``
    at the end; ``converged_epoch`` (n,) 1-based."""

    start: int
    curves: dict[str, np.ndarray]
    final_action: np.ndarray
    final_v: np.ndarray
    converged_epoch: np.ndarray


def run_chunk(job: Job, start: int, stop: int) -> ChunkResult:
    """Run replicas ``start..stop-1`` of ``job``, each on its own generator."""
    n = stop - start
    curves = {m: np.empty((n, job.epochs)) for m in KERNEL_METRICS}
    greedy = np.empty((n, job.epochs), dtype=np.int64)
    final_v = np.empty(n)
    for i in range(n):
        run = run_replica(job, replica_generator(job.seed, start + i))
        for m in KERNEL_METRICS:
            curves[m][i] = run.curves[m]
        greedy[i] = run.greedy
        final_v[i] = run.q[job.report_state].max()
    return ChunkResult(start, curves, greedy[:, -1].copy(), final_v, convergence_epoch(greedy))
