"""What every reader of a user's file shares: numbers read one way, regular files only, and at
most ``MAX_MESSAGES`` messages.

Numbers: ``parse_number`` and ``parse_whole`` accept exactly what YAML 1.2's core schema reads
as a number (``0.5``, ``.5``, ``-3``, ``1e-3``), in ASCII digits. Python's own ``float`` and
``int`` also take ``0_1`` (digit grouping), ``١`` (Arabic-Indic digits), ``inf``, ``nan`` and
surrounding spaces; a log (``pwdsim fit``), a response table (``pwdsim import``) and a profile
then read ``0.4_0`` differently, so every reader calls these instead.

Files: ``open_regular`` opens without blocking and refuses anything but a regular file (a FIFO
named ``log.csv`` would block the reader forever, ``/dev/zero`` would never end) before a byte
is read, and refuses a file over a reader's limit by its size, without reading it.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import BinaryIO

#: A number as YAML 1.2's core schema reads one, and nothing else (ASCII digits only: in a
#: ``str`` pattern ``[0-9]`` is those ten, where ``\d`` is any script's digits).
NUMBER = re.compile(r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?")
#: A whole number: digits with an optional sign.
WHOLE = re.compile(r"[-+]?[0-9]+")

#: Messages a command prints about one input before it stops, saying how many more there are
#: (a compiler's habit: clang stops at 20). The first ones are the ones to fix first.
MAX_MESSAGES = 20


def parse_number(text: str) -> float | None:
    """The number ``text`` writes (``NUMBER``, surrounding spaces allowed), or None."""
    text = text.strip()
    return float(text) if NUMBER.fullmatch(text) else None


def parse_whole(text: str) -> int | None:
    """The whole number ``text`` writes (``WHOLE``, surrounding spaces allowed), or None."""
    text = text.strip()
    return int(text) if WHOLE.fullmatch(text) else None


def capped(lines: list[str], limit: int = MAX_MESSAGES) -> list[str]:
    """The first ``limit`` of ``lines`` and, when there are more, one line counting the rest."""
    if len(lines) <= limit:
        return list(lines)
    rest = len(lines) - limit
    return [*lines[:limit], f"... and {rest:,} more problem{'s' if rest > 1 else ''} "
                            f"(fix these first; only the first {limit} are shown)"]


class NotRegular(Exception):
    """The path names no regular file; ``reason`` says what it is, in words for a message."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class TooLarge(Exception):
    """A regular file over the reader's limit; ``size`` is its size in bytes."""

    def __init__(self, size: int) -> None:
        super().__init__(size)
        self.size = size


def open_regular(path: Path | str, max_bytes: int | None = None) -> BinaryIO:
    """``path`` opened for reading in binary, once it is known to be a regular file of at most
    ``max_bytes`` bytes (None: any size). Raises ``NotRegular`` (a folder, a FIFO, a device, a
    socket: found by the descriptor's own ``fstat``, after an open that does not block, so that
    a FIFO swapped in after a check cannot block either), ``TooLarge``, and ``OSError`` as
    ``open`` does (``FileNotFoundError``, ``PermissionError``, a name too long)."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    flags |= getattr(os, "O_BINARY", 0)
    try:
        handle = os.open(path, flags)
    except IsADirectoryError:
        raise NotRegular("is a folder, not a file") from None
    try:
        info = os.fstat(handle)
        if stat.S_ISDIR(info.st_mode):
            raise NotRegular("is a folder, not a file")
        if not stat.S_ISREG(info.st_mode):
            raise NotRegular("is not a regular file (a pipe, a device or a socket); give the "
                             "path of a file")
        if max_bytes is not None and info.st_size > max_bytes:
            raise TooLarge(info.st_size)
        if hasattr(os, "set_blocking"):
            os.set_blocking(handle, True)
        return os.fdopen(handle, "rb")
    except BaseException:
        os.close(handle)
        raise
