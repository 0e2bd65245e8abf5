"""``pwdsim sweep``: a grid of experiments, here or on Dask."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Callable, Optional

import typer

from pwdsim.cli.app import (
    JsonOption,
    QuietOption,
    _argv,
    _fail,
    _print_json,
    _reports_errors,
    app,
    stderr,
    stdout,
)

#: Seconds between the progress lines a sweep writes when stderr is not a terminal (a log).
SWEEP_LOG_SECONDS = 30.0


@contextlib.contextmanager
def _sweep_progress(quiet: bool) -> Iterator[Callable[[int, int, int, float], None] | None]:
    """A sweep's ``progress(done, total, failed, seconds)``: a bar on a terminal; else a line
    every ``SWEEP_LOG_SECONDS`` and one at the end (cells done / total, rate, time left)."""
    from pwdsim.report.sweeps import progress_text

    if quiet:
        yield None
        return
    first: list[int] = []
    if stderr.is_terminal:
        from rich.progress import BarColumn, Progress, TextColumn

        with Progress(BarColumn(), TextColumn("{task.description}"), console=stderr,
                      transient=True) as bar:
            task = bar.add_task("sweep", total=None)

            def draw(done: int, total: int, failed: int, seconds: float) -> None:
                first.append(done) if not first else None
                bar.update(task, completed=done, total=total,
                           description=progress_text(done, total, failed, seconds,
                                                     ran=done - first[0]))

            yield draw
        return
    import time

    last = [time.monotonic()]

    def log(done: int, total: int, failed: int, seconds: float) -> None:
        first.append(done) if not first else None
        now = time.monotonic()
        if done == total or now - last[0] >= SWEEP_LOG_SECONDS:
            last[0] = now
            _fail(progress_text(done, total, failed, seconds, ran=done - first[0]))

    yield log


@app.command(short_help="Run many experiments from a sweep file, here or on Dask.")
@_reports_errors
def sweep(
    sweep_file: Annotated[Path, typer.Argument(metavar="SWEEP.yaml", help="The sweep file: its "
                                               "axes or cells (docs/sweeps.md).")],
    out: Annotated[Optional[Path], typer.Option(
        "--out", metavar="DIR", help="The results folder: sweep.yaml, run.json, cells.csv. "
        "Default: the sweep file's name, in the current folder.", show_default=False)] = None,
    resume: Annotated[bool, typer.Option(
        "--resume", help="Go on with the sweep in --out: skip the cells it has finished.")] = False,
    executor: Annotated[str, typer.Option(
        "--executor", metavar="NAME", help="Where cells run: local (processes on this machine) "
        "or dask (Dask distributed: a cluster started here, or --scheduler's).")] = "local",
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", metavar="ADDRESS", help="With --executor dask: the scheduler of an "
        "existing cluster, such as tcp://host:8786.", show_default=False)] = None,
    workers: Annotated[Optional[int], typer.Option(
        "--workers", metavar="N", help="Processes (local) or Dask workers started here. "
        "Default: the machine's cores.", show_default=False)] = None,
    yes: Annotated[bool, typer.Option(
        "--yes", help="Run a sweep of more than 1,000 cells without asking.")] = False,
    quiet: QuietOption = False,
    as_json: JsonOption = False,
) -> None:
    """Run a sweep of experiments: a grid of profiles, learners and settings, resumable."""
    from pwdsim.report.sweeps import sweep_json, sweep_view
    from pwdsim.sweep import load_sweep, run_sweep

    folder = out if out is not None else Path(sweep_file.stem)
    loaded = load_sweep(sweep_file, confirm=yes)
    try:
        with _sweep_progress(quiet) as progress:
            result = run_sweep(loaded, folder, resume=resume, executor=executor, workers=workers,
                               scheduler=scheduler, progress=progress, argv=_argv())
    except KeyboardInterrupt:
        _fail(f"interrupted; the finished cells are in {folder}/cells.csv; go on with: pwdsim "
              f"sweep {sweep_file} --out {folder} --resume")
        raise typer.Exit(130) from None
    document = (result.rows, result.columns, result.counts)
    extra = {"folder": result.folder, "ran": result.ran, "kept": result.kept}
    if as_json:
        _print_json(sweep_json(*document, **extra))
    else:
        stdout.print(sweep_view(*document, **extra))
