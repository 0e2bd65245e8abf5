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

A worker never outlives this process, however it ends (SIGTERM, SIGKILL, a crash): each
watches its parent. On Linux the kernel kills it when the parent dies (``prctl``'s
``PR_SET_PDEATHSIG``, set through ctypes); everywhere a thread of the worker looks at its
parent's pid twice a second and ends the worker when it has changed (the parent died, and the
worker was handed to another). The resource tracker that multiprocessing starts beside them
ends by itself once no process holds its pipe, so with the workers gone it goes too.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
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

#: Seconds between a worker's looks at its parent's pid (the portable watch).
PARENT_WATCH_SECONDS = 0.5
#: Linux's ``prctl`` option asking the kernel for a signal when the parent dies.
_PR_SET_PDEATHSIG = 1


class Pool:
    """``n_workers`` processes running chunks of replicas; ``close`` it when done (or
    interrupted): it stops and waits for every worker."""

    def __init__(self, n_workers: int) -> None:
        context = get_context("spawn")
        self.n_workers = n_workers
        self._stop = context.Event()
        # The kernel's death signal comes when the *thread* that started a worker ends: asked
        # only where that is the main thread, which starts them here (submit, in this thread)
        # and ends with the process. The parent-pid watch holds everywhere.
        on_main = threading.current_thread() is threading.main_thread()
        with deferred():
            self._executor = ProcessPoolExecutor(
                max_workers=n_workers, mp_context=context, initializer=_start_worker,
                initargs=(self._stop, os.getpid(), on_main))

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


def _start_worker(stop, parent: int | None = None, death_signal: bool = False) -> None:
    """A worker's initializer: ignore SIGINT from now on (until here it was blocked, by the
    mask the worker inherited; ignoring it discards one that came meanwhile), take SIGTERM
    again (``Pool.close`` terminates with it), keep the pool's stop event, and watch the
    ``parent`` process (``watch_parent``)."""
    global _STOP
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    _STOP = stop
    if parent is not None:
        watch_parent(parent, death_signal=death_signal)


def watch_parent(parent: int, *, death_signal: bool = True) -> None:
    """End this process when ``parent`` (the pid that started it) dies: the kernel's death
    signal where Linux gives one (``death_signal``), and a daemon thread that checks
    ``os.getppid()`` every ``PARENT_WATCH_SECONDS`` on every platform."""
    if death_signal and sys.platform.startswith("linux"):
        _ask_death_signal()
    if os.getppid() != parent:  # the parent died before the watch began
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_WATCH_SECONDS)
            if os.getppid() != parent:
                os._exit(1)  # no cleanup to do: the parent that wanted the work is gone

    threading.Thread(target=watch, name="pwdsim-parent-watch", daemon=True).start()


def _ask_death_signal() -> None:
    """``prctl(PR_SET_PDEATHSIG, SIGKILL)``: the kernel kills this process when the thread
    that started it ends. Nothing happens where libc or prctl is missing."""
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):
        pass


def _run_chunk(job: Job, start: int, stop: int) -> ChunkResult:
    """In a worker: ``run_chunk``, stopping early (``Cancelled``) once the pool is closing."""
    return run_chunk(job, start, stop, cancelled=_STOP.is_set if _STOP is not None else None)
