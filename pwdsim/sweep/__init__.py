"""Sweeps: many experiments in one command, resumable, on this machine or on a Dask cluster.

A sweep file (``spec``) names the axes of a grid (profiles, perturbed copies of profiles,
engagement levels, learners, any setting, seeds) or an explicit list of cells; ``cells``
expands it into cells, each one ``pwdsim train`` of one profile at one level with one set of
settings; ``execute`` runs them in a local process pool or on Dask; ``store`` keeps the
results folder (``cells.csv``, written as cells finish, and read back by ``--resume``);
``runner.run_sweep`` ties them together. A cell's numbers are those ``pwdsim compare``
prints (``pwdsim.sim.compare.summarise``): nothing here computes a metric of its own.
"""

from __future__ import annotations

__all__ = ["load_sweep", "run_sweep", "read_cells", "cells_figure"]


def __getattr__(name: str):
    if name == "load_sweep":
        from pwdsim.sweep.cells import load_sweep

        return load_sweep
    if name == "run_sweep":
        from pwdsim.sweep.runner import run_sweep

        return run_sweep
    if name == "read_cells":
        from pwdsim.sweep.store import read_cells

        return read_cells
    if name == "cells_figure":
        from pwdsim.sweep.store import cells_figure

        return cells_figure
    raise AttributeError(name)
