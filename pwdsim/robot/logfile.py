"""The runtime's session log: pwdsim's log format (docs/logs.md), one row appended per turn.

Columns: ``person, session, turn, engagement, rate, difficulty, followed_up, response`` (as
``pwdsim.data.logs.COLUMNS``), then one column per declared sensor (its reading's level,
blank when not read), then ``policy`` and ``propensity``. CSV with a header, or JSON Lines
for a ``.jsonl`` name.

Atomic per turn: a turn's row is one ``write`` of one complete line to a file opened for
appending, handed to the operating system before ``record`` returns. A process killed at any
moment leaves every turn recorded before it; the turn in flight (chosen, not yet recorded) is
lost. With ``fsync`` each line is also forced to the disk before ``record`` returns, so that a
power cut loses no recorded turn either (it costs the disk's time: about 5 ms a turn measured
on the test machine, against a few microseconds). A line cut short (a power cut mid-write) is
dropped when the log is next opened, with a note.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

from pwdsim.data.logs import COLUMNS, POLICY_COLUMNS, record_fields
from pwdsim.errors import PolicyError


class TurnLog:
    """An append-only log at ``path`` with ``sensors`` columns; ``notes`` says what opening
    it repaired."""

    def __init__(self, path: str | Path, sensors: tuple[str, ...] = (), fsync: bool = False
                 ) -> None:
        self.path, self.fsync = Path(path), fsync
        self.jsonl = self.path.suffix.lower() in (".jsonl", ".ndjson")
        self.columns = (*COLUMNS, *[s for s in sensors if s not in COLUMNS], *POLICY_COLUMNS)
        self.notes: list[str] = []
        self.handle = self._open_held()
        try:
            self._prepare()
        except BaseException:
            self.close()
            raise

    def _open_held(self):
        """The log opened for appending and held (``pwdsim.results.atomic.hold``) until
        ``close``: a second runtime on the same log is refused, since its opening would cut
        the first one's line in flight as "incomplete", and two headers or two robots' turns
        would mix in one file."""
        from pwdsim.locks import hold

        try:
            handle = open(self.path, "ab", buffering=0)
        except OSError as exc:
            raise PolicyError(f"{self.path}: cannot open the log: {exc.strerror or exc}") from None
        try:
            self._hold = hold(self.path)
        except BlockingIOError:
            handle.close()
            raise PolicyError(f"{self.path}: another robot runtime is writing this log now; "
                              "give each robot its own log file (--log)") from None
        except OSError:
            self._hold = None  # no flock here: as before, unguarded
        return handle

    def _prepare(self) -> None:
        try:
            raw = self.path.read_bytes()
        except FileNotFoundError:
            raw = b""
        except OSError as exc:
            raise PolicyError(f"{self.path}: cannot open the log: {exc.strerror or exc}") from None
        if raw and not raw.endswith(b"\n"):
            cut = raw.rfind(b"\n") + 1
            with open(self.path, "r+b") as f:
                f.truncate(cut)
            self.notes.append(f"{self.path}: dropped an incomplete last line ({len(raw) - cut} "
                              "bytes: a turn cut short)")
            raw = raw[:cut]
        if self.jsonl:
            return
        if not raw:
            self._append(self._line(self.columns))
            return
        header = tuple(next(csv.reader([raw.split(b"\n", 1)[0].decode("utf-8-sig")])))
        if header != self.columns:
            raise PolicyError(f"{self.path}: this log has the columns {', '.join(header)}, not "
                              f"{', '.join(self.columns)}; give a new log file, or the same "
                              "sensors as the robot that wrote it")

    def _line(self, fields) -> bytes:
        out = io.StringIO()
        csv.writer(out, lineterminator="\n").writerow(fields)
        return out.getvalue().encode("utf-8")

    def _append(self, line: bytes) -> None:
        with open(self.path, "ab") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())

    def write(self, record: dict) -> None:
        """Append one turn (a dict of the columns) as one line, with the operating system (and
        on the disk, with ``fsync``) when this returns."""
        if self.jsonl:
            line = (json.dumps({c: record.get(c) for c in self.columns}) + "\n").encode("utf-8")
        else:
            line = self._line(record_fields(record, self.columns))
        self.handle.write(line)
        self.handle.flush()
        if self.fsync:
            os.fsync(self.handle.fileno())

    def close(self) -> None:
        from pwdsim.locks import release

        self.handle.close()
        release(self._hold)
        self._hold = None
