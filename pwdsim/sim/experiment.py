"""Training an ensemble of replicas of a learner on a profile, and what the run reports.

``train`` compiles one model per engagement level, runs ``settings.seeds`` replicas of the
learner on it in chunks of replica indices (in threads on every core by default, in this
thread, or in a pool of worker processes when asked), and aggregates per-epoch statistics as
chunks arrive, so that memory stays bounded; per-replica curves are kept only when asked for.

Replica ``k`` always gets the generator ``pwdsim.sim.engine.seeding.replica_generator(seed, k)``, at
every level (common random numbers across levels), so its results do not depend on how many
replicas run nor on how they are split. Chunks are fixed ranges of ``chunk_size`` indices,
merged in index order, so the aggregates do not depend on the number of workers either (a
different ``chunk_size`` can change them in the last bits only).

Nothing here imports numba: ``pwdsim.sim.engine.replicas`` imports the kernel when a chunk runs.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.model.mdp import check_engagement, compile_model
from pwdsim.sim.engine.metrics import (
    cumulative_regret,
    median_epoch,
    policy_regret,
    return_regret,
    wilson_interval,
)
from pwdsim.sim.engine.pool import Pool
from pwdsim.sim.engine.replicas import KERNEL_METRICS, ChunkResult, Job, run_chunk
from pwdsim.sim.jobs import make_job
from pwdsim.sim.model.session import SESSION_LEVEL
from pwdsim.sim.exact.solve import Solution, solution_of
from pwdsim.sim.stats import CONFIDENCE, Curve, Moments
from pwdsim.sim.engine.threads import ThreadPool

#: The per-epoch metrics a run reports: the kernel's; the regret V*(start) - return; the
#: cumulative regret of the choices; the share of replicas whose greedy action is optimal.
METRICS: tuple[str, ...] = (*KERNEL_METRICS, "regret", "cumulative_regret", "correct_policy")

#: Replicas per chunk: the unit of work sent to a worker and of progress reports.
CHUNK_SIZE = 128

#: Chunks in flight per worker: enough to keep each busy, few enough to bound memory.
CHUNKS_IN_FLIGHT_PER_WORKER = 2

Progress = Callable[[int, int], None]


@dataclass(frozen=True, eq=False)
class LevelResult:
    """The results of one engagement level. N replicas, E epochs.

    ``curves[metric]``: mean and 95% interval per epoch, for each of ``METRICS``;
    ``final_action`` (N,) the greedy action at the end (ties to the lowest index);
    ``final_v`` (N,) ``max Q(start, .)`` at the end; ``converged_epoch`` (N,) the first epoch
    (1-based) from which the greedy action never changes; ``final_regret`` (N,) ``V* -
    Q*(final_action)``; ``per_replica[metric]`` (N, E) when the run kept curves, else None;
    ``optimal_epoch`` (N,) float, the first epoch (1-based) from which the greedy action is
    exactly optimal and stays so (``inf`` when it is not optimal at the end);
    ``greedy_values`` (N,) on a session profile, the exact expected session return of each
    replica's final greedy policy (``pwdsim.sim.exact.oracle.greedy_value``, on the person as
    they are at the end of training), None elsewhere and for the learners that act on a
    belief rather than on their ``q``.

    ``curves["correct_policy"]`` is the share of replicas whose greedy action is exactly
    optimal at the end of each epoch, with Wilson's score interval (not Student's t, which
    collapses to a point at a share of 1); ``curves["cumulative_regret"]`` sums
    ``choice_regret`` over every episode so far.
    """

    engagement: str
    solution: Solution
    curves: dict[str, Curve]
    final_action: np.ndarray
    final_v: np.ndarray
    converged_epoch: np.ndarray
    final_regret: np.ndarray
    per_replica: dict[str, np.ndarray] | None
    optimal_epoch: np.ndarray | None = None
    greedy_values: np.ndarray | None = None

    @property
    def n_replicas(self) -> int:
        return int(self.final_action.shape[0])

    def policy_shares(self) -> list[tuple[int, float]]:
        """``(action index, share of replicas whose final greedy action it is)``, largest
        share first (ties by action index)."""
        counts = np.bincount(self.final_action, minlength=len(self.solution.actions))
        order = sorted(np.flatnonzero(counts), key=lambda a: (-counts[a], a))
        return [(int(a), float(counts[a] / self.n_replicas)) for a in order]

    def convergence_summary(self) -> tuple[float, float, float]:
        """Median, first and third quartile of ``converged_epoch``."""
        q1, median, q3 = np.percentile(self.converged_epoch, [25, 50, 75])
        return float(median), float(q1), float(q3)

    def correct_rate(self) -> float:
        """The share of replicas whose greedy action at the end is exactly optimal."""
        return float(np.isin(self.final_action, self.solution.optimal).mean())

    def median_optimal_epoch(self) -> float:
        """The median first epoch from which the greedy action stays optimal (``inf`` when
        fewer than half the replicas end optimal; see ``pwdsim.sim.engine.metrics.median_epoch``)."""
        return median_epoch(self.optimal_epoch)


@dataclass(frozen=True, eq=False)
class TrainResult:
    """A training run: one ``LevelResult`` per engagement level, most engaged first."""

    profile_name: str
    agent: str
    settings: object
    levels: list[LevelResult]


def train(
    profile,
    settings,
    engagement: str | None = None,
    *,
    workers: int | None = None,
    keep_curves: bool = False,
    progress: Progress | None = None,
    chunk_size: int = CHUNK_SIZE,
) -> TrainResult:
    """Train ``settings.seeds`` replicas of ``settings.agent`` on ``profile`` at
    ``engagement`` (every level the profile has when ``None``).

    ``workers``: processes to use (``None``: a thread per core, which needs no start-up,
    ``pwdsim.sim.engine.threads``; 1: this thread only);
    ``keep_curves``: keep every replica's per-epoch curves; ``progress(done, total)`` is called
    in this process after each chunk, counting replica-epochs. Raises ``SettingsError`` for a
    level the profile lacks or a bad ``workers`` or ``chunk_size``.
    """
    levels = _levels(profile, engagement)
    n = int(settings.seeds)
    chunk_size = _positive(chunk_size, "chunk_size")
    n_chunks = -(-n // chunk_size)
    total = len(levels) * n * settings.epochs
    done = 0

    def report(chunk: ChunkResult) -> None:
        nonlocal done
        done += chunk.final_action.shape[0] * settings.epochs
        if progress is not None:
            progress(done, total)

    results = []
    pool = _executor(workers, n, n_chunks * len(levels))
    try:
        for level in levels:
            if level == SESSION_LEVEL:
                model, solution = session_model(profile, settings)
            else:
                model = compile_model(profile, level, settings)
                solution = solution_of(model, float(settings.gamma))
            job = make_job(model, settings)
            chunks = _run_chunks(job, n, chunk_size, pool)
            results.append(_aggregate(level, solution, chunks, n, job.epochs, keep_curves, report,
                                      episodes=job.scalars.episodes,
                                      greedy_value=_greedy_valuer(model, settings, level)))
    finally:
        if pool is not None:
            pool.close()  # on Ctrl-C too: it stops the workers and waits for them
    return TrainResult(profile.name, settings.agent, settings, results)


def _levels(profile, engagement: str | None) -> list[str]:
    """The levels a run trains: the profile's (or the one asked for); a profile with
    ``dynamics`` has one, ``"session"``, since its engagement moves within a session."""
    if profile.dynamics is not None:
        if engagement not in (None, SESSION_LEVEL):
            raise SettingsError(f"profile {profile.name!r} has sessions in which engagement "
                                "changes from turn to turn; train it without --engagement")
        return [SESSION_LEVEL]
    levels = list(profile.levels) if engagement is None else [engagement]
    for level in levels:
        check_engagement(profile, level)
    return levels


def session_model(profile, settings):
    """The compiled ``SessionModel`` of a profile with dynamics, and its ``Solution``: the
    oracle's first-turn action values at the most likely start level and its expected session
    return, both of the person as they are at the end of training (the last session's, for a
    person who declines), and per epoch the mean oracle value of its sessions."""
    from pwdsim.sim.exact.oracle import session_references
    from pwdsim.sim.model.session import final_session
    from pwdsim.sim.exact.solve import solution_from

    session, refs = session_references(profile, settings, settings.observe)
    last = final_session(session, settings)
    q = refs.oracle_level_q(last, session.model.start_state)
    epoch_values = None
    if session.n_sessions > 1:
        k = np.minimum(np.arange(settings.epochs * settings.episodes_per_epoch),
                       session.n_sessions - 1)
        epoch_values = refs.session_oracle_values[k].reshape(settings.epochs, -1).mean(axis=1)
    return session, solution_from(session.model, q, float(refs.session_oracle_values[last]),
                                  epoch_values)


def _greedy_valuer(model, settings, level: str):
    """For a session model and a learner that acts greedily on its ``q`` (O, A): the function
    giving the exact value of that greedy policy; else None."""
    from pwdsim.sim.learners import load as load_learner

    if level != SESSION_LEVEL or getattr(load_learner(settings.agent), "SESSIONS", False):
        return None
    from pwdsim.sim.exact.oracle import greedy_value
    from pwdsim.sim.model.session import final_session

    last = final_session(model, settings)
    return lambda q: greedy_value(model, q, last)


def _positive(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise SettingsError(f"{name} must be a whole number of at least 1, not {value!r}")
    return int(value)


def _executor(workers: int | None, n: int, n_chunks: int) -> Pool | ThreadPool | None:
    """Where chunks run: with ``workers=None``, threads on every core (none for a single
    replica, nor on one core); with ``workers=N``, N processes (one: this thread). None:
    in this thread."""
    if workers is None:
        cores = os.cpu_count() or 1
        return ThreadPool(min(cores, n)) if cores > 1 and n > 1 else None
    n_workers = min(_positive(workers, "workers"), n_chunks)
    return Pool(n_workers) if n_workers > 1 else None


def _run_chunks(job: Job, n: int, chunk_size: int,
                pool: Pool | ThreadPool | None) -> Iterator[ChunkResult]:
    """The chunks of replicas ``0..n-1``, in index order, each computed in this process or in
    the pool with at most ``CHUNKS_IN_FLIGHT_PER_WORKER`` per worker pending at a time."""
    bounds = [(start, min(start + chunk_size, n)) for start in range(0, n, chunk_size)]
    if pool is None:
        for start, stop in bounds:
            yield run_chunk(job, start, stop)
        return
    pending: deque = deque()
    todo = iter(bounds)
    limit = CHUNKS_IN_FLIGHT_PER_WORKER * pool.n_workers
    for start, stop in todo:
        pending.append(pool.submit(job, start, stop))
        if len(pending) >= limit:
            break
    while pending:
        result = pending.popleft().result()
        nxt = next(todo, None)
        if nxt is not None:
            pending.append(pool.submit(job, *nxt))
        yield result


def _aggregate(
    level: str,
    solution: Solution,
    chunks: Iterator[ChunkResult],
    n: int,
    epochs: int,
    keep_curves: bool,
    report: Callable[[ChunkResult], None],
    *,
    episodes: int,
    greedy_value: Callable[[np.ndarray], float] | None = None,
) -> LevelResult:
    """Merge the chunks of one level into its ``LevelResult``; ``greedy_value(q)`` values
    each replica's final greedy policy exactly (sessions)."""
    moments = {m: Moments.empty(epochs) for m in METRICS}
    final_action = np.empty(n, dtype=np.int64)
    final_v = np.empty(n)
    converged = np.empty(n, dtype=np.int64)
    optimal_epoch = np.empty(n)
    greedy_values = np.empty(n) if greedy_value is not None else None
    correct_count = np.zeros(epochs, dtype=np.int64)
    per_replica = {m: np.empty((n, epochs)) for m in METRICS} if keep_curves else None
    for chunk in chunks:
        values = dict(chunk.curves)
        values["regret"] = return_regret(solution.return_reference, values["average_return"])
        values["cumulative_regret"] = cumulative_regret(values["choice_regret"], episodes)
        values["correct_policy"] = chunk.correct.astype(np.float64)
        correct_count += chunk.correct.sum(axis=0)
        rows = slice(chunk.start, chunk.start + chunk.final_action.shape[0])
        for m in METRICS:
            moments[m] = moments[m].add(values[m])
            if per_replica is not None:
                per_replica[m][rows] = values[m]
        final_action[rows] = chunk.final_action
        final_v[rows] = chunk.final_v
        converged[rows] = chunk.converged_epoch
        optimal_epoch[rows] = chunk.optimal_epoch
        if greedy_values is not None:
            greedy_values[rows] = [greedy_value(q) for q in chunk.final_q]
        report(chunk)
    curves = {m: moments[m].curve() for m in METRICS}
    z = NormalDist().inv_cdf(1 - (1 - CONFIDENCE) / 2)  # 1.96
    low, high = wilson_interval(correct_count, n, z)
    curves["correct_policy"] = Curve(correct_count / n, low, high)
    return LevelResult(
        engagement=level,
        solution=solution,
        curves=curves,
        final_action=final_action,
        final_v=final_v,
        converged_epoch=converged,
        final_regret=policy_regret(solution.q, final_action),
        per_replica=per_replica,
        optimal_epoch=optimal_epoch,
        greedy_values=greedy_values,
    )
