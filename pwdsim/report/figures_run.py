"""The figure of a run, as ``pwdsim plot`` draws it: the paper's Fig. 3 or, with ``compare``,
the learners side by side."""

from __future__ import annotations

from typing import Any

from pwdsim.report.figures import learning_curves


def run_figure(run: Any, *, compare: bool = False, title: str | None = None):
    """The figure of a ``pwdsim.sim.run.Run``: the paper's Fig. 3 (``learning_curves``), or
    with ``compare`` the learners side by side (``figures_compare.compare_figure``)."""
    if not compare:
        return learning_curves(run.results, title=title)
    from pwdsim.report.figures_compare import compare_figure
    from pwdsim.sim.compare import comparison_of

    return compare_figure(comparison_of(run), title=title)
