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

import csv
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

#: How deep a JSON document may nest (a log's row, a request of the ``serve`` page): both are
#: one or two levels; 100,000 ``[`` would exhaust Python's stack in ``json.loads``.
MAX_JSON_DEPTH = 32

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


def json_depth(raw: bytes) -> int:
    """How deeply the JSON text ``raw`` nests its ``[`` and ``{`` (brackets inside strings not
    counted), found in one pass over the bytes without parsing, stopping once past
    ``MAX_JSON_DEPTH``: the answer bounds what ``json.loads`` would recurse into."""
    depth = deepest = 0
    in_string = escaped = False
    for byte in raw:
        if in_string:
            if escaped:
                escaped = False
            elif byte == 0x5C:  # backslash
                escaped = True
            elif byte == 0x22:  # "
                in_string = False
        elif byte == 0x22:
            in_string = True
        elif byte in (0x5B, 0x7B):  # [ {
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > MAX_JSON_DEPTH:
                    return deepest
        elif byte in (0x5D, 0x7D):
            depth -= 1
    return deepest


#: Where a line ends, as spreadsheets end them: ``\r\n`` (Windows), ``\n``, or ``\r`` alone
#: (Mac Excel's "CSV (Macintosh)"). Not ``str.splitlines``, which also splits at ``\v``,
#: ``\f`` and other characters that the ``csv`` module and every spreadsheet keep in a line.
LINE_END = re.compile(r"\r\n|\r|\n")


def split_lines(text: str) -> list[str]:
    """The lines of ``text``, without their ends (``LINE_END``); none after a final end."""
    lines = LINE_END.split(text)
    return lines[:-1] if lines and lines[-1] == "" else lines


class BadField(Exception):
    """A line that is not CSV; ``col`` (1-based) and ``message`` say where and why."""

    def __init__(self, col: int, message: str) -> None:
        super().__init__(message)
        self.col = col
        self.message = message


def csv_fields(line: str, delimiter: str) -> list[str]:
    """The fields of one line of CSV (no line break inside a field: a quote left open is an
    error at its own line, not at the end of the file that a quoted field would run to).
    ``BadField`` for an open quote, or a field over the ``csv`` module's limit (131,072
    characters)."""
    try:
        return next(csv.reader([line], delimiter=delimiter, strict=True), [])
    except csv.Error as exc:
        if "field larger than field limit" in str(exc):
            raise BadField(1, f"a field is longer than {csv.field_size_limit():,} "
                           "characters; a cell holds a word or a number") from None
        quote = _open_quote(line, delimiter)
        raise BadField(quote + 1, "a quote (\") opened here is not closed on its line; "
                       "close it, or remove it (a field cannot hold a line break)") from None


def _open_quote(text: str, delimiter: str) -> int:
    """The index in ``text`` of the quote that opens a field left unclosed (0 if none is
    found): a quote at a field's start (``""`` inside a quoted field is a quote)."""
    k, inside, opened, field_start = 0, False, 0, True
    while k < len(text):
        c = text[k]
        if inside:
            if c == '"':
                if text[k + 1:k + 2] == '"':
                    k += 1
                else:
                    inside = False
        elif c == '"' and field_start:
            inside, opened = True, k
        elif c == delimiter:
            field_start = True
            k += 1
            continue
        if not c.isspace():
            field_start = False
        k += 1
    return opened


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
