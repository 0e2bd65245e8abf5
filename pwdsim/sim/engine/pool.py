"""Worker processes that run chunks of replicas, and stop cleanly on Ctrl-C.

``Pool(n)`` runs ``pwdsim.sim.engine.replicas.run_chunk`` in ``n`` spawned processes (not forked:
safe whatever threads this process runs, and the same on every OS). As with any spawned
pool, a script that trains with several workers must do so under
``if __name__ == "__main__":``.

Ctrl-C: a terminal sends SIGINT to every process of the command, and only this one answers
it, with one line ("interrupted") and exit status 130 (``pwdsim.cli``). So workers never
take it: a worker starts with SIGINT blocked (the mask of the thread that started it, in
``pwdsim.sim.engine.interrupts.deferred``) while it imports pwdsim and numba, and its initializer
then ignores it; without both, a worker interrupted while starting prints its own
``Process SpawnProcess-1: ... KeyboardInterrupt`` traceback. This process's
``KeyboardInterrupt`` reaches ``Pool.close``, which cancels what is queued, tells the workers
to stop before their next replica (a chunk can take seconds) and waits for them, so that no
worker outlives the command; one still busy after ``STOP_GRACE`` seconds (importing numba or
compiling a learner, which can take a minute) is terminated: its work is not wanted.
"""

from __future__ import annotations

import signal
import time
from concurrent.futures import Future, ProcessPoolExecutor
from multiprocessing import get_context
from multiprocessing.connection import wait

from pwdsim.sim.engine.interrupts import deferred
from pwdsim.sim.engine.replicas import ChunkResult, Job, run_chunk

#: Seconds a closing pool gives its workers to stop by themselves before terminating them:
#: each replica asks whether to stop (one takes milliseconds at the paper's settings), and a
#: worker that has stopped takes one to two seconds to exit (Python unloading numba).
STOP_GRACE = 5.0

#: In a worker process: the pool's event saying "stop before the next replica".
_STOP = None


class Pool:
    """``n_workers`` processes running chunks of replicas; ``close`` it when done (or
    interrupted): it stops and waits for every worker."""

    def __init__(self, n_workers: int) -> None:
        context = get_context("spawn")
        self.n_workers = n_workers
        self._stop = context.Event()
        with deferred():
            self._executor = ProcessPoolExecutor(max_workers=n_workers, mp_context=context,
                                                 initializer=_start_worker, initargs=(self._stop,))

    def submit(self, job: Job, start: int, stop: int) -> Future:
        """Run replicas ``start..stop-1`` of ``job`` in a worker; the future's result is
        their ``ChunkResult``. A submit may start a worker process, so it runs whole."""
        with deferred():
            return self._executor.submit(_run_chunk, job, start, stop)

    def submit_call(self, function, *args) -> Future:
        """Run ``function(*args)`` in a worker (a picklable, module-level function): for work
        that is not a chunk of one job, such as a sweep's cells (``pwdsim.sweep``). It is not
        stopped early by ``close``, which terminates it after ``STOP_GRACE``."""
        with deferred():
            return self._executor.submit(function, *args)

    def close(self) -> None:
        """Cancel the chunks not started, stop the running ones before their next replica,
        and return once every worker has exited (a Ctrl-C meanwhile is taken afterwards)."""
        self._stop.set()
        with deferred():
            processes = getattr(self._executor, "_processes", None)  # CPython's: pid -> Process
            if processes is None:  # another pool: its own shutdown, which waits for each chunk
                self._executor.shutdown(cancel_futures=True)
                return
            # What Python 3.14's ProcessPoolExecutor.terminate_workers does, after a grace.
            workers = {p.sentinel: p for p in list(processes.values())}
            self._executor.shutdown(wait=False, cancel_futures=True)
            running = set(workers)
            deadline = time.monotonic() + STOP_GRACE
            while running and (left := deadline - time.monotonic()) > 0:
                running -= set(wait(list(running), left))
            for sentinel in running:
                workers[sentinel].terminate()
            if running:
                wait(list(running))  # gone: a sentinel is ready once its process has exited


def _start_worker(stop) -> None:
    """A worker's initializer: ignore SIGINT from now on (until here it was blocked, by the
    mask the worker inherited; ignoring it discards one that came meanwhile), and keep the
    pool's stop event."""
    global _STOP
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    _STOP = stop


def _run_chunk(job: Job, start: int, stop: int) -> ChunkResult:
    """In a worker: ``run_chunk``, stopping early (``Cancelled``) once the pool is closing."""
    return run_chunk(job, start, stop, cancelled=_STOP.is_set if _STOP is not None else None)
