"""``run_sweep``: a sweep's cells run on an executor into its results folder, resumably."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pwdsim.errors import SettingsError

#: ``progress(done, total, failed, seconds)``: cells finished (those a resumed sweep had
#: too), cells in all, failed cells so far, seconds since this run started.
Progress = Callable[[int, int, int, float], None]

EXECUTORS = ("local", "dask")


@dataclass(frozen=True)
class SweepRun:
    """What a sweep's run did: its folder, the rows of ``cells.csv`` (text, in cell order),
    the counts (``cells``, ``done``, ``ok``, ``failed``), the cells this run computed
    (``ran``) and those a resumed folder held already (``kept``), and the seconds it took."""

    folder: Path
    columns: list[str]
    rows: list[dict[str, str]]
    counts: dict[str, int]
    ran: int
    kept: int
    seconds: float


def run_sweep(
    sweep,
    out: Path | str,
    *,
    resume: bool = False,
    executor: str = "local",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Progress | None = None,
    argv: list[str] | None = None,
    on_started: Callable[[Any], None] | None = None,
) -> SweepRun:
    """Run every cell of ``sweep`` (``pwdsim.sweep.cells.load_sweep``) not yet in ``out``
    (with ``resume``) on ``executor`` (``local``: ``workers`` processes here; ``dask``: a
    LocalCluster of ``workers``, or the scheduler at ``scheduler``), writing ``out`` as cells
    finish. A ``KeyboardInterrupt`` leaves ``out`` with every finished row, resumable.
    ``on_started(store)`` is called once the folder is open (tests use it to kill workers)."""
    from pwdsim.sweep.execute import run_dask, run_local
    from pwdsim.sweep.store import Store

    if executor not in EXECUTORS:
        raise SettingsError(f"--executor: '{str(executor)[:20]}' is not an executor; use local "
                            "or dask")
    if scheduler is not None and executor != "dask":
        raise SettingsError("--scheduler needs --executor dask")
    store = Store(Path(out), sweep, argv=list(argv or []), executor=executor)
    kept = store.open(resume=resume)
    todo = [c for c in sweep.cells if c.index not in store.rows]
    total = len(sweep.cells)
    started = time.monotonic()
    ran = 0

    def report() -> None:
        if progress is not None:
            counts = store.counts()
            progress(counts["done"], total, counts["failed"], time.monotonic() - started)

    def on_result(index: int, result: dict[str, Any]) -> None:
        nonlocal ran
        store.add(sweep.cells[index], result)
        ran += 1
        report()

    report()
    if on_started is not None:
        on_started(store)
    status = "interrupted"
    try:
        if not todo:
            pass
        elif executor == "dask":
            run_dask(todo, on_result, workers=workers, scheduler=scheduler)
        else:
            run_local(todo, on_result, workers=workers)
        status = "finished"
    finally:
        store.close(status)
    rows = [store.rows[i] for i in sorted(store.rows)]
    return SweepRun(store.folder, store.columns, rows, store.counts(), ran, kept,
                    time.monotonic() - started)
