"""Response tables as spreadsheets write them: ``pwdsim import`` reads one, ``show --csv`` writes one.

A table has a header row and one row per (engagement, difficulty) cell, with the columns
``engagement, difficulty, relevant, irrelevant`` and optionally ``none`` (any order, any case).
It may come from any spreadsheet: ``,`` or ``;`` between cells (the separator of the header
row), decimal commas where ``;`` separates (``0,7``), a byte-order mark, and probabilities
written as percentages (``85`` or ``85%``, divided by 100 with a note; a table is read as
percentages when any of its numbers has ``%`` or is above 1). A cell may hold a range,
``0.6..0.8`` (or ``60..80``, ``60%..80%``). Every bad cell is reported with its row and
column (``table.csv:3:4: error: relevant: ... (cell D3)``), all at once, and nothing is written.
The profile is checked as ``pwdsim validate`` checks one, its errors placed at the table's
cells, and written as a commented profile (``pwdsim.profiles.template``).
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pwdsim.errors import ProfileError, SettingsError
from pwdsim.profiles.diagnostics import Diagnostic, Positions, did_you_mean, short
from pwdsim.profiles.inputs import (
    BadField,
    NotRegular,
    TooLarge,
    csv_fields,
    open_regular,
    parse_number,
    split_lines,
)
from pwdsim.vocab import COGNITION_LEVELS, DIFFICULTIES, ENGAGEMENT_LEVELS

COLUMNS = ("engagement", "difficulty", "relevant", "irrelevant", "none")
REQUIRED = COLUMNS[:4]
PROBABILITIES = ("relevant", "irrelevant", "none")
#: Tables are a few rows; anything this large is refused before it is parsed.
MAX_BYTES = 1 << 20



@dataclass
class Imported:
    """A table read: the profile, its YAML text as ``import`` writes it, and notes on how the
    numbers were read (percentages, decimal commas)."""

    profile: Any
    text: str
    notes: list[str] = field(default_factory=list)


def _cell(col: int, row: int) -> str:
    """``C3``: a spreadsheet's name of the cell at 1-based ``col`` and ``row``."""
    letters = ""
    while col:
        col, rest = divmod(col - 1, 26)
        letters = chr(65 + rest) + letters
    return f"{letters}{row}"


def _read(path: Path, name: str) -> str:
    try:
        with open_regular(path, MAX_BYTES) as file:  # a FIFO or a device: refused unopened
            raw = file.read(MAX_BYTES + 1)
    except FileNotFoundError:
        raise ProfileError([Diagnostic(name, 0, 0, "error", "", "no such file; check the path")]) from None
    except NotRegular as exc:
        raise ProfileError([Diagnostic(name, 0, 0, "error", "", exc.reason)]) from None
    except TooLarge:
        raw = None  # refused below, unread
    except OSError as exc:
        raise ProfileError([Diagnostic(name, 0, 0, "error", "",
                                       f"cannot be read: {exc.strerror or exc}")]) from None
    if raw is None or len(raw) > MAX_BYTES:
        raise ProfileError([Diagnostic(name, 0, 0, "error", "",
                                       "is over 1 MB; a response table is a few rows")])
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ProfileError([Diagnostic(
            name, line, 1, "error", "", "is not UTF-8 text; save it as 'CSV UTF-8' from the "
            "spreadsheet")]) from None


def _rows(lines: list[str], separator: str, name: str) -> list[list[str]]:
    """The cells of each line (row k is line k + 1); ``ProfileError`` at the first line that
    is not CSV (an open quote, at its column; a cell over the csv module's limit)."""
    rows = []
    for number, line in enumerate(lines, 1):
        try:
            rows.append(csv_fields(line, separator))
        except BadField as exc:
            raise ProfileError([Diagnostic(name, number, exc.col, "error", "", exc.message)]) from None
    return rows


def read_table(path: Path | str, *, display: str | None = None) -> tuple[dict, Positions, list[str]]:
    """The responses a table gives, as a profile's ``responses`` mapping (numbers, or range
    text), the positions of its cells (for the checker's messages), and notes. Raises
    ``ProfileError`` with one diagnostic per bad cell."""
    name = display or str(path)
    text = _read(Path(path), name)
    lines = split_lines(text)  # as csv splits them: \r alone too, never at \v or \f
    if not any(line.strip() for line in lines):
        raise ProfileError([Diagnostic(name, 1, 1, "error", "", "the table is empty; give a "
                                       "header row (engagement, difficulty, relevant, "
                                       "irrelevant) and a row per cell")])
    header_line = next(i for i, line in enumerate(lines) if line.strip())
    separator = ";" if ";" in lines[header_line] else ","
    problems: list[Diagnostic] = []
    notes: list[str] = []
    rows = _rows(lines, separator, name)

    def fail(row: int, col: int, where: str, message: str) -> None:
        cell = f" (cell {_cell(col, row)})" if col else ""
        problems.append(Diagnostic(name, row, col or 1, "error", where, message + cell))

    header_row = header_line + 1
    columns: dict[str, int] = {}
    for k, heading in enumerate(rows[header_line], 1):
        key = heading.strip().lower()
        if key in columns:
            fail(header_row, k, key, f"the column '{key}' is given twice; keep one")
        elif key not in COLUMNS:
            fail(header_row, k, "", f"unknown column {short(heading.strip(), 30)}"
                 f"{did_you_mean(key, list(COLUMNS))}; the columns are "
                 f"{', '.join(REQUIRED)} and optionally none")
        else:
            columns[key] = k
    missing = [c for c in REQUIRED if c not in columns]
    if missing:
        hint = (" (the cells are separated by ',' here: a ';' export puts every cell in one "
                "column only if the header has no ';')" if len(rows[header_line]) == 1 else "")
        fail(header_row, 0, "", f"the header lacks the column{'s' if len(missing) > 1 else ''} "
             f"{', '.join(missing)}{hint}")
        raise ProfileError(problems)
    body = [(i + 1, r) for i, r in enumerate(rows) if i > header_line and any(c.strip() for c in r)]
    raw_numbers = []  # (row, col, column, text)
    seen: dict[tuple[str, str], int] = {}
    cells: dict[tuple[str, str], int] = {}
    for number, row in body:
        if len(row) > len(rows[header_line]):
            fail(number, len(rows[header_line]) + 1, "",
                 f"this row has {len(row)} cells but the header {len(rows[header_line])}"
                 + ("; with ',' between cells a decimal comma splits a number: use a decimal "
                    "point, or ';' between cells" if separator == "," else ""))
            continue
        values = {c: (row[k - 1].strip() if k - 1 < len(row) else "") for c, k in columns.items()}
        ok = True
        for column, options in (("engagement", ENGAGEMENT_LEVELS), ("difficulty", DIFFICULTIES)):
            word = values[column].lower()
            if word not in options:
                shown = f"'{short(values[column])[1:-1]}'" if values[column] else "nothing"
                fail(number, columns[column], column, f"{shown} is not a{'n' if column[0] == 'e' else ''} "
                     f"{column}{did_you_mean(word, list(options))}; use one of {', '.join(options)}")
                ok = False
        key = (values["engagement"].lower(), values["difficulty"].lower())
        if ok and key in seen:
            fail(number, columns["difficulty"], "difficulty",
                 f"{key[0]} engagement, {key[1]} is also row {seen[key]}; give each cell once")
            ok = False
        for column in PROBABILITIES:
            if column not in columns:
                continue
            if not values[column]:
                if column != "none":
                    fail(number, columns[column], column, f"the {column} rate is missing")
                    ok = False
                continue
            raw_numbers.append((number, columns[column], column, values[column], key))
        if ok:
            seen[key] = number
            cells[key] = number
    percent = any("%" in t for *_, t, _ in raw_numbers)
    parsed: dict[tuple[int, int], list[float]] = {}
    comma = False
    for number, col, column, text, _ in raw_numbers:
        ends = []
        for part in (text.split("..") if ".." in text else [text]):
            part = part.strip().rstrip("%").strip()
            if separator == ";" and re.fullmatch(r"[+-]?[0-9]*,[0-9]+", part):
                part, comma = part.replace(",", "."), True
            number_read = parse_number(part)
            if number_read is None:
                ends = None
                break
            ends.append(number_read)
        if ends is None or len(ends) > 2:
            hint = ("; with ',' between cells write a decimal point" if separator == "," and ","
                    in text else "")
            fail(number, col, column, f"'{short(text)[1:-1]}' is not a number nor a range such "
                 f"as 0.6..0.8{hint}")
            continue
        parsed[(number, col)] = ends
    everything = [e for ends in parsed.values() for e in ends]
    percent = percent or (any(e > 1 for e in everything)
                          and not any(0 < e < 1 for e in everything))
    if comma:
        notes.append("read decimal commas (0,7) as decimal points (0.7)")
    if percent:
        notes.append("read the numbers as percentages and divided them by 100 (85 -> 0.85)")
    responses: dict[str, dict[str, dict[str, Any]]] = {}
    positions = Positions()
    for number, col, column, text, key in raw_numbers:
        ends = parsed.get((number, col))
        if ends is None:
            continue
        if percent:
            if any(0 < e < 1 for e in ends) and "%" not in text:
                fail(number, col, column, f"{text} looks like a fraction, but the "
                     "table's other numbers are percentages; write every number the same way")
                continue
            ends = [round(e / 100, 12) for e in ends]
        if any(e < 0 or e > 1 for e in ends):
            top = "100%" if percent else ("1 (the table's other numbers are fractions; write "
                                          "them all as percentages or all as fractions)")
            fail(number, col, column, f"{text} is out of range: a probability is from 0 to {top}")
            continue
        if key not in cells:
            continue
        value: Any = ends[0] if len(ends) == 1 else f"{ends[0]!r}..{ends[1]!r}"
        responses.setdefault(key[0], {}).setdefault(key[1], {})[column] = value
        positions.values[("responses", *key, column)] = (number, col)
        positions.keys[("responses", *key, column)] = (number, col)
        positions.keys.setdefault(("responses", *key), (number, 1))
        positions.keys.setdefault(("responses", key[0]), (number, 1))
    if not problems:
        levels = {lvl for lvl, _ in cells}
        if not levels:
            fail(header_row + 1, 0, "", "the table has no rows; add one per engagement level and "
                 "difficulty")
        for lvl in [lvl for lvl in ENGAGEMENT_LEVELS if lvl in levels]:
            lacking = [d for d in DIFFICULTIES if (lvl, d) not in cells]
            if lacking:
                last = max(r for (level, _), r in cells.items() if level == lvl)
                fail(last, columns["difficulty"], "difficulty",
                     f"{lvl} engagement has no row for {', '.join(lacking)}; give all three "
                     "difficulties of each level")
    if problems:
        problems.sort(key=lambda d: (d.line, d.col))
        raise ProfileError(problems)
    positions.keys[("responses",)] = (header_row, 1)
    return responses, positions, notes


def import_table(path: Path | str, name: str, cognition: str, *,
                 display: str | None = None) -> Imported:
    """The profile a response table gives, checked, and its commented YAML text (which the
    checker reads back to the same profile). Raises ``SettingsError`` for a bad ``name`` or
    ``cognition``, ``ProfileError`` for a bad table (at its rows and columns) or a profile that
    breaks the rules (at the cells that do)."""
    from pwdsim.profiles.check import check_data
    from pwdsim.profiles.template import profile_template
    from pwdsim.profiles.yamlio import parse_yaml

    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):
        raise SettingsError(f"--name: '{name[:40]}' is not a valid profile name; use letters, "
                            "digits, '-', '_' and '.', starting with a letter or digit")
    if cognition not in COGNITION_LEVELS:
        raise SettingsError(f"--cognition: '{cognition[:40]}' is not a cognition level"
                            f"{did_you_mean(cognition, list(COGNITION_LEVELS))}; use one of "
                            f"{', '.join(COGNITION_LEVELS)}")
    shown = display or str(path)
    responses, positions, notes = read_table(path, display=shown)
    data = {"name": name, "cognition": cognition, "responses": responses}
    report = check_data(data, positions, shown)
    if report.errors:
        raise ProfileError(report.errors)
    text = profile_template(name, report.profile)
    source = Path(path).name
    text = text.replace(f"started from '{name}'", f"imported from {source}")
    text = text.replace("source: Say where the numbers come from (a study, a clinician's estimate)",
                        f"source: Imported from {source} (pwdsim import); say where its "
                        "numbers come from")
    again = check_data(*parse_yaml(text, shown), shown)
    assert again.profile is not None and not again.errors, "the written profile must validate"
    return Imported(again.profile, text, notes)


def table_csv(profile: Any) -> str:
    """The profile's response table as CSV, as ``import`` reads it: a header row, then a row per
    level and difficulty; a range as ``0.6..0.8`` (its none left blank: the rest)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for lvl in profile.levels:
        for d in DIFFICULTIES:
            rates = profile.level(lvl).rates(d)
            none = "" if rates.is_range else repr(rates.no_response)
            writer.writerow([lvl, d, rates.relevant_range.text(), rates.irrelevant_range.text(),
                             none])
    return out.getvalue()
