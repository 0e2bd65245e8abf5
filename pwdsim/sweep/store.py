"""A sweep's results folder: the sweep file, its record, and one row per cell in ``cells.csv``.

``DIR/sweep.yaml`` is the sweep file as read; ``DIR/run.json`` the record (versions, the
command line, the settings every cell starts from, each profile's text and hash, the seeding
rules, the times, the counts, and the hash of every file written with it); ``DIR/cells.csv``
one row per finished cell, in cell order (not the order cells finished in, so that a sweep's
file does not depend on the executor, the number of workers or an interruption), and
``DIR/cells.parquet`` the same table when pyarrow is installed.

``cells.csv`` is rewritten whole as cells finish, through ``pwdsim.results.atomic`` (a new
file renamed over the old), at most once every ``FLUSH_SECONDS`` and at the end: a crash
leaves the file of the last flush, whole rows only, and loses at most that much work.
``--resume`` reads it back (``read_rows``) and keeps the rows that finished; a failed cell is
run again. Numbers are written as Python's shortest round-trip text, so a row read back and
written again is the same text.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from pwdsim.errors import ResultsError
from pwdsim.sweep.execute import METRIC_COLUMNS

SWEEP_FILE = "sweep.yaml"
RECORD_FILE = "run.json"
CELLS_FILE = "cells.csv"
PARQUET_FILE = "cells.parquet"

RECORD_FORMAT = "pwdsim-sweep"
RECORD_VERSION = 1

#: Seconds between rewrites of ``cells.csv`` while cells finish.
FLUSH_SECONDS = 1.0

#: Tries, 0.1 s apart, to hold a folder that another process holds, before refusing it.
HOLD_TRIES = 20


def columns_of(sweep) -> list[str]:
    """The columns of ``cells.csv``: the cell's number and key, its axes, its status, the
    numbers of ``pwdsim compare``, and the error of a failed cell."""
    return ["cell", "key", *sweep.columns, "status", *METRIC_COLUMNS, "error"]


def text(value: Any) -> str:
    """A value as ``cells.csv`` writes it: floats in their shortest round-trip form, ``inf``
    for never, an empty field for an undefined number (NaN) or a missing one."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return ""
        return "inf" if value == math.inf else repr(value)
    if isinstance(value, (tuple, list, dict)):
        return json.dumps(value, sort_keys=True)
    return str(value)


def row_of(cell, result: dict[str, Any], columns: list[str]) -> dict[str, str]:
    """The ``cells.csv`` row of a finished cell, as text."""
    values = {"cell": cell.index, "key": cell.key, **cell.axes, **result}
    return {c: text(values.get(c)) for c in columns}


class Store:
    """The results folder of one sweep: ``open`` it (new, or to resume), ``add`` rows as cells
    finish, ``close`` it at the end (or when interrupted)."""

    def __init__(self, folder: Path, sweep, *, argv: list[str], executor: str) -> None:
        self.folder = Path(folder)
        self.sweep = sweep
        self.columns = columns_of(sweep)
        self.argv = list(argv)
        self.executor = executor
        self.rows: dict[int, dict[str, str]] = {}
        self.started = datetime.now(timezone.utc)
        self._last_flush = 0.0
        self._handle: int | None = None  # the folder's hold (``hold``), open to close

    # ---- opening ------------------------------------------------------------------------

    def open(self, *, resume: bool) -> int:
        """Create the folder (sweep file and record first), or with ``resume`` check that it
        holds this sweep and read its finished rows. Returns how many cells are done. From
        here to ``close`` this process holds the folder (``hold`` on its sweep file): a second
        sweep into it is refused, not left to overwrite this one's rows (and, resuming, to
        delete this one's temporary files as a killed run's)."""
        try:
            return self._open(resume)
        except BaseException:
            self._release()
            raise

    def _open(self, resume: bool) -> int:
        from pwdsim.results.atomic import check_folder, recover, write_folder

        folder = self.folder
        if (folder / SWEEP_FILE).is_file():
            self._hold()  # first: what a live sweep leaves in the folder is not leftovers
        if folder.is_dir():
            recover(folder, RECORD_FILE, temporaries=True)  # a killed run's leftovers
        held = folder.is_dir() and any(folder.iterdir())
        if held and not resume:
            raise ResultsError(f"{folder} already holds files; to finish the sweep in it, add "
                               "--resume; else choose another --out")
        if folder.exists() and not folder.is_dir():
            check_folder(folder)  # its message: a file, not a folder
        if not held:
            files = {SWEEP_FILE: self.sweep.spec.text, RECORD_FILE: self._record("running")}
            if folder.is_dir():
                write_folder(folder, files, overwrite=True, last=RECORD_FILE)
            else:
                write_folder(folder, files, last=RECORD_FILE)
            self._hold()
            return 0
        self._check_same_sweep()
        self.rows = {i: row for i, row in read_rows(folder / CELLS_FILE, self.sweep).items()
                     if row["status"] == "ok"}
        from pwdsim.results.atomic import write_atomic

        write_atomic(folder / RECORD_FILE, self._record("running"), overwrite=True)
        return len(self.rows)

    def _hold(self) -> None:
        """Hold the folder for this process, or ``ResultsError`` when a live sweep holds it
        (waiting a moment first: ``settle`` holds it for the few milliseconds it reads)."""
        from pwdsim.locks import hold

        if self._handle is not None:
            return
        for _ in range(HOLD_TRIES):
            try:
                self._handle = hold(self.folder / SWEEP_FILE)
                return
            except BlockingIOError:
                time.sleep(0.1)
            except OSError as exc:
                raise ResultsError(f"{self.folder}: cannot open {SWEEP_FILE}: "
                                   f"{exc.strerror or exc}") from None
        raise ResultsError(f"{self.folder} is in use by another pwdsim sweep, running now; "
                           "wait for it to finish (then --resume, if cells remain), or choose "
                           "another --out")

    def _release(self) -> None:
        from pwdsim.locks import release

        release(self._handle)
        self._handle = None

    def _check_same_sweep(self) -> None:
        kept = self.folder / SWEEP_FILE
        try:
            old = kept.read_bytes().decode("utf-8")
        except FileNotFoundError:
            raise ResultsError(f"{self.folder} holds no {SWEEP_FILE}: it is not a sweep's "
                               "results folder; choose another --out") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ResultsError(f"{kept}: cannot be read: {exc}") from None
        if old != self.sweep.spec.text:
            raise ResultsError(f"{self.folder} holds the results of another version of "
                               f"{self.sweep.path.name} ({kept} differs from it); resume with "
                               f"that file, or run this one with another --out")
        try:
            record = json.loads((self.folder / RECORD_FILE).read_text(encoding="utf-8"))
            self.started = datetime.fromisoformat(record["started"].replace("Z", "+00:00"))
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            pass  # a record lost or damaged: the one written at the end replaces it

    # ---- rows ---------------------------------------------------------------------------

    def add(self, cell, result: dict[str, Any]) -> None:
        """Keep a finished cell's row; rewrite ``cells.csv`` if the last rewrite is old."""
        self.rows[cell.index] = row_of(cell, result, self.columns)
        if time.monotonic() - self._last_flush >= FLUSH_SECONDS:
            self.flush()

    def flush(self) -> None:
        """Rewrite ``cells.csv`` with every row so far, in cell order."""
        from pwdsim.results.atomic import write_atomic

        write_atomic(self.folder / CELLS_FILE, self.csv_text(), overwrite=True)
        self._last_flush = time.monotonic()

    def csv_text(self) -> str:
        out = io.StringIO()
        writer = csv.DictWriter(out, fieldnames=self.columns, lineterminator="\n")
        writer.writeheader()
        for index in sorted(self.rows):
            writer.writerow(self.rows[index])
        return out.getvalue()

    def counts(self) -> dict[str, int]:
        failed = sum(1 for r in self.rows.values() if r["status"] == "failed")
        return {"cells": len(self.sweep.cells), "done": len(self.rows),
                "ok": len(self.rows) - failed, "failed": failed}

    # ---- closing ------------------------------------------------------------------------

    def close(self, status: str) -> None:
        """Write ``cells.csv`` (and ``cells.parquet``), then the record saying ``status``
        (``finished`` or ``interrupted``) with the hash of each file."""
        from pwdsim.results.atomic import write_atomic
        from pwdsim.sim.run import text_hash

        content = self.csv_text()
        write_atomic(self.folder / CELLS_FILE, content, overwrite=True)
        hashes = {SWEEP_FILE: text_hash(self.sweep.spec.text), CELLS_FILE: text_hash(content)}
        parquet = parquet_bytes(content) if status == "finished" else None
        if parquet is not None:
            import hashlib

            write_atomic(self.folder / PARQUET_FILE, parquet, overwrite=True)
            hashes[PARQUET_FILE] = hashlib.sha256(parquet).hexdigest()
        try:
            write_atomic(self.folder / RECORD_FILE, self._record(status, hashes),
                         overwrite=True)
        finally:
            self._release()

    def _record(self, status: str, files: dict[str, str] | None = None) -> str:
        from pwdsim.results.record import utc_text, versions
        from pwdsim.sim.run import text_hash

        sweep = self.sweep
        document = {
            "format": RECORD_FORMAT,
            "format_version": RECORD_VERSION,
            "command": "sweep",
            "argv": self.argv,
            "versions": versions(),
            "status": status,
            "executor": self.executor,
            "sweep": {"file": str(sweep.path), "sha256": text_hash(sweep.spec.text)},
            "settings": sweep.spec.settings.model_dump(mode="json"),
            "columns": columns_of(sweep),
            "seed": {
                "replicas": "replica k of a cell: SeedSequence(the cell's seed, spawn_key=(k,))",
                "copies": "perturbed copy i: SeedSequence(perturb.seed, spawn_key=(i,))",
            },
            "counts": self.counts(),
            "profiles": [{"spec": s.spec, "name": s.name, "path": s.path, "sha256": s.sha256,
                          "content": s.content} for s in sweep.sources],
            "started": utc_text(self.started),
            "finished": utc_text(datetime.now(timezone.utc)) if status != "running" else None,
            "files": dict(sorted((files or {}).items())),
        }
        return json.dumps(document, indent=2) + "\n"


def settle(folder: Path | str) -> None:
    """Rewrite a record left saying ``running`` to say ``interrupted``, when no live sweep
    holds the folder: a sweep killed with SIGKILL, or a machine that stopped, could not write
    it (every other end of a sweep does, in ``Store.close``), so the next open says it, as
    SQLite rolls back a hot journal at the next open. Nothing where the record is another
    status, unreadable, or where there is no ``flock`` to tell a live sweep from a dead one."""
    from pwdsim.locks import hold, release
    from pwdsim.results.atomic import write_atomic

    folder = Path(folder)
    try:
        handle = hold(folder / SWEEP_FILE)
    except OSError:  # BlockingIOError: a live sweep; else no sweep file to hold
        return
    if handle is None:
        return
    try:
        path = folder / RECORD_FILE
        record = json.loads(path.read_text(encoding="utf-8"))
        if record.get("status") != "running":
            return
        record["status"] = "interrupted"
        record["interrupted"] = ("the process running this sweep ended without closing it "
                                 "(killed, or the machine stopped); `pwdsim sweep FILE --out "
                                 "DIR --resume` finishes it")
        write_atomic(path, json.dumps(record, indent=2) + "\n", overwrite=True)
    except (OSError, ValueError, AttributeError, ResultsError):
        pass
    finally:
        release(handle)


def read_rows(path: Path, sweep) -> dict[int, dict[str, str]]:
    """The rows of a ``cells.csv`` written for ``sweep``, by cell number; none if the file
    does not exist yet. ``ResultsError`` naming the line of a row that is not this sweep's."""
    try:
        content = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        return {}
    except (OSError, UnicodeDecodeError) as exc:
        raise ResultsError(f"{path}: cannot be read: {exc}") from None
    columns = columns_of(sweep)
    reader = csv.DictReader(io.StringIO(content))
    if reader.fieldnames != columns:
        raise ResultsError(f"{path}:1: error: the columns are not this sweep's; the file was "
                           "edited, or written by another pwdsim")
    rows = {}
    for line, row in enumerate(reader, start=2):
        try:
            index = int(row["cell"])
            cell = sweep.cells[index]
        except (ValueError, IndexError, TypeError):
            raise ResultsError(f"{path}:{line}: error: cell {str(row['cell'])[:20]} is not a "
                               "cell of this sweep; the file was edited") from None
        if row["key"] != cell.key or None in row.values():
            raise ResultsError(f"{path}:{line}: error: cell {index}'s key is not {cell.key}; "
                               "the file was edited, or is another sweep's")
        rows[index] = row
    return rows


def read_cells(folder: Path | str) -> tuple[list[str], list[dict[str, str]]]:
    """The columns and rows of a sweep's ``cells.csv`` (``pwdsim plot --sweep``), as text, in
    cell order; ``ResultsError`` if the folder holds none."""
    from pwdsim.results.reading import folder_text

    settle(folder)
    path = Path(folder) / CELLS_FILE
    content = folder_text(folder, CELLS_FILE, give="a folder written by `pwdsim sweep`",
                          not_one=f"{folder} is not a sweep's results folder (or no cell has "
                          "finished yet)")
    reader = csv.DictReader(io.StringIO(content))
    if not reader.fieldnames or not {"cell", "key", "status"} <= set(reader.fieldnames):
        raise ResultsError(f"{path}:1: error: not a sweep's cells.csv (no cell, key and status "
                           "columns)")
    return list(reader.fieldnames), list(reader)


def cells_figure(folder: Path | str, *, x: str, y: str | None = None,
                 metric: str = "correct_rate", title: str | None = None):
    """The figure of a sweep's results folder (``pwdsim plot --sweep``): a heatmap of
    ``metric`` over ``x`` and ``y``, or lines over ``x`` alone (``report.figures_sweep``)."""
    from pwdsim.report.figures_sweep import sweep_figure

    columns, rows = read_cells(folder)
    return sweep_figure(rows, columns, x=x, y=y, metric=metric, title=title)


def parquet_bytes(content: str) -> bytes | None:
    """``cells.csv``'s table as Parquet, or ``None`` without pyarrow."""
    try:
        import pyarrow.csv as pacsv
        import pyarrow.parquet as pq
    except ImportError:
        return None
    import pyarrow as pa

    table = pacsv.read_csv(pa.py_buffer(content.encode("utf-8")))
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return sink.getvalue().to_pybytes()
