"""The figure of ``pwdsim plot --compare``: learners side by side over epochs.

One row per profile and engagement level; two columns: the cumulative regret against the
exact optimum, and the share of replicas whose recommended action is exactly optimal; one
line per learner (mean), with its 95% band (Student t for the regret, Wilson for the share).
matplotlib is imported only when a figure is drawn.
"""

from __future__ import annotations

from typing import Any

from pwdsim.errors import ResultsError
from pwdsim.report.figures import (
    BAND_ALPHA,
    CURVE_WIDTH,
    HEADER_INCHES,
    PALETTE,
    PAPER_WIDTH_INCHES,
    ROW_HEIGHT_INCHES,
    STYLE,
    require_matplotlib,
)

#: The two panels of a row: metric, column title, axis label.
PANELS = (
    ("cumulative_regret", "Cumulative regret", "sum of V* - Q*(action)"),
    ("correct_policy", "Correct-policy rate", "share of replicas optimal"),
)


def compare_title(comparison: Any) -> str:
    """The default title: the learners and the run's size."""
    s = comparison.settings
    n = int(s.seeds)
    return (f"Learners compared: {', '.join(comparison.agents)}\nmean of {n} "
            f"replica{'s' if n != 1 else ''} with 95% interval; {s.epochs} epochs x "
            f"{s.episodes_per_epoch} episodes, seed {s.seed}")


def compare_figure(comparison: Any, *, title: str | None = None, width: float = PAPER_WIDTH_INCHES):
    """A ``matplotlib.figure.Figure`` of a ``pwdsim.sim.compare.Comparison``: rows its rows, columns
    ``PANELS``, one colour per learner (the same in every panel)."""
    matplotlib = require_matplotlib()
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    if not comparison.rows:
        raise ResultsError("nothing to plot: the comparison has no rows")
    colours = {a: PALETTE[i % len(PALETTE)] for i, a in enumerate(comparison.agents)}
    rows = comparison.rows
    with matplotlib.rc_context(STYLE):
        figure = Figure(figsize=(width, HEADER_INCHES + ROW_HEIGHT_INCHES * len(rows)),
                        layout="constrained")
        axes = figure.subplots(len(rows), len(PANELS), sharex=True, squeeze=False)
        for r, row in enumerate(rows):
            for c, (metric, column_title, axis) in enumerate(PANELS):
                ax = axes[r, c]
                for agent, level in row.results.items():
                    curve = level.curves[metric]
                    epochs = range(1, len(curve.mean) + 1)
                    ax.fill_between(epochs, curve.low, curve.high, color=colours[agent],
                                    alpha=BAND_ALPHA, linewidth=0, gid=f"band:{agent}")
                    ax.plot(epochs, curve.mean, color=colours[agent], linewidth=CURVE_WIDTH,
                            gid=f"curve:{agent}")
                if metric == "correct_policy":
                    ax.set_ylim(-0.02, 1.02)
                ax.grid(True, linewidth=0.3, color="0.88")
                ax.margins(x=0)
                ax.set_ylabel(f"{row.profile_name}, {row.engagement}\n{axis}" if c == 0 else axis)
                if r == 0:
                    ax.set_title(column_title)
                if r == len(rows) - 1:
                    ax.set_xlabel("epoch")
        handles = [Line2D([], [], color=colours[a], linewidth=2, label=a) for a in comparison.agents]
        handles.append(Patch(color="0.2", alpha=BAND_ALPHA, linewidth=0, label="95% interval"))
        figure.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 5),
                      frameon=False)
        figure.suptitle(title if title is not None else compare_title(comparison))
    return figure
