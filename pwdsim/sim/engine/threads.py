"""Threads that run replicas on every core, with no start-up cost, and stop cleanly on Ctrl-C.

The kernels are compiled with numba's ``nogil=True``: while a replica trains, its thread
does not hold Python's lock, so ``n`` threads train ``n`` replicas at once. Unlike worker
processes (``pwdsim.sim.engine.pool``), threads need no spawn, no second import of numba and no
second load of the compiled kernel (one to two seconds each), so they pay from the first
chunk: each chunk of replicas is split into ``n`` consecutive parts, one per thread, and its
``ChunkResult`` is made from the parts in index order, the same value for value as the chunk
run whole (``pwdsim.sim.engine.replicas.chunk_of``). Results therefore depend neither on the number
of threads nor on whether threads run at all.

What still holds Python's lock, about 40 us per replica (its generator's seeding, the
arrays of its records), is what keeps two threads from reaching twice one's rate exactly.

Ctrl-C: the main thread waits on a chunk's parts, takes the ``KeyboardInterrupt`` there, and
``ThreadPool.close`` (called on the way out) tells the threads to stop before their next
replica (one takes about a millisecond at the paper's settings) and waits for them, so that
none outlives the command. The kernel is compiled before its parts are handed out
(``pwdsim.sim.engine.replicas.prepare``), in the main thread, so that a thread is never left
compiling for a minute after Ctrl-C.
"""

from __future__ import annotations

import threading
from concurrent.futures import Future, ThreadPoolExecutor

from pwdsim.sim.engine.interrupts import deferred
from pwdsim.sim.engine.replicas import ChunkResult, Job, chunk_of, prepare, run_replicas


class ThreadPool:
    """``n_threads`` threads running chunks of replicas; ``close`` it when done (or
    interrupted): it stops and waits for every thread. The same ``submit`` as
    ``pwdsim.sim.engine.pool.Pool``'s."""

    def __init__(self, n_threads: int) -> None:
        self.n_workers = n_threads
        self._stop = threading.Event()
        self._executor = ThreadPoolExecutor(max_workers=n_threads,
                                            thread_name_prefix="pwdsim-replicas")
        self._prepared: list[Job] = []

    def submit(self, job: Job, start: int, stop: int) -> Chunk:
        """Run replicas ``start..stop-1`` of ``job`` split among the threads; the chunk's
        ``result()`` is their ``ChunkResult``."""
        if not any(job is known for known in self._prepared):
            prepare(job)
            self._prepared.append(job)
        n = stop - start
        per = -(-n // self.n_workers)
        parts = [self._executor.submit(run_replicas, job, a, min(a + per, stop), self._stop.is_set)
                 for a in range(start, stop, per)]
        return Chunk(job, parts)

    def close(self) -> None:
        """Cancel the parts not started, stop the running ones before their next replica,
        and return once every thread has ended (a Ctrl-C meanwhile is taken afterwards)."""
        self._stop.set()
        with deferred():
            self._executor.shutdown(wait=True, cancel_futures=True)


class Chunk:
    """A chunk being run in parts: ``result()`` waits for them and joins them."""

    def __init__(self, job: Job, parts: list[Future]) -> None:
        self._job = job
        self._parts = parts

    def result(self) -> ChunkResult:
        return chunk_of(self._job, [part.result() for part in self._parts])
