"""Renderables and JSON documents for the profile commands. Pure functions: nothing prints.

The simulation's reports are in ``pwdsim.report.runs``; the CLI prints what these return.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rich.table import Table
from rich.text import Text

from pwdsim.vocab import DIFFICULTIES, OUTCOMES

_STATUS_STYLE = {"ok": "green", "warning": "yellow", "error": "bold red"}


def validation_summary(reports: Sequence[Any], strict: bool = False) -> Table:
    """One row per file: its status and how many errors, warnings and waivers it has."""
    table = Table(title="pwdsim validate", title_justify="left")
    table.add_column("file")
    table.add_column("profile")
    table.add_column("status")
    table.add_column("errors", justify="right")
    table.add_column("warnings", justify="right")
    table.add_column("waived", justify="right")
    for report in reports:
        status = report.status(strict)
        waived = sum(d.severity == "waived" for d in report.diagnostics)
        table.add_row(
            Text(report.file),
            report.profile.name if report.profile is not None else "-",
            Text(status, style=_STATUS_STYLE[status]),
            str(len(report.errors)),
            str(len(report.warnings)),
            str(waived),
        )
    return table


def validation_json(reports: Sequence[Any], strict: bool = False) -> dict[str, Any]:
    """``{"ok", "strict", "files": [{"file", "profile", "status", "diagnostics": [...]}]}``."""
    files = [
        {
            "file": r.file,
            "profile": r.profile.name if r.profile is not None else None,
            "status": r.status(strict),
            "diagnostics": [d.as_dict() for d in r.diagnostics],
        }
        for r in reports
    ]
    return {"ok": all(f["status"] != "error" for f in files), "strict": strict, "files": files}


def profile_tables(profile: Any) -> list[Table]:
    """The profile as the paper prints it: one table per engagement level, rows by difficulty,
    columns relevant / irrelevant / none."""
    tables = []
    for level in profile.levels:
        table = Table(title=f"{profile.name} ({profile.cognition}), {level} engagement",
                      title_justify="left")
        table.add_column("difficulty")
        for outcome in OUTCOMES:
            table.add_column(outcome, justify="right")
        for difficulty, row in zip(DIFFICULTIES, profile.table(level)):
            rates = profile.level(level).rates(difficulty)
            if rates.is_range:  # as written; none's range is what the other two leave
                r, i = rates.relevant_range, rates.irrelevant_range
                rest = f"{max(0.0, 1 - r.high - i.high):.10g}..{1 - r.low - i.low:.10g}"
                table.add_row(difficulty, f"{r.low:g}..{r.high:g}", f"{i.low:g}..{i.high:g}",
                              rest)
            else:
                table.add_row(difficulty, *(f"{p:g}" for p in row))
        if any(profile.level(level).rates(d).is_range for d in DIFFICULTIES):
            table.caption = ("ranges: pwdsim recommend draws inside them; other commands run "
                             "their midpoints")
            table.caption_justify = "left"
        tables.append(table)
    if profile.dynamics is not None:
        tables += dynamics_tables(profile)
    if profile.caregiver is not None or profile.safety is not None:
        from pwdsim.report.caregiver import caregiver_tables

        tables += caregiver_tables(profile)
    if profile.sensors:
        tables += sensor_tables(profile)
    return tables


def sensor_tables(profile: Any) -> list[Table]:
    """Each sensor as a person reads it: a row per true engagement level, a column per
    reading, with its cost and when it is read in the caption."""
    levels = profile.levels
    tables = []
    for name, sensor in profile.sensors.items():
        cost = f"costs {sensor.cost:g} a reading" if sensor.cost else "free"
        when = "read at every turn" if sensor.when == "every-turn" else "read when the robot asks"
        caption = f"{when}, {cost}" + (f"; {sensor.source}" if sensor.source else "")
        table = Table(title=f"sensor {name}: what it reads at each engagement level",
                      title_justify="left", caption=caption, caption_justify="left")
        table.add_column("person is at")
        for reading in levels:
            table.add_column(f"reads {reading}", justify="right")
        for level, row in zip(levels, sensor.rows(levels), strict=True):
            table.add_row(level, *(f"{p:g}" for p in row))
        tables.append(table)
    return tables


def dynamics_tables(profile: Any) -> list[Table]:
    """The dynamics as a person reads them: per engagement level, a row per outcome of a turn
    (by difficulty where the row depends on it) and a column per next level."""
    dynamics = profile.dynamics
    levels = profile.levels
    start = ", ".join(f"{lvl} {p:g}" for lvl, p in dynamics.start.given().items())
    tables = []
    for level in levels:
        rows = getattr(dynamics.engagement, level)
        table = Table(title=f"after a turn at {level}: next engagement",
                      title_justify="left",
                      caption=f"{dynamics.turns} turns a session; a session starts at {start}",
                      caption_justify="left")
        table.add_column("what happened")
        for nxt in levels:
            table.add_column(nxt, justify="right")
        for key, words in (("no_follow_up", "no follow-up"), ("relevant", "relevant"),
                           ("irrelevant", "irrelevant"), ("none", "no response")):
            row = getattr(rows, key)
            if row.easy is None:
                table.add_row(words, *_written(row, levels))
            else:
                for difficulty in DIFFICULTIES:
                    table.add_row(f"{words}, {difficulty}",
                                  *_written(row.after(difficulty), levels))
        tables.append(table)
    return tables


def _written(dist: Any, levels: tuple[str, ...]) -> list[str]:
    """A dynamics row's cells as written: ``0.9``, a range ``0.8..0.95``, 0 for a level left
    out."""
    ranges = dist.ranges()
    return [ranges[lvl].text() if lvl in ranges and ranges[lvl].width > 0
            else f"{p:g}" for lvl, p in zip(levels, dist.vector(levels), strict=True)]


def profile_json(profile: Any) -> dict[str, Any]:
    """``{"name", "cognition", "responses": {level: {difficulty: {outcome: p}}}}``, ``none``
    filled in (for a range, the midpoint other commands run, with ``"ranges"``: {level:
    {difficulty: {"relevant": [low, high], "irrelevant": [low, high]}}} beside it); with ``"dynamics"`` as written (levels left out of a row are 0) when the
    profile has sessions (and ``"caregiver"``, ``"safety"`` as written when it has them)."""
    document = {
        "name": profile.name,
        "cognition": profile.cognition,
        "responses": {
            level: {
                difficulty: dict(zip(OUTCOMES, row))
                for difficulty, row in zip(DIFFICULTIES, profile.table(level))
            }
            for level in profile.levels
        },
    }
    ranged = {level: {d: {"relevant": [rates.relevant_range.low, rates.relevant_range.high],
                          "irrelevant": [rates.irrelevant_range.low, rates.irrelevant_range.high]}
                      for d in DIFFICULTIES
                      if (rates := profile.level(level).rates(d)).is_range}
              for level in profile.levels}
    if any(ranged.values()):  # "responses" then holds the midpoints other commands run
        document["ranges"] = {level: cells for level, cells in ranged.items() if cells}
    if profile.dynamics is not None:
        document["dynamics"] = profile.dynamics.model_dump(mode="json", exclude_none=True)
    if profile.sensors:
        document["sensors"] = {name: sensor.model_dump(mode="json", exclude_none=True)
                               for name, sensor in profile.sensors.items()}
    for key in ("caregiver", "safety"):
        if getattr(profile, key) is not None:
            document[key] = getattr(profile, key).model_dump(mode="json", exclude_none=True)
    return document
