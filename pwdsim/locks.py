"""Files one process owns for its life: a sweep its folder, a robot runtime its log.

``hold`` takes an advisory ``flock`` without waiting; the owner's death, SIGKILL included,
releases it, so a held file is proof of a live owner (a pid written in a file is not: pids are
reused). A base module, beside ``errors``: the robot runtime holds its log without importing
the simulator.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path


def hold(path: Path) -> int | None:
    """A descriptor of the existing file ``path`` holding an exclusive ``flock``, taken
    without waiting, for as long as one process owns the file (a sweep its folder, a robot its
    log): ``BlockingIOError`` when another process (or another open here) holds it; ``None``
    where there is no ``flock`` (not POSIX, or a file system that refuses it). Closing the
    descriptor releases it, and so does the owner's death, SIGKILL included: a held lock is
    proof of a live owner, which a pid written in a file is not (pids are reused)."""
    try:
        import fcntl
    except ImportError:
        return None
    handle = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(handle)
        raise
    except OSError:
        os.close(handle)
        return None
    return handle


def release(handle: int | None) -> None:
    """Release a ``hold`` (nothing for ``None``)."""
    if handle is not None:
        with contextlib.suppress(OSError):
            os.close(handle)
