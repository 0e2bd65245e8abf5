"""Sweep throughput: one local worker against two on a 60-cell sweep, and Dask's cost per cell.

    python benchmarks/bench_sweep.py [--repeat 2] [--seeds 3000] [--dask]

The sweep: the paper's settings (100 epochs x 150 episodes, ``--seeds`` replicas a cell),
Q-learning on mci and moderate at every level, alpha over ten values: 60 cells of about 0.6 s
each on one core at the default 3,000 replicas (large enough that the pool's start-up, a
second or two, does not hide the second core; at 300 replicas a cell takes 73 ms since issue
18's kernel, and two workers gain only 1.6x). Each timing is the wall time of ``run_sweep`` into a
fresh folder, worker start-up included (spawning a worker and loading numba's cached kernel
costs one to two seconds), best of ``--repeat``. With ``--dask``, the same sweep on a Dask
LocalCluster of two worker processes (started before the timing, as a cluster already
running would be), and a sweep of 60 tiny cells (1 replica, 1 epoch: no work) on both
executors, whose time per cell is each executor's own overhead.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

SWEEP = """\
settings: {{seeds: {seeds}, epochs: {epochs}}}
axes:
  profiles: [mci, moderate]
  engagement: [all]
  alpha: {{from: 0.01, to: 0.3, steps: 10, scale: log}}
"""


def timed(sweep, folder: Path, **options) -> float:
    from pwdsim.sweep.runner import run_sweep

    shutil.rmtree(folder, ignore_errors=True)
    start = time.perf_counter()
    run = run_sweep(sweep, folder, **options)
    seconds = time.perf_counter() - start
    assert run.counts["ok"] == len(sweep.cells), run.counts
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--seeds", type=int, default=3000)
    parser.add_argument("--dask", action="store_true")
    args = parser.parse_args()

    import numba
    import numpy

    from pwdsim.sweep.cells import load_sweep

    print(f"python {platform.python_version()}, numpy {numpy.__version__}, numba "
          f"{numba.__version__}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    work = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        (work / "sweep.yaml").write_text(SWEEP.format(seeds=args.seeds, epochs=100))
        (work / "tiny.yaml").write_text(SWEEP.format(seeds=1, epochs=1))
        sweep = load_sweep(work / "sweep.yaml")
        tiny = load_sweep(work / "tiny.yaml")
        n = len(sweep.cells)
        timed(tiny, work / "warm", workers=1)  # numba's cache, compiled if it must be
        one = min(timed(sweep, work / "one", workers=1) for _ in range(args.repeat))
        two = min(timed(sweep, work / "two", workers=2) for _ in range(args.repeat))
        print(f"{n} cells, {args.seeds} replicas x 100 epochs x 150 episodes each")
        print(f"local, 1 worker:  {one:6.1f} s  ({one / n * 1000:.0f} ms a cell)")
        print(f"local, 2 workers: {two:6.1f} s  ({two / n * 1000:.0f} ms a cell), "
              f"speed-up {one / two:.2f}x")
        tiny_local = min(timed(tiny, work / "tiny-local", workers=2) for _ in range(args.repeat))
        print(f"local, 2 workers, {n} tiny cells: {tiny_local:.2f} s "
              f"({tiny_local / n * 1000:.0f} ms a cell, pool start-up included)")
        if args.dask:
            from distributed import LocalCluster

            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                              dashboard_address=":0") as cluster:
                address = cluster.scheduler_address
                timed(tiny, work / "dask-warm", executor="dask", scheduler=address)
                dask = min(timed(sweep, work / "dask", executor="dask", scheduler=address)
                           for _ in range(args.repeat))
                tiny_dask = min(timed(tiny, work / "tiny-dask", executor="dask",
                                      scheduler=address) for _ in range(args.repeat))
            print(f"dask, 2 workers:  {dask:6.1f} s  ({dask / n * 1000:.0f} ms a cell), "
                  f"{(dask - two) / n * 1000:+.0f} ms a cell against local")
            print(f"dask, 2 workers, {n} tiny cells: {tiny_dask:.2f} s "
                  f"({tiny_dask / n * 1000:.0f} ms a cell, cluster already running)")
            same = ((work / "dask" / "cells.csv").read_bytes()
                    == (work / "two" / "cells.csv").read_bytes())
            print(f"dask and local cells.csv identical: {same}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":  # the pools spawn processes that import this file
    main()
