"""Session logs: one row per turn, in CSV or JSON Lines (docs/logs.md).

Columns: ``person, session, turn, engagement, rate, difficulty, followed_up, response``.
``engagement`` is blank when it was not annotated; ``response`` (``relevant``, ``irrelevant``,
``none``) is blank when the robot did not follow up. A log of a profile with sensors may have
one more column per sensor, named as the sensor, holding the level it read at that turn
(blank when it was not read); the reader reads the columns of the sensors it is given. Extra columns are ignored and named in a
note. The reader is a generator: it holds one row whatever the file's length. A bad row is a
``LogError`` at ``FILE:LINE:COL``, where COL is the field's number in the row (a spreadsheet's
column; for JSON Lines, 1).

Bounds: a line is at most ``MAX_LINE_BYTES`` bytes and a JSON Lines object nests at most
``MAX_DEPTH`` levels (``pwdsim.profiles.inputs``), so memory stays small whatever the file holds
(a 200 MB file with no line break is refused at its first line, not read whole); a FIFO or a
device (``/dev/zero``) is refused before a byte is read. Lines end as any spreadsheet ends
them: ``\n``, ``\r\n`` or ``\r`` alone (Mac Excel's "CSV (Macintosh)"). A field cannot hold a
line break: a quote left open is reported at its own line and column. Header names are read
in any case (``Person``), and numbers as ``pwdsim.profiles.inputs.parse_number`` reads them,
as in a profile (no ``0_1``, no ``١``).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

from pwdsim.errors import PwdsimError
from pwdsim.profiles.diagnostics import Diagnostic, clip, did_you_mean
from pwdsim.profiles.inputs import (
    MAX_JSON_DEPTH,
    BadField,
    NotRegular,
    csv_fields,
    json_depth,
    open_regular,
    parse_number,
    parse_whole,
)
from pwdsim.vocab import DIFFICULTIES, ENGAGEMENT_LEVELS, OUTCOMES

#: The columns of a log, in the order the writer writes them.
COLUMNS = ("person", "session", "turn", "engagement", "rate", "difficulty", "followed_up",
           "response")
#: The columns of a turn played under a policy file (``pwdsim.policy.format``): its ``ref``
#: and the probability it gave the action taken. Optional; read when present.
POLICY_COLUMNS = ("policy", "propensity")
#: The columns a log must have (``engagement`` may be absent: nothing annotated).
REQUIRED = tuple(c for c in COLUMNS if c != "engagement")
TRUE_WORDS = ("true", "yes", "1")
FALSE_WORDS = ("false", "no", "0")
#: How far a rate in a log may be from one of the action set's (written as 0.30000000000000004).
RATE_TOLERANCE = 1e-9
#: The longest line read, in bytes: a row of a log is under 200; a file without line breaks
#: (a binary file, a broken export) is refused at this many instead of read whole.
MAX_LINE_BYTES = 64 << 10
#: How much is read at a time.
_CHUNK = 8 << 10


class LogError(PwdsimError):
    """A session log could not be read: the message says where (FILE:LINE:COL) and why."""

    def __init__(self, diagnostic: Diagnostic):
        self.diagnostic = diagnostic
        super().__init__(problems=[diagnostic.format()])


class LogRow(NamedTuple):
    """One turn of a log. ``engagement`` and ``response`` are None when blank; ``line`` is the
    row's line in the file (for messages)."""

    person: str
    session: str
    turn: int
    engagement: str | None
    rate: float
    difficulty: str
    followed_up: bool
    response: str | None
    line: int = 0
    readings: tuple[str | None, ...] = ()
    policy: str | None = None
    propensity: float | None = None


@dataclass
class LogReader:
    """A log file read row by row: ``rows()`` is a generator; ``notes`` (extra columns
    ignored, the separator used) and ``sha256`` (of the bytes read, complete once ``rows()``
    is exhausted) fill in as it goes. ``rates``: the action set's follow-up rates."""

    path: Path
    rates: tuple[float, ...]
    display: str = ""
    notes: list[str] = field(default_factory=list)
    sha256: str = ""
    turn_col: int = 1
    sensors: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        self.display = self.display or str(self.path)

    def error(self, line: int, col: int, where: str, message: str) -> LogError:
        return LogError(Diagnostic(self.display, line, col, "error", where, message))

    def rows(self) -> Iterator[LogRow]:
        """Every row, checked, in file order; ``LogError`` at the first bad one."""
        digest = hashlib.sha256()
        try:
            handle = open_regular(self.path)
        except FileNotFoundError:
            raise self.error(0, 0, "", "no such file; give the path of a session log "
                             "(docs/logs.md)") from None
        except NotRegular as exc:
            raise self.error(0, 0, "", exc.reason) from None
        except (OSError, ValueError) as exc:
            raise self.error(0, 0, "", "cannot be read: "
                             f"{getattr(exc, 'strerror', None) or exc}") from None
        with handle:
            lines = self._decoded(handle, digest)
            jsonl = self.path.suffix.lower() in (".jsonl", ".ndjson")
            parsed = self._jsonl(lines) if jsonl else self._csv(lines)
            order = _TurnOrder(self)
            for raw, line, cols in parsed:
                row = self._row(raw, line, cols)
                order.check(row)
                yield row
        self.sha256 = digest.hexdigest()

    def _decoded(self, handle, digest) -> Iterator[str]:
        """The file's lines as text, each without its line end (``\n``, ``\r\n`` or ``\r``),
        the BOM dropped; a non-UTF-8 byte is an error at its line and column (the
        character's position), a line over ``MAX_LINE_BYTES`` an error at its line."""
        for number, raw in enumerate(_lines(handle, digest), start=1):
            if raw is None:
                raise self.error(number, 1, "", f"the line is longer than {MAX_LINE_BYTES:,} "
                                 "bytes; a log has one short row per line (is this a log?)")
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                col = len(raw[:exc.start].decode("utf-8", errors="replace")) + 1
                raise self.error(number, col, "", "the file is not UTF-8 text; save it as "
                                 "UTF-8 (a spreadsheet's 'CSV UTF-8' format)") from None
            if number == 1 and text.startswith("\ufeff"):
                text = text[1:]
            yield text

    def _fields(self, text: str, line: int, delimiter: str) -> list[str]:
        try:
            return csv_fields(text, delimiter)
        except BadField as exc:
            raise self.error(line, exc.col, "", exc.message) from None

    def _csv(self, lines: Iterator[str]) -> Iterator[tuple[dict, int, dict]]:
        first = next(lines, None)
        if first is None or not first.strip():
            raise self.error(1, 1, "", "the log is empty; its first line names the columns: "
                             + ", ".join(COLUMNS))
        delimiter = ";" if first.count(";") > first.count(",") else ","
        if delimiter == ";":
            self.notes.append("columns separated by ';' (a spreadsheet's export)")
        header = [h.strip().lower() for h in self._fields(first, 1, delimiter)]
        cols = self._header(header, {name: i + 1 for i, name in enumerate(header)})
        for sensor in self.sensors:  # a JSONL row may leave out a blank key; a CSV header not
            if sensor.lower() not in header:
                raise self.error(1, 1, "", f"missing column '{sensor}', the sensor whose "
                                 "readings were asked for; a sensor's readings are in a column "
                                 "named as the sensor (docs/logs.md)")
        for line, text in enumerate(lines, start=2):
            fields = self._fields(text, line, delimiter)
            if not any(f.strip() for f in fields):
                continue
            if len(fields) < len(header):
                raise self.error(line, len(fields) + 1, header[len(fields)],
                                 f"the row has {len(fields)} fields, the header "
                                 f"{len(header)}; fill in every column (blank fields stay, "
                                 "as empty between separators)")
            yield dict(zip(header, fields)), line, cols

    def _jsonl(self, lines: Iterator[str]) -> Iterator[tuple[dict, int, dict]]:
        cols = None
        for line, text in enumerate(lines, start=1):
            if not text.strip():
                continue
            if json_depth(text.encode("utf-8", "surrogatepass")) > MAX_JSON_DEPTH:
                raise self.error(line, 1, "", f"nested more than {MAX_JSON_DEPTH} levels deep; "
                                 "a row is one flat object of the keys " + ", ".join(COLUMNS))
            try:
                raw = json.loads(text)
            except ValueError as exc:
                raise self.error(line, getattr(exc, "colno", 1), "", "not a JSON object: "
                                 f"{getattr(exc, 'msg', 'invalid JSON')}; write one object "
                                 "per line") from None
            if not isinstance(raw, dict):
                raise self.error(line, 1, "", "not a JSON object; write one object per line, "
                                 "with the keys " + ", ".join(COLUMNS))
            raw = {k.strip().lower(): v for k, v in raw.items()}  # keys as a header's names
            if cols is None:
                cols = self._header(list(raw), {name: 1 for name in COLUMNS}, line)
            for name in REQUIRED:
                if name not in raw:
                    raise self.error(line, 1, name, f"missing key '{name}'; every row needs "
                                     + ", ".join(REQUIRED))
            yield {k: "" if v is None else str(v).lower() if isinstance(v, bool) else str(v)
                   for k, v in raw.items()}, line, cols

    def _header(self, names: list[str], cols: dict[str, int], line: int = 1) -> dict[str, int]:
        for name in REQUIRED:
            if name not in names:
                hint = next((did_you_mean(n, list(COLUMNS)) for n in names
                             if did_you_mean(n, list(COLUMNS)).endswith(f"'{name}'?)")), "")
                raise self.error(line, 1, "", f"missing column '{name}'{hint}; a log has the "
                                 "columns " + ", ".join(COLUMNS) + " (engagement optional)")
        self.turn_col = cols.get("turn", 1)
        extra = [clip(n) for n in names
                 if n not in COLUMNS + POLICY_COLUMNS and n not in self.sensors]
        if extra:
            self.notes.append("ignored the columns " + ", ".join(extra))
        return cols

    def _row(self, raw: dict, line: int, cols: dict[str, int]) -> LogRow:
        def cell(name: str) -> str:
            return raw.get(name, "").strip()

        def bad(name: str, message: str) -> LogError:
            return self.error(line, cols.get(name, 1), name, message)

        turn_text = cell("turn")
        turn = parse_whole(turn_text)
        if turn is None:
            raise bad("turn", f"'{clip(turn_text)}' is not a turn number; number a session's "
                      "turns 1, 2, 3, ...")
        if turn < 1:
            raise bad("turn", f"turn {turn}: number a session's turns from 1")
        engagement = cell("engagement").lower() or None
        if engagement is not None and engagement not in ENGAGEMENT_LEVELS:
            raise bad("engagement", f"unknown engagement '{clip(engagement)}'"
                      f"{did_you_mean(engagement, list(ENGAGEMENT_LEVELS))}; use "
                      f"{', '.join(ENGAGEMENT_LEVELS)}, or leave it blank when not annotated")
        rate_text = cell("rate")
        rate = parse_number(rate_text.replace(",", "."))
        if rate is None:
            raise bad("rate", f"'{clip(rate_text)}' is not a follow-up rate; write a number "
                      "such as 0.5")
        known = [r for r in self.rates if abs(r - rate) <= RATE_TOLERANCE]
        if not known:
            raise bad("rate", f"rate {clip(rate_text)} is not in the action set ("
                      + ", ".join(f"{r:g}" for r in self.rates) + "); use one of these, or "
                      "give the rates in an experiment file (--experiment)")
        difficulty = cell("difficulty").lower()
        if difficulty not in DIFFICULTIES:
            raise bad("difficulty", f"unknown difficulty '{clip(difficulty)}'"
                      f"{did_you_mean(difficulty, list(DIFFICULTIES))}; use "
                      + ", ".join(DIFFICULTIES))
        followed_text = cell("followed_up").lower()
        if followed_text not in TRUE_WORDS + FALSE_WORDS:
            raise bad("followed_up", f"'{clip(followed_text)}' is not true or false; write "
                      "true when the robot asked its follow-up question, else false")
        followed = followed_text in TRUE_WORDS
        response = cell("response").lower() or None
        if response is not None and response not in OUTCOMES:
            raise bad("response", f"unknown response '{clip(response)}'"
                      f"{did_you_mean(response, list(OUTCOMES))}; use "
                      f"{', '.join(OUTCOMES)}, or leave it blank when there was no follow-up")
        if followed and response is None:
            raise bad("response", "the robot followed up but no response is given; write "
                      "relevant, irrelevant or none (none: the person did not answer)")
        if not followed and response is not None:
            raise bad("response", f"response '{response}' after no follow-up; leave it blank, "
                      "or set followed_up to true")
        propensity_text = cell("propensity")
        propensity = None
        if propensity_text:
            try:
                propensity = float(propensity_text)
            except ValueError:
                propensity = -1.0
            if not 0 < propensity <= 1:
                raise bad("propensity", f"'{clip(propensity_text)}' is not a probability above "
                          "0; it is the probability the policy gave the action taken")
        readings = []
        for sensor in self.sensors:
            read = cell(sensor).lower() or None
            if read is not None and read not in ENGAGEMENT_LEVELS:
                raise bad(sensor, f"unknown reading '{clip(read)}' of sensor {sensor}"
                          f"{did_you_mean(read, list(ENGAGEMENT_LEVELS))}; use "
                          f"{', '.join(ENGAGEMENT_LEVELS)}, or leave it blank when not read")
            readings.append(read)
        return LogRow(cell("person"), cell("session"), turn, engagement, known[0], difficulty,
                      followed, response, line, tuple(readings), cell("policy") or None,
                      propensity)


def _lines(handle, digest) -> Iterator[bytes | None]:
    """The lines of a binary file without their ends (``\n``, ``\r\n``, ``\r``), read
    ``_CHUNK`` bytes at a time; ``None`` for a line over ``MAX_LINE_BYTES`` (then stops), so
    that memory is bounded by the longest line allowed. ``digest`` sees every byte read."""
    pending = b""
    while True:
        chunk = handle.read(_CHUNK)
        digest.update(chunk)
        data = pending + chunk
        start = 0
        while True:
            cut = _next_end(data, start)
            if cut is None:
                break
            end, after = cut
            if after > len(data) - 1 and data[end:end + 1] == b"\r" and chunk:
                break  # a \r at the end of what is read: a \n may follow in the next chunk
            if end - start > MAX_LINE_BYTES:
                yield None
                return
            yield data[start:end]
            start = after
        pending = data[start:]
        if len(pending) > MAX_LINE_BYTES + 1:
            yield None
            return
        if not chunk:
            if pending:
                yield pending
            return


def _next_end(data: bytes, start: int) -> tuple[int, int] | None:
    """(where the line starting at ``start`` ends, where the next starts), or None."""
    n, r = data.find(b"\n", start), data.find(b"\r", start)
    if n < 0 and r < 0:
        return None
    if r < 0 or (0 <= n < r):
        return n, n + 1
    return (r, r + 2) if data[r + 1:r + 2] == b"\n" else (r, r + 1)


class _TurnOrder:
    """Checks that each session's turns are 1, 2, 3, ... on consecutive rows, holding only the
    current session: a session whose rows are split apart is caught where its second part
    starts (at a turn other than 1); one given twice in full is not (that would need memory
    growing with the sessions)."""

    def __init__(self, reader: LogReader):
        self.reader = reader
        self.current: tuple[str, str] | None = None
        self.last = 0

    def check(self, row: LogRow) -> None:
        key = (row.person, row.session)
        if key != self.current:
            self.current, self.last = key, 0
        if row.turn != self.last + 1:
            expected = self.last + 1
            where = "this session" if expected > 1 else "a session's first row"
            raise self.reader.error(
                row.line, self.reader.turn_col, "turn",
                f"turn {row.turn} out of order: turn {expected} was expected at {where}; "
                "sort the log by person, session and turn, a session's rows together")
        self.last = row.turn


def read_log(path: Path | str, rates: Iterable[float], display: str | None = None,
             sensors: Iterable[str] = ()) -> LogReader:
    """A ``LogReader`` for ``path`` (``.csv``, or ``.jsonl`` for JSON Lines); iterate its
    ``rows()``. ``sensors``: the sensor columns to read (a row's ``readings``, in this order;
    a column absent from the log reads blank)."""
    return LogReader(Path(path), tuple(float(r) for r in rates), display or str(path),
                     sensors=tuple(sensors))


def log_format(path: Path | str) -> str:
    """``jsonl`` for a ``.jsonl``/``.ndjson`` name, else ``csv``."""
    return "jsonl" if Path(path).suffix.lower() in (".jsonl", ".ndjson") else "csv"


def log_text(rows: Iterable[LogRow], fmt: str = "csv", sensors: tuple[str, ...] = ()) -> str:
    """The text of a log of ``rows`` in ``fmt`` (``csv`` or ``jsonl``); ``sensors``: the
    names of the sensor columns after the others, one per entry of each row's ``readings``."""
    out = io.StringIO()
    rows = list(rows)
    columns = (COLUMNS + tuple(sensors)
               + (POLICY_COLUMNS if any(r.policy for r in rows) else ()))
    if fmt == "jsonl":
        for row in rows:
            out.write(json.dumps(_as_record(row, columns, sensors)) + "\n")
        return out.getvalue()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow(record_fields(_as_record(row, columns, sensors), columns))
    return out.getvalue()


def record_fields(record: dict, columns: tuple[str, ...]) -> list:
    """A record's CSV fields: None blank, booleans ``true``/``false``, numbers as Python
    writes them."""
    return ["" if record.get(c) is None else str(record[c]).lower()
            if isinstance(record[c], bool) else record[c] for c in columns]


def _as_record(row: LogRow, columns: tuple[str, ...] = COLUMNS,
               sensors: tuple[str, ...] = ()) -> dict:
    record = {"person": row.person, "session": row.session, "turn": row.turn,
              "engagement": row.engagement, "rate": float(row.rate),
              "difficulty": row.difficulty, "followed_up": bool(row.followed_up),
              "response": row.response}
    # A row from a source that read no sensor (a policy file's robot) has its readings blank.
    for name, read in zip(sensors, row.readings or (None,) * len(sensors), strict=True):
        record[name] = read
    if "policy" in columns:
        record["policy"], record["propensity"] = row.policy, row.propensity
    return record
