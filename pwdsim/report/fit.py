"""Renderables and JSON for ``pwdsim fit`` and ``pwdsim simulate``.

Pure functions over ``pwdsim.data.fitted.FittedLog``: the counts per cell with the fitted
numbers and their intervals, thin cells, the rules the raw proportions broke and how far the
constraint moved each number, and the fitted profile's optimum per level.
"""

from __future__ import annotations

import math
from typing import Any

from rich import box
from rich.console import Group
from rich.table import Table
from rich.text import Text

from pwdsim.report.notation import label
from pwdsim.vocab import DIFFICULTIES, OUTCOMES


def _count(x: float) -> int | float:
    return int(x) if float(x).is_integer() else round(float(x), 6)


def _finite(x: float) -> float | None:
    return None if math.isnan(x) else float(x)


def _short(x: float) -> str:
    """``.61`` for 0.61 (``1.00`` stays), so that a cell and its interval fit one line."""
    return f"{x:.2f}".removeprefix("0")


def broken_lines(fit: Any) -> list[str]:
    """One sentence per rule the raw proportions break: where, by how much."""
    out = []
    for c, by in fit.broken:
        big_level, big_d = fit.cell(c.big)
        small_level, small_d = fit.cell(c.small)
        what = OUTCOMES[c.k]
        if c.rule == "engagement-order":
            where = (f"{small_d} questions: the no-response rate at {small_level} engagement "
                     f"is {by:.3f} below {big_level}'s")
        elif what == "relevant":
            where = (f"{big_level} engagement: the relevant rate of {small_d} questions is "
                     f"{by:.3f} above {big_d}'s")
        else:
            where = (f"{big_level} engagement: the no-response rate of {small_d} questions is "
                     f"{by:.3f} above {big_d}'s")
        out.append(f"{where} [{c.rule}]")
    return out


def fit_view(result: Any) -> Group:
    """The report of a fit: a table per level, then what broke, what moved, the optimum."""
    fit = result.fit
    parts: list[Any] = [Text(
        f"{result.log}: {result.counts.rows:,} rows, {result.counts.sessions:,} sessions; "
        f"prior {fit.prior:g} per response; "
        + ("the estimates needed no constraint" if fit.solver == "none needed"
           else f"the constraint solved by {fit.solver}"))]
    for note in result.notes:
        parts.append(Text(f"note: {note}"))
    thin = set(fit.thin())
    for e, level in enumerate(fit.levels):
        table = Table(title=f"{result.profile.name}, {level} engagement: fitted (95% interval, "
                      "before the constraint)", title_justify="left", box=box.SIMPLE_HEAD,
                      show_edge=False, pad_edge=False)
        table.add_column("difficulty")
        table.add_column("n", justify="right")
        for outcome in OUTCOMES:
            table.add_column(outcome, justify="right")
        table.add_column("")
        for j, difficulty in enumerate(DIFFICULTIES):
            cells = [f"{fit.fitted[e, j, k]:.3f} ({_short(fit.interval[e, j, k, 0])}-"
                     f"{_short(fit.interval[e, j, k, 1])})" for k in range(3)]
            flags = []
            if (level, difficulty) in thin:
                flags.append("thin")
            if any(m[0] == level and m[1] == difficulty for m in fit.moved()):
                flags.append("moved")
            table.add_row(difficulty, str(_count(fit.answered[e, j])), *cells, ", ".join(flags))
        parts.append(table)
    if thin:
        parts.append(Text(
            "thin cells (fewer than 10 observations; their numbers come mostly from the prior "
            "and the rules): " + "; ".join(f"{lvl} {d}" for lvl, d in sorted(
                thin, key=lambda c: (fit.levels.index(c[0]), DIFFICULTIES.index(c[1]))))))
    for f in fit.sensors:
        if f.estimated:
            parts.append(_sensor_table(f, fit.levels))
    broken = broken_lines(fit)
    raw = "the expected counts' proportions" if "hidden" in fit.notes else "the raw proportions"
    if broken:
        parts.append(Text(f"{raw} break the paper's rules:\n"
                          + "\n".join(f"  {line}" for line in broken)))
    else:
        parts.append(Text(f"{raw} keep the paper's rules"))
    moved = fit.moved()
    if moved:
        parts.append(Text("the constraint moved (from the unconstrained estimate):\n" + "\n".join(
            f"  {lvl} {d} {o}: {a:.3f} -> {b:.3f} ({b - a:+.3f})" for lvl, d, o, a, b in moved)))
    parts.append(Text("the fitted profile's optimal follow-up: " + "; ".join(
        f"{s.engagement} engagement {', '.join(label(s.actions[a]) for a in s.optimal)}"
        for s in result.solutions)))
    return Group(*parts)


def _sensor_table(f: Any, levels: tuple[str, ...]) -> Table:
    """An estimated sensor's rows: per true level, its readings (n) and each reading's
    probability with its 95% interval."""
    table = Table(title=f"sensor {f.name}: estimated rows, what it reads at each level (95% "
                  "interval)", title_justify="left", box=box.SIMPLE_HEAD, show_edge=False,
                  pad_edge=False)
    table.add_column("level")
    table.add_column("n", justify="right")
    for level in levels:
        table.add_column(f"reads {level}", justify="right")
    for e, level in enumerate(levels):
        table.add_row(level, str(_count(round(float(f.counts[e].sum()), 1))),
                      *(f"{f.rows[e, k]:.3f} ({_short(f.interval[e, k, 0])}-"
                        f"{_short(f.interval[e, k, 1])})" for k in range(len(levels))))
    return table


def _sensor_json(f: Any, levels: tuple[str, ...]) -> dict[str, Any]:
    out: dict[str, Any] = {
        "estimated": f.estimated, "when": f.when,
        "rows": {lvl: {r: float(f.rows[e, k]) for k, r in enumerate(levels)}
                 for e, lvl in enumerate(levels)}}
    if f.estimated:
        out["counts"] = {lvl: {r: _count(f.counts[e, k]) for k, r in enumerate(levels)}
                         for e, lvl in enumerate(levels)}
        out["interval"] = {lvl: {r: [float(x) for x in f.interval[e, k]]
                                 for k, r in enumerate(levels)} for e, lvl in enumerate(levels)}
    else:
        out["from"] = f.source
    return out


def fit_json(result: Any, out: str | None = None) -> dict[str, Any]:
    """The fit as a JSON document (no markup): every cell's counts, raw, unconstrained and
    fitted numbers with intervals; the broken rules; the moves; the optimum per level; the
    sensors' rows (with counts and intervals for the estimated ones)."""
    fit = result.fit
    thin = set(fit.thin())
    cells = []
    for e, level in enumerate(fit.levels):
        for j, difficulty in enumerate(DIFFICULTIES):
            cells.append({
                "engagement": level, "difficulty": difficulty,
                "n": _count(fit.answered[e, j]), "thin": (level, difficulty) in thin,
                "counts": {o: _count(fit.counts[e, j, k]) for k, o in enumerate(OUTCOMES)},
                "raw": {o: _finite(fit.raw[e, j, k]) for k, o in enumerate(OUTCOMES)},
                "unconstrained": {o: float(fit.smoothed[e, j, k]) for k, o in enumerate(OUTCOMES)},
                "fitted": {o: float(fit.fitted[e, j, k]) for k, o in enumerate(OUTCOMES)},
                "interval": {o: [float(x) for x in fit.interval[e, j, k]]
                             for k, o in enumerate(OUTCOMES)},
            })
    return {
        "log": result.log, "sha256": result.sha256, "out": out,
        "rows": result.counts.rows, "sessions": result.counts.sessions,
        "prior": fit.prior, "solver": fit.solver, "credible": 0.95,
        "interval": "equal-tailed, of the Dirichlet posterior before the order constraint",
        "notes": list(result.notes), "cells": cells,
        "broken": [{"rule": c.rule, "by": by, "message": text}
                   for (c, by), text in zip(fit.broken, broken_lines(fit), strict=True)],
        "moved": [{"engagement": lvl, "difficulty": d, "response": o, "from": a, "to": b}
                  for lvl, d, o, a, b in fit.moved()],
        "optimal": {s.engagement: [label(s.actions[a]) for a in s.optimal]
                    for s in result.solutions},
        "hidden_engagement": "hidden" in fit.notes,
        "dynamics": None if fit.dynamics is None else {
            k: v for k, v in fit.dynamics.items() if k != "transitions"},
        "sensors": {f.name: _sensor_json(f, fit.levels) for f in fit.sensors},
    }


def simulate_text(path: Any, rows: int, sessions: int, profile: str, policy: str) -> str:
    """The line ``pwdsim simulate`` prints on stderr when it has written a log."""
    return f"wrote {path}: {rows:,} rows, {sessions:,} sessions of {profile} under {policy}"
