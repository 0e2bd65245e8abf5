"""``pwdsim rerun``: replay a recorded run from its ``run.json`` alone, and compare every
number of its ``metrics.csv`` with the replay's, text for text."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from pwdsim.errors import ResultsError
from pwdsim.results.record import Replayable, RunRecord, read_record, versions
from pwdsim.results.tables import METRICS_FILE, METRICS_KEYS, metrics_csv
from pwdsim.sim.run import Run, run_experiment, text_hash

#: Differences ``rerun`` keeps to show; it counts them all.
DIFFERENCES_KEPT = 10


def replay(replayable: Replayable, *, workers: int | None = None,
           progress: Callable[[int, int], None] | None = None) -> Run:
    """Run the recorded experiment again, from the record's settings and profile texts only."""
    record = replayable.record
    return run_experiment(
        replayable.sources, replayable.settings, agents=record.agents,
        engagement=None if record.engagement == "all" else record.engagement,
        command=record.command, argv=record.argv, workers=workers, keep_curves=True,
        progress=progress, chunk_size=record.chunk_size,
    )


@dataclass(frozen=True)
class Difference:
    """One number of ``metrics.csv`` that differs: its line (1-based, the header is line 1),
    the row's key (profile, engagement, agent, replica, epoch), the column, and both texts."""

    line: int
    key: tuple[str, ...]
    column: str
    recorded: str
    replayed: str


@dataclass(frozen=True)
class RerunReport:
    """What ``rerun`` found: ``compared`` numbers, ``n_different`` of them differing (the
    first ``DIFFERENCES_KEPT`` in ``differences``), and ``notes`` on the profiles and
    versions (a profile file that changed or moved since the run)."""

    folder: str
    compared: int
    n_different: int
    differences: list[Difference] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def identical(self) -> bool:
        return self.n_different == 0


def profile_notes(replayable: Replayable) -> list[str]:
    """One line per recorded profile whose file is no longer at its path or now differs."""
    notes = []
    for source in replayable.sources:
        if source.path is None:
            continue
        path = Path(source.path)
        try:
            now = path.read_bytes().decode("utf-8-sig")
        except FileNotFoundError:
            notes.append(f"profile '{source.name}': {path} is no longer there (moved or deleted); "
                         "replaying the content recorded in run.json")
            continue
        except (OSError, ValueError):  # ValueError: undecodable, or a NUL byte in the path
            notes.append(f"profile '{source.name}': {path} cannot be read now; replaying the "
                         "content recorded in run.json")
            continue
        if text_hash(now) != source.sha256:
            notes.append(f"profile '{source.name}': {path} has changed since the run; replaying "
                         "the content recorded in run.json")
    return notes


def version_notes(record: RunRecord) -> list[str]:
    """One line per version that differs from the recorded one."""
    now = versions()
    return [f"{name} was {then} when the run was recorded, now {now.get(name, 'unknown')}"
            for name, then in record.versions.items()
            if name in ("pwdsim", "python", "numpy", "numba") and now.get(name) != then]


def compare_metrics(recorded: str, replayed: str) -> tuple[int, int, list[Difference]]:
    """Compare two ``metrics.csv`` texts: (numbers compared, numbers that differ, the first
    ``DIFFERENCES_KEPT`` differences).

    The numbers compared are the metric cells of every row either text has. A row whose keys
    (profile, engagement, agent, replica, epoch) differ, or that one text lacks, counts all its
    numbers as different, once; otherwise each metric cell is compared as text (the numbers
    are written repr-exact, so equal text is equal bits). A different header makes the columns
    incomparable: every number counts as different, except that a replay by a newer pwdsim
    that writes more columns (``low_turns``, say) is compared on the recorded columns alone
    (``_on_columns``): every number the record holds must come back the same."""
    old, new = recorded.splitlines(), replayed.splitlines()
    if old and new and old[0] != new[0]:
        new = _on_columns(new, old[0].split(","))
    header = new[0].split(",") if new else []
    n_keys = len(METRICS_KEYS)
    n_numbers = max(len(header) - n_keys, 0)
    n_rows = max(len(old), len(new)) - 1
    compared = max(n_rows, 0) * n_numbers
    if not old or old[0] != (new[0] if new else ""):
        return compared, max(compared, 1), [
            Difference(1, (), "header", old[0] if old else "(empty)", new[0] if new else "")
        ]
    kept: list[Difference] = []
    different = 0
    for i in range(1, n_rows + 1):
        a = old[i].split(",") if i < len(old) else None
        b = new[i].split(",") if i < len(new) else None
        if a == b:
            continue
        if a is None or b is None or a[:n_keys] != b[:n_keys] or len(a) != len(b):
            different += n_numbers
            if len(kept) < DIFFERENCES_KEPT:
                shown = lambda cells: "(missing)" if cells is None else ",".join(cells)  # noqa: E731
                kept.append(Difference(i + 1, tuple((b or a)[:n_keys]), "row", shown(a), shown(b)))
            continue
        for column, x, y in zip(header[n_keys:], a[n_keys:], b[n_keys:]):
            if x != y:
                different += 1
                if len(kept) < DIFFERENCES_KEPT:
                    kept.append(Difference(i + 1, tuple(b[:n_keys]), column, x, y))
    return compared, different, kept


def _on_columns(lines: list[str], columns: list[str]) -> list[str]:
    """``lines`` of a CSV text (header first; metrics cells hold no commas) with only
    ``columns``, in their order, when the header has every one of them; else unchanged."""
    header = lines[0].split(",")
    if not set(columns) <= set(header):
        return lines
    where = [header.index(c) for c in columns]
    return [",".join(cells[i] if i < len(cells) else "" for i in where)
            for cells in (line.split(",") for line in lines)]


def rerun(folder: Path, *, workers: int | None = None,
          progress: Callable[[int, int], None] | None = None,
          on_note: Callable[[str], None] | None = None) -> RerunReport:
    """Replay the run recorded in ``folder`` and compare every number of its
    ``metrics.csv`` with the replay's. ``on_note(line)`` hears each note (a profile file that
    changed or moved, a version that differs) before the replay starts. Raises
    ``ResultsError`` for a damaged record or a missing ``metrics.csv``."""
    replayable = read_record(folder)
    metrics_path = Path(folder) / METRICS_FILE
    try:
        recorded = metrics_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ResultsError(f"{metrics_path}: no such file; nothing to compare the replay with") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ResultsError(f"{metrics_path}: cannot be read: {getattr(exc, 'strerror', None) or exc}") from None
    notes = profile_notes(replayable) + version_notes(replayable.record)
    for note in notes if on_note is not None else ():
        on_note(note)
    replayed = metrics_csv(replay(replayable, workers=workers, progress=progress))
    compared, n_different, differences = compare_metrics(recorded, replayed)
    return RerunReport(str(folder), compared, n_different, differences, notes)
