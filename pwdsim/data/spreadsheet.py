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


#: Workbooks read natively (python-calamine, the ``spreadsheet`` extra): the first sheet.
WORKBOOKS = (".xlsx", ".xlsm", ".xls", ".ods")
_SEPARATOR_WORDS = {",": "','", ";": "';'", "\t": "tabs", None: "the workbook's cells"}


def _workbook_rows(path: Path, name: str) -> list[list[str]]:
    """The first sheet of an .xlsx/.xls/.ods workbook as rows of cell texts: a number as
    Python writes it (``0.7``, ``70`` for 70.0), text as typed. A cell formatted as a
    percentage holds its fraction (70% is 0.7), which is what it means."""
    try:
        from python_calamine import CalamineWorkbook
    except ImportError:
        from pwdsim.errors import DependencyError, install_command

        raise DependencyError(f"reading {Path(path).suffix} workbooks needs python-calamine, "
                              f"which is not installed; {install_command('spreadsheet')}, or "
                              "save the sheet as CSV") from None
    if not Path(path).is_file():
        return [list(row) for row in _read(Path(path), name).splitlines()]  # says why
    try:
        sheet = CalamineWorkbook.from_path(str(path)).get_sheet_by_index(0).to_python()
    except Exception as exc:  # noqa: BLE001 -- the reader's own errors are not one class
        raise ProfileError([Diagnostic(name, 0, 0, "error", "", f"cannot be read as a "
                                       f"{Path(path).suffix} workbook ({short(str(exc), 60)}); "
                                       "save it again from the spreadsheet, or as CSV")]) from None

    def text(value: Any) -> str:
        if isinstance(value, bool):
            return str(value).lower()
        if isinstance(value, float):
            return repr(int(value)) if value.is_integer() else repr(value)
        return "" if value is None else str(value)

    return [[text(v) for v in row] for row in sheet]


def _table_rows(path: Path, name: str) -> tuple[list[list[str]], str | None]:
    """The table's rows of cell texts and the separator between cells (``None`` for a
    workbook): the header row's tab, ``;`` or ``,``, in that order of preference."""
    if path.suffix.lower() in WORKBOOKS:
        return _workbook_rows(path, name), None
    text = _read(path, name)
    lines = split_lines(text)  # as csv splits them: \r alone too, never at \v or \f
    header = next((line for line in lines if line.strip()), "")
    separator = "\t" if "\t" in header else ";" if ";" in header else ","
    return _rows(lines, separator, name), separator


def _in_table_unit(message: str) -> str:
    """A checker's message about a percentage table, its probabilities as percentages:
    ``relevant rate 0.75 is higher than 0.6`` -> ``relevant rate 75% is higher than 60%``
    (numbers up to 3, a sum of probabilities; there are no others in those messages)."""
    def percent(match: re.Match) -> str:
        value = float(match.group())
        return f"{value * 100:.10g}%" if value <= 3 else match.group()

    return re.sub(r"(?<![\w.%])(?:[0-9]+(?:\.[0-9]+)?|\.[0-9]+)(?![\w%]|\.[0-9])", percent,
                  message)


def _table_words(message: str) -> str:
    """A checker's message in a table's words: its none is a cell, not a key."""
    return message.replace("(or leave it out and it is computed)",
                           "(or leave the none cell empty and it is computed)")


def read_table(path: Path | str, *, display: str | None = None) -> tuple[dict, Positions, list[str]]:
    """The responses a table gives, as a profile's ``responses`` mapping (numbers, or range
    text), the positions of its cells (for the checker's messages), and notes. Raises
    ``ProfileError`` with one diagnostic per bad cell."""
    responses, positions, notes, _ = _read_table(Path(path), display or str(path))
    return responses, positions, notes


def _read_table(path: Path, name: str) -> tuple[dict, Positions, list[str], bool]:
    """``read_table``'s answer and whether the table is in percentages."""
    rows, separator = _table_rows(path, name)
    if not any(any(c.strip() for c in row) for row in rows):
        raise ProfileError([Diagnostic(name, 1, 1, "error", "", "the table is empty; give a "
                                       "header row (engagement, difficulty, relevant, "
                                       "irrelevant) and a row per cell")])
    header_line = next(i for i, row in enumerate(rows) if any(c.strip() for c in row))
    # Excel writes empty columns after the table (",,"): they are no columns of it.
    width = max(k for k, c in enumerate(rows[header_line], 1) if c.strip())
    problems: list[Diagnostic] = []
    notes: list[str] = []

    def fail(row: int, col: int, where: str, message: str) -> None:
        cell = f" (cell {_cell(col, row)})" if col else ""
        problems.append(Diagnostic(name, row, col or 1, "error", where, message + cell))

    header_row = header_line + 1
    columns: dict[str, int] = {}
    for k, heading in enumerate(rows[header_line][:width], 1):
        key = heading.strip().lower()
        if not key:
            fail(header_row, k, "", "this column has no heading; the columns are "
                 f"{', '.join(REQUIRED)} and optionally none")
        elif key in columns:
            fail(header_row, k, key, f"the column '{key}' is given twice; keep one")
        elif key not in COLUMNS:
            fail(header_row, k, "", f"unknown column {short(heading.strip(), 30)}"
                 f"{did_you_mean(key, list(COLUMNS))}; the columns are "
                 f"{', '.join(REQUIRED)} and optionally none")
        else:
            columns[key] = k
    missing = [c for c in REQUIRED if c not in columns]
    if missing:
        hint = (f" (the cells are separated by {_SEPARATOR_WORDS[separator]} here, and the "
                "header row is one cell: separate its cells with tabs, ';' or ',')"
                if width == 1 and separator is not None else "")
        fail(header_row, 0, "", f"the header lacks the column{'s' if len(missing) > 1 else ''} "
             f"{', '.join(missing)}{hint}")
        raise ProfileError(problems)
    body = [(i + 1, r) for i, r in enumerate(rows) if i > header_line and any(c.strip() for c in r)]
    raw_numbers = []  # (row, col, column, text)
    seen: dict[tuple[str, str], int] = {}
    cells: dict[tuple[str, str], int] = {}
    for number, row in body:
        row = row[:max([width, *(k for k, c in enumerate(row, 1) if c.strip())])]
        if len(row) > width:
            fail(number, width + 1, "",
                 f"this row has {len(row)} cells but the header {width}"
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
    # The table's unit: percentages where a number has % or is above 1, fractions where one
    # lies strictly between 0 and 1; when both are written, the more common one, and each
    # number of the other kind is an error at its own cell (one stray 95% in a table of
    # fractions is one mistake, not every other cell's).
    kinds: dict[tuple[int, int], tuple[bool, bool]] = {}  # (reads as %, reads as a fraction)
    for number, col, _, text, _ in raw_numbers:
        ends = parsed.get((number, col))
        if ends is not None:
            kinds[(number, col)] = ("%" in text or any(e > 1 for e in ends),
                                    "%" not in text and any(0 < e < 1 for e in ends))
    as_percent = sum(p for p, _ in kinds.values())
    as_fraction = sum(f for _, f in kinds.values())
    percent = as_percent > 0 and as_percent >= as_fraction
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
        elif "%" in text:
            fraction = "..".join(f"{e / 100:g}" for e in ends)
            fail(number, col, column, f"{text} looks like a percentage, but the table's other "
                 f"numbers are fractions; write {fraction} here (or every number as a "
                 "percentage)")
            continue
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
    return responses, positions, notes, percent


def import_table(path: Path | str, name: str, cognition: str, *,
                 display: str | None = None, out: Path | str | None = None,
                 waivers: dict[str, str] | None = None) -> Imported:
    """The profile a response table gives, checked, and its commented YAML text (which the
    checker reads back to the same profile). ``out``: the file it will be written to, named in
    its comments (default ``NAME.yaml``); ``waivers``: rule -> the reason this person breaks
    it, written under ``waivers:``. ``cognition`` in any case (``Moderate``), as the table's
    words are. Raises ``SettingsError`` for a bad ``name``, ``cognition`` or waiver,
    ``ProfileError`` for a bad table (at its rows and columns) or a profile that breaks the
    rules (at the cells that do; in the table's unit, percentages or fractions)."""
    from pwdsim.profiles.check import check_data
    from pwdsim.profiles.model import check_name
    from pwdsim.profiles.template import profile_template
    from pwdsim.profiles.yamlio import parse_yaml

    check_name(name)
    cognition = cognition.strip().lower()
    if cognition not in COGNITION_LEVELS:
        raise SettingsError(f"--cognition: '{cognition[:40]}' is not a cognition level"
                            f"{did_you_mean(cognition, list(COGNITION_LEVELS))}; use one of "
                            f"{', '.join(COGNITION_LEVELS)}")
    from dataclasses import replace

    from pwdsim.profiles.check import RULES

    for rule, reason in (waivers or {}).items():
        if rule not in RULES:
            raise SettingsError(f"--waive: '{rule[:40]}' is not a rule"
                                f"{did_you_mean(rule, list(RULES))}; use one of {', '.join(RULES)}")
        if len(reason.strip()) < 10:
            raise SettingsError(f"--waive {rule}: give the reason this person breaks the rule, "
                                "in at least 10 characters (--waive 'RULE: REASON')")
    shown = display or str(path)
    responses, positions, notes, percent = _read_table(Path(path), shown)
    data: dict[str, Any] = {"name": name, "cognition": cognition, "responses": responses}
    if waivers:
        data["waivers"] = {rule: reason.strip() for rule, reason in waivers.items()}
    report = check_data(data, positions, shown)
    if report.errors:  # in the table's words and unit: "none should be 20%", not 0.2
        words = (lambda m: _in_table_unit(_table_words(m))) if percent else _table_words
        raise ProfileError([replace(d, message=words(d.message)) for d in report.errors])
    text = profile_template(name, report.profile)
    source = Path(path).name
    written = Path(out).name if out is not None else f"{name}.yaml"
    text = text.replace(f"#     pwdsim validate {name}.yaml", f"#     pwdsim validate {written}")
    text = text.replace(f"started from '{name}'", f"imported from {source}")
    text = text.replace("source: Say where the numbers come from (a study, a clinician's estimate)",
                        f"source: Imported from {source} (pwdsim import); say where its "
                        "numbers come from")
    again = check_data(*parse_yaml(text, shown), shown)
    assert again.profile is not None and not again.errors, "the written profile must validate"
    return Imported(again.profile, text, notes)


def pasted_block(text: str) -> tuple[list[list[str]], list[str]]:
    """A block copied from a spreadsheet (rows of tab-separated cells), each number as
    ``import`` reads it, as the text a form's cell takes (``0,55`` -> ``0.55``; a block in
    percentages, ``55%`` or ``55``, -> ``0.55``; a range ``60..80`` -> ``0.6..0.8``), and notes
    on how it was read. Rows without a number (a header) are dropped; a cell that is not a
    number is given as copied, for the checker to name."""
    rows = [[c.strip() for c in line.split("\t")]
            for line in text.replace("\r\n", "\n").replace("\r", "\n").split("\n")]
    read: dict[tuple[int, int], list[str]] = {}
    comma = False
    for i, row in enumerate(rows):
        for j, cell in enumerate(row):
            parts = []
            for part in (cell.split("..") if ".." in cell else [cell]):
                part = part.strip().rstrip("%").strip()
                if re.fullmatch(r"[+-]?[0-9]*,[0-9]+", part):
                    part, comma = part.replace(",", "."), True
                if parse_number(part) is None:
                    break
                parts.append(part)
            else:
                if 1 <= len(parts) <= 2:
                    read[(i, j)] = parts
    as_percent = sum("%" in rows[i][j] or any(float(p) > 1 for p in parts)
                     for (i, j), parts in read.items())
    as_fraction = sum("%" not in rows[i][j] and any(0 < float(p) < 1 for p in parts)
                      for (i, j), parts in read.items())
    percent = as_percent > 0 and as_percent >= as_fraction
    out, strays = [], []
    for i, row in enumerate(rows):
        if not any((i, j) in read for j in range(len(row))):
            continue
        cells = []
        for j, cell in enumerate(row):
            parts = read.get((i, j))
            odd = percent and parts is not None and "%" not in cell and any(
                0 < float(p) < 1 for p in parts)
            if parts is None or odd or (not percent and "%" in cell):
                cells.append(cell)  # the other unit, as import refuses it: left for the check
                if parts is not None:
                    strays.append(cell)
            elif percent:
                cells.append("..".join(f"{float(p) / 100:.12g}" for p in parts))
            else:
                cells.append("..".join(parts))
        out.append(cells)
    notes = (["read decimal commas (0,7) as decimal points (0.7)"] if comma else []) + (
        ["read the numbers as percentages and divided them by 100 (85 -> 0.85)"] if percent
        else []) + ([f"left {', '.join(strays)} as copied: the other numbers are "
                     f"{'percentages' if percent else 'fractions'}"] if strays else [])
    return out, notes


def parse_waivers(given: list[str]) -> dict[str, str]:
    """``--waive`` values, ``'difficulty-order: she answers harder questions better'``, as
    rule -> reason; ``SettingsError`` for one without a colon or given twice."""
    out: dict[str, str] = {}
    for item in given:
        rule, colon, reason = item.partition(":")
        rule = rule.strip()
        if not colon:
            raise SettingsError(f"--waive: '{short(item, 40)[1:-1]}' has no reason; write "
                                "--waive 'RULE: the reason this person breaks it'")
        if rule in out:
            raise SettingsError(f"--waive: the rule {rule} is waived twice; give it once")
        out[rule] = reason.strip()
    return out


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
