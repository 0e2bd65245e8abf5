"""Ctrl-C held back while a block must run whole: ``deferred``.

Used where an interrupt halfway would leave a state nothing can clean up: the pool's
bookkeeping of a worker process it starts (``pwdsim.sim.engine.pool``), and the renames that swap a
results folder's files (``pwdsim.results.atomic``). Imports nothing but the standard library.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator


class Terminated(KeyboardInterrupt):
    """SIGTERM, taken as a Ctrl-C is (``terminate_as_interrupt``): the same cleanup runs (a
    pool stops its workers, a sweep records "interrupted"); the command then exits 143."""


#: The signals ``deferred`` holds back: Ctrl-C, and SIGTERM once it is an interrupt.
_DEFERRED = tuple(s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None)) if s is not None)


def _terminate(signum, frame) -> None:
    raise Terminated()


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """SIGTERM raises ``Terminated`` in the main thread while the block runs (by default it
    ends Python at once: no ``finally`` runs, workers are left, records say "running")."""
    if (threading.current_thread() is not threading.main_thread()
            or not hasattr(signal, "SIGTERM")
            or signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, None)):
        yield
        return
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Run the block whole, and take a Ctrl-C (SIGINT) that comes meanwhile after it, as a
    ``KeyboardInterrupt`` (or whatever the handler in place does); SIGTERM alike, when
    ``terminate_as_interrupt`` has made it an interrupt.

    Both are also blocked in this thread meanwhile, so that a process or thread started in
    the block inherits them blocked: a spawned worker keeps them so across ``exec`` until it
    decides what to do with them (``pwdsim.sim.engine.pool``). Only in the main thread, where
    Python handles signals; the mask only where POSIX has one (not on Windows). An exception of
    the block goes through unchanged.
    """
    outside = signal.getsignal(signal.SIGINT) is None  # a handler set outside Python
    if outside or threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = [s for s in _DEFERRED if s == signal.SIGINT or signal.getsignal(s) is _terminate]
    received: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: received.append(signum))
                for s in caught}
    masks = hasattr(signal, "pthread_sigmask")
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, set(_DEFERRED)) if masks else None
    try:
        yield
    finally:
        if masks:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a pending signal arrives here
        for s, handler in previous.items():  # after first running the recording handler
            signal.signal(s, handler)
        if received:
            signal.raise_signal(received[0])  # as if it came now
