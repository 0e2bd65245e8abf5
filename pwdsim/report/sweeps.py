"""Renderables and JSON documents of ``pwdsim sweep``: the best cells, the counts, progress.

Pure functions over plain rows (``cells.csv``'s, as text) and a run's counts: nothing here
imports the sweep face, prints, simulates or reads files.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from rich import box
from rich.console import Group
from rich.table import Table
from rich.text import Text

#: Columns of ``cells.csv`` holding numbers (the rest is text: names, policies, messages).
NUMERIC = ("correct_rate", "regret_mean", "regret_low", "regret_high", "last_return",
           "median_epoch_optimal", "learned_share")

#: Cells shown in the table of the best.
BEST_SHOWN = 10

#: Failed cells whose messages the view shows.
FAILED_SHOWN = 5


def number(text: str) -> float:
    """A number of ``cells.csv``: ``inf`` for never, NaN for an empty field."""
    return math.nan if text in ("", None) else float(text)


def axis_columns(columns: Sequence[str]) -> list[str]:
    """The axis columns of a ``cells.csv`` (between ``key`` and ``status``)."""
    columns = list(columns)
    return columns[columns.index("key") + 1:columns.index("status")]


def varying(rows: Sequence[dict[str, str]], columns: Sequence[str]) -> list[str]:
    """The axis columns whose value is not the same in every row."""
    return [c for c in axis_columns(columns) if len({r[c] for r in rows}) > 1]


def best_rows(rows: Sequence[dict[str, str]], n: int = BEST_SHOWN) -> list[dict[str, str]]:
    """The ``n`` best finished cells: highest correct-policy rate, then lowest regret, then
    cell order."""
    ok = [r for r in rows if r["status"] == "ok"]
    return sorted(ok, key=lambda r: (-number(r["correct_rate"]), number(r["regret_mean"]),
                                     int(r["cell"])))[:n]


def _epoch(text: str) -> str:
    return "never" if number(text) == math.inf else f"{number(text):g}"


def summary_text(folder: Any, counts: dict[str, int], ran: int, kept: int) -> str:
    """``60 cells: 58 ok, 2 failed (...); 40 run now, 20 kept from before; in DIR``."""
    failed = counts["failed"]
    text = (f"{counts['cells']} cells: {counts['ok']} ok, {failed} failed"
            + (" (each failed cell's message is in the error column of cells.csv)" if failed else "")
            + f"; {ran} run now")
    if kept:
        text += f", {kept} kept from before"
    return text + f"; results in {folder}"


def sweep_view(rows: Sequence[dict[str, str]], columns: Sequence[str], counts: dict[str, int],
               *, folder: Any, ran: int, kept: int) -> Group:
    """The best cells (those whose axes vary shown), the failed ones, and the counts."""
    shown = varying(rows, columns) or axis_columns(columns)[:1]
    best = best_rows(rows)
    table = Table(title=f"Best {len(best)} of {counts['cells']} cells, by correct-policy rate "
                  "then regret", title_justify="left", box=box.SIMPLE_HEAD, pad_edge=False,
                  collapse_padding=True)
    for c in shown:
        table.add_column(c, no_wrap=True)
    for name, width in (("correct", 7), ("regret", 6), ("from", 5)):
        table.add_column(name, justify="right", no_wrap=True, min_width=width)
    table.add_column("learned", no_wrap=True, min_width=13)
    for r in best:
        table.add_row(*(r[c] for c in shown), f"{number(r['correct_rate']):.1%}",
                      f"{number(r['regret_mean']):.0f}", _epoch(r["median_epoch_optimal"]),
                      f"{r['learned']} {number(r['learned_share']):.0%}")
    parts: list[Any] = [table] if best else []
    failures = [r for r in rows if r["status"] == "failed"]
    for r in failures[:FAILED_SHOWN]:
        where = ", ".join(f"{c} {r[c]}" for c in shown)
        parts.append(Text(f"failed: cell {r['cell']} ({where}): {r['error']}"))
    if len(failures) > FAILED_SHOWN:
        parts.append(Text(f"... and {len(failures) - FAILED_SHOWN} more failed cells"))
    parts.append(Text(summary_text(folder, counts, ran, kept)))
    parts.append(Text("correct: share of replicas whose recommended action at the end is exactly "
                      "optimal; regret: mean cumulative pseudo-regret (its 95% interval and the "
                      "last epoch's return are in cells.csv); from: median first epoch from which "
                      "the recommended action stays optimal; learned: the most common final "
                      "policy and its share."))
    return Group(*parts)


def typed(row: dict[str, str], columns: Sequence[str]) -> dict[str, Any]:
    """A row for JSON: numbers as numbers (never and undefined as null), the rest as text."""
    axes = set(axis_columns(columns))
    out: dict[str, Any] = {}
    for c in columns:
        value = row[c]
        if c in NUMERIC:
            x = number(value)
            out[c] = x if math.isfinite(x) else None
        elif c == "cell" or (c in axes and c not in ("profile", "base", "engagement", "learner")):
            out[c] = _maybe_number(value)
        else:
            out[c] = value
    return out


def _maybe_number(value: str) -> Any:
    for kind in (int, float):
        try:
            return kind(value)
        except ValueError:
            pass
    return value


def sweep_json(rows: Sequence[dict[str, str]], columns: Sequence[str], counts: dict[str, int],
               *, folder: Any, ran: int, kept: int) -> dict[str, Any]:
    """``{"folder", "counts": {"cells", "done", "ok", "failed"}, "ran", "kept", "columns",
    "best": [cell numbers], "cells": [{column: value}]}``, every cell in cell order."""
    return {
        "folder": str(folder),
        "counts": dict(counts),
        "ran": ran,
        "kept": kept,
        "columns": list(columns),
        "best": [int(r["cell"]) for r in best_rows(rows)],
        "cells": [typed(r, columns) for r in rows],
    }


def progress_text(done: int, total: int, failed: int, seconds: float, ran: int | None = None) -> str:
    """``sweep: 12/60 cells (1 failed), 3.2 cells/s, 15 s left``: for a log (not a
    terminal), where a bar cannot redraw. ``ran``: cells finished by this run (the rate's)."""
    ran = done if ran is None else ran
    fail = f" ({failed} failed)" if failed else ""
    if done >= total:
        return f"sweep: {done}/{total} cells{fail}, {ran} in {_duration(seconds)}"
    rate = ran / seconds if seconds > 0 else 0.0
    left = (total - done) / rate if rate > 0 else math.inf
    remaining = "?" if math.isinf(left) else _duration(left)
    return f"sweep: {done}/{total} cells{fail}, {rate:.2g} cells/s, {remaining} left"


def _duration(seconds: float) -> str:
    if seconds < 10:
        return f"{seconds:.1f} s"
    seconds = int(round(seconds))
    if seconds < 120:
        return f"{seconds} s"
    if seconds < 7200:
        return f"{seconds // 60} min"
    return f"{seconds // 3600} h {seconds % 3600 // 60} min"
