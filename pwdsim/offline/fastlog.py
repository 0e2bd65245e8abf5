"""A fast path for reading a large, clean CSV log into arrays, checked by the log reader's own
rules.

``pwdsim.data.logs`` reads a row at a time in Python (about 30 microseconds a row on the
loaded test machine: 6 s for 200,000 rows). Here the file is split by ``csv`` in one pass and
every row's cells are checked by the reader's own ``_row`` once per distinct combination of
the cells that carry meaning (engagement, rate, difficulty, followed_up, response, policy,
propensity: a few hundred in a log of any size), so the rules stay in one place; turns are
checked as numbers, in order and with each session's rows together, on arrays. Anything else
(JSON Lines, ';' separators, a short row, a bad cell, turns out of order, a byte that is not
UTF-8) returns None, and the caller reads the file with the reader, which says where and why.
"""

from __future__ import annotations

import csv
import hashlib
from operator import itemgetter
from pathlib import Path

import numpy as np

from pwdsim.data.logs import COLUMNS, POLICY_COLUMNS, REQUIRED, LogReader

#: The cells whose combinations are checked by the reader's rules.
MEANING = ("engagement", "rate", "difficulty", "followed_up", "response") + POLICY_COLUMNS


def fast_columns(path, rates, display: str):
    """``(rows, sha256, notes)`` or None: ``rows`` a dict of arrays (N rows): ``person``,
    ``session`` (object), ``turn`` (int64), ``combo`` (int64, an index into ``combos``) and
    ``combos`` the checked ``LogRow`` of each distinct combination (turn 1)."""
    path = Path(path)
    if path.suffix.lower() != ".csv":
        return None
    try:
        data = path.read_bytes()
        text = data.decode("utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    text = text.removeprefix("\ufeff")
    lines = text.splitlines()
    if not lines or lines[0].count(";") > lines[0].count(","):
        return None
    header = [h.strip() for h in next(csv.reader([lines[0]]))]
    if any(name not in header for name in REQUIRED) or len(set(header)) != len(header):
        return None
    body = [f for f in csv.reader(lines[1:]) if f]  # a row of blank cells fails the checks
    width = len(header)
    if min(map(len, body), default=width) < width:
        return None
    reader = LogReader(path, tuple(float(r) for r in rates), display)
    cols = {name: i + 1 for i, name in enumerate(header)}
    notes = []
    extra = [n for n in header if n not in COLUMNS + POLICY_COLUMNS]
    if extra:
        notes.append("ignored the columns " + ", ".join(extra))
    index = {name: header.index(name) for name in header}
    present = [name for name in MEANING if name in index]
    pick = itemgetter(*(index[name] for name in present))
    keys = list(map(pick, body)) if len(present) > 1 else [(k,) for k in map(pick, body)]
    distinct: dict[tuple, int] = {}
    combo = np.fromiter((distinct.setdefault(k, len(distinct)) for k in keys), dtype=np.int64,
                        count=len(keys))
    checked = []
    for key in distinct:
        raw = {name: "" for name in header}
        raw.update(zip(present, key, strict=True))
        raw["turn"] = "1"
        try:
            checked.append(reader._row(raw, 2, cols))
        except Exception:  # the reader will say where, reading the file itself
            return None
    turn_text = list(map(str.strip, map(itemgetter(index["turn"]), body)))
    if not all(map(str.isdigit, turn_text)):
        return None
    turn = np.array(turn_text, dtype=np.int64)
    person = np.array(list(map(str.strip, map(itemgetter(index["person"]), body))), dtype=object)
    session = np.array(list(map(str.strip, map(itemgetter(index["session"]), body))),
                       dtype=object)
    if len(body) == 0:
        return None
    new = np.ones(len(body), dtype=bool)
    new[1:] = (person[1:] != person[:-1]) | (session[1:] != session[:-1])
    starts = np.flatnonzero(new)
    group = np.cumsum(new) - 1
    position = np.arange(len(body)) - starts[group] + 1
    if not np.array_equal(turn, position):
        return None
    if len(set(zip(person[starts], session[starts], strict=True))) != len(starts):
        return None  # a session split apart: the reader says where
    sha = hashlib.sha256(data).hexdigest()
    return ({"person": person, "session": session, "turn": turn, "combo": combo,
             "group": group, "starts": starts, "position": position - 1, "combos": checked},
            sha, notes)
