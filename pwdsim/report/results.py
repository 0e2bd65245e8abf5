"""Renderables for result files and replays (``pwdsim rerun``), and the progress bar's columns.

Pure functions over the library's results: nothing here prints, simulates or reads files.
"""

from __future__ import annotations

from typing import Any

from rich.console import Group
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text


class RateColumn(ProgressColumn):
    """Replica-epochs per second, over the task so far."""

    def render(self, task: Task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("-/s" if speed is None else f"{speed:,.0f}/s", style="progress.data.speed")


def progress_columns() -> tuple[Any, ...]:
    """The columns of a run's progress bar: what runs, the bar, replica-epochs done of all,
    their rate, the time spent and the time left."""
    return (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("replica-epochs"),
        RateColumn(),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
    )


def rerun_view(report: Any) -> Group:
    """The verdict of a replay and, when numbers differ, one line for each of the first."""
    where = f"{report.folder}/metrics.csv"
    if report.identical:
        return Group(_line(f"identical: all {report.compared:,} numbers of {where} match the "
                           "replay bit for bit"))
    lines = [_line(f"different: {report.n_different:,} of {report.compared:,} numbers of {where} "
                   "differ from the replay; the first:", style="bold red")]
    for d in report.differences:
        if len(d.key) == 5:
            profile, engagement, agent, replica, epoch = d.key
            row = f"{profile}, {engagement}, {agent}, replica {replica}, epoch {epoch}"
        else:
            row = ", ".join(d.key)
        lines.append(_line(f"  line {d.line}" + (f" ({row})" if row else "") +
                           f", {d.column}: recorded {d.recorded}, replayed {d.replayed}"))
    return Group(*lines)


def _line(text: str, style: str = "") -> Text:
    """One line of the verdict (printed with ``soft_wrap``, so that it is never broken)."""
    return Text(text, style=style)


def rerun_json(report: Any) -> dict[str, Any]:
    """``{"folder", "identical", "compared", "different", "differences": [{"line", "key",
    "column", "recorded", "replayed"}], "notes"}``."""
    return {
        "folder": report.folder,
        "identical": report.identical,
        "compared": report.compared,
        "different": report.n_different,
        "differences": [
            {"line": d.line, "key": list(d.key), "column": d.column, "recorded": d.recorded,
             "replayed": d.replayed}
            for d in report.differences
        ],
        "notes": list(report.notes),
    }
