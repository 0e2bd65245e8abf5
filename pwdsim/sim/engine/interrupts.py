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


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Run the block whole, and take a Ctrl-C (SIGINT) that comes meanwhile after it, as a
    ``KeyboardInterrupt`` (or whatever the handler in place does).

    SIGINT is also blocked in this thread meanwhile, so that a process or thread started in
    the block inherits it blocked: a spawned worker keeps it so across ``exec`` until it
    decides what to do with it (``pwdsim.sim.engine.pool``). Only in the main thread, where Python
    handles signals; the mask only where POSIX has one (not on Windows). An exception of the
    block goes through unchanged.
    """
    outside = signal.getsignal(signal.SIGINT) is None  # a handler set outside Python
    if outside or threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum))
    masks = hasattr(signal, "pthread_sigmask")
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if masks else None
    try:
        yield
    finally:
        if masks:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a pending SIGINT arrives here
        signal.signal(signal.SIGINT, previous)  # which first runs the recording handler
        if received:
            signal.raise_signal(signal.SIGINT)  # as if it came now
