"""Figures of training runs, drawn with matplotlib (the optional extra ``pwdsim[plot]``).

Each figure kind is one function taking the library's result objects and returning a
``matplotlib.figure.Figure``; ``save_figure`` writes any of them as PNG, SVG or PDF (by the
file's extension), safely. pyplot is never used: no global figure state, no backend switch,
no window; a figure renders through the Agg family of canvases wherever it is made.

- ``learning_curves``: the paper's Fig. 3 over many replicas. Rows are engagement levels,
  columns the per-epoch metrics (average return, V(Question) at the start of the epoch, the
  sum of Q-value updates); one colour per user, one line style per learner (solid
  Q-learning, dashed random); each curve the mean over replicas in a shaded 95% interval,
  and the exact optimum V* as a thin dotted line in the user's colour where it applies.

Every curve line carries the gid ``curve:PROFILE:AGENT``, every band ``band:PROFILE:AGENT``
and every optimum line ``optimum:PROFILE``, so that tests (and users) can find them.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pwdsim.errors import DependencyError, ResultsError, install_command

#: The figure formats ``save_figure`` writes, by file extension.
FIGURE_FORMATS: dict[str, str] = {".png": "png", ".svg": "svg", ".pdf": "pdf"}

#: The columns of the paper's Fig. 3.
FIG3_METRICS: tuple[str, ...] = ("average_return", "v_question", "sum_updates")

#: Column titles and axis labels of the metrics a figure can show.
METRIC_TITLES: dict[str, str] = {
    "average_return": "Average return per epoch",
    "v_question": "V(Question) at the start of the epoch",
    "sum_updates": "Sum of Q-value updates per epoch",
    "sum_abs_updates": "Sum of |Q-value updates| per epoch",
    "regret": "Regret per episode (V* - return)",
}
METRIC_AXIS: dict[str, str] = {
    "average_return": "average return",
    "v_question": "V(Question)",
    "sum_updates": "sum of Q updates",
    "sum_abs_updates": "sum of |Q updates|",
    "regret": "regret",
}

#: Metrics whose exact value is V*(Question): drawn as a reference line.
OPTIMUM_METRICS = frozenset({"average_return", "v_question"})
#: Metrics that settle at 0: a thin grey line at 0.
ZERO_METRICS = frozenset({"sum_updates", "regret"})

#: One colour per user, in the order given (Okabe & Ito's palette, safe for colour-blind
#: readers; the third user is green, as the paper's user 3).
PALETTE: tuple[str, ...] = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9",
                            "#000000", "#F0E442")

#: Line style per learner; learners not named here take the next unused style.
AGENT_STYLES: dict[str, str] = {"q-learning": "-", "random": "--"}
EXTRA_STYLES: tuple[Any, ...] = (":", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 2)))

#: The look of a figure printed at a paper's width (about 18 cm across two columns).
PAPER_WIDTH_INCHES = 7.2
ROW_HEIGHT_INCHES = 1.85
HEADER_INCHES = 1.25
STYLE: dict[str, Any] = {
    "font.size": 7.5,
    "axes.titlesize": 8,
    "axes.labelsize": 7.5,
    "xtick.labelsize": 6.5,
    "ytick.labelsize": 6.5,
    "legend.fontsize": 7,
    "figure.titlesize": 8.5,
    "axes.linewidth": 0.6,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "svg.hashsalt": "pwdsim",
}
CURVE_WIDTH = 1.1
BAND_ALPHA = 0.22
OPTIMUM_WIDTH = 0.7
PNG_DPI = 200

#: File metadata left out so that the same figure gives the same bytes.
_NO_DATES = {"pdf": {"CreationDate": None}, "svg": {"Date": None}, "png": {}}


def require_matplotlib():
    """The ``matplotlib`` module; ``DependencyError`` with the install command if missing."""
    try:
        import matplotlib
        import matplotlib.figure  # noqa: F401
    except ImportError:
        raise DependencyError(f"drawing figures needs matplotlib, which is not installed; "
                              f"install it with: {install_command('plot')}") from None
    return matplotlib


def agent_styles(agents: Sequence[str]) -> dict[str, Any]:
    """A distinct line style per learner: the fixed ones, then ``EXTRA_STYLES`` in order."""
    extra = iter(EXTRA_STYLES)
    return {a: AGENT_STYLES[a] if a in AGENT_STYLES else next(extra, "-") for a in agents}


def default_title(results: Sequence[Any]) -> str:
    """``Learning curves: users a, b; q-learning (solid), random (dashed)`` and the run's
    settings on a second line."""
    profiles = list(dict.fromkeys(r.profile_name for r in results))
    agents = list(dict.fromkeys(r.agent for r in results))
    styles = agent_styles(agents)
    names = {"-": "solid", "--": "dashed", ":": "dotted", "-.": "dash-dot"}
    learners = ", ".join(f"{a} ({names.get(styles[a], 'patterned')})" for a in agents)
    s = results[0].settings
    n = results[0].levels[0].n_replicas
    return (f"Learning curves of {', '.join(profiles)}: {learners}\n"
            f"mean of {n} replica{'s' if n != 1 else ''} with 95% interval; {s.epochs} epochs x "
            f"{s.episodes_per_epoch} episodes, epsilon {s.epsilon:g}, alpha {s.alpha:g}, seed {s.seed}")


def learning_curves(
    results: Sequence[Any],
    *,
    metrics: Sequence[str] = FIG3_METRICS,
    title: str | None = None,
    width: float = PAPER_WIDTH_INCHES,
):
    """The paper's Fig. 3 over replicas, from ``TrainResult``s (one per profile and agent).

    Rows: the engagement levels present (high, medium, low order); columns: ``metrics``.
    Returns a ``matplotlib.figure.Figure`` of ``width`` inches; axes share x, and y within a
    column, so that levels compare at a glance.
    """
    matplotlib = require_matplotlib()
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from pwdsim.vocab import ENGAGEMENT_LEVELS

    if not results:
        raise ResultsError("nothing to plot: no training results")
    profiles = list(dict.fromkeys(r.profile_name for r in results))
    agents = list(dict.fromkeys(r.agent for r in results))
    colours = {p: PALETTE[i % len(PALETTE)] for i, p in enumerate(profiles)}
    styles = agent_styles(agents)
    present = {lv.engagement for r in results for lv in r.levels}
    levels = [lv for lv in (*ENGAGEMENT_LEVELS, "session") if lv in present]  # "session": a
    # profile with dynamics, whose engagement moves within a session (docs/sessions.md)
    with matplotlib.rc_context(STYLE):
        figure = Figure(figsize=(width, HEADER_INCHES + ROW_HEIGHT_INCHES * len(levels)),
                        layout="constrained")
        axes = figure.subplots(len(levels), len(metrics), sharex=True, sharey="col", squeeze=False)
        drawn_optimum: set[tuple[int, int, str]] = set()
        for result in results:
            colour, style = colours[result.profile_name], styles[result.agent]
            for level in result.levels:
                row = levels.index(level.engagement)
                for col, metric in enumerate(metrics):
                    ax = axes[row, col]
                    curve = level.curves[metric]
                    epochs = range(1, len(curve.mean) + 1)
                    gid = f"{result.profile_name}:{result.agent}"
                    ax.fill_between(epochs, curve.low, curve.high, color=colour, alpha=BAND_ALPHA,
                                    linewidth=0, gid=f"band:{gid}")
                    ax.plot(epochs, curve.mean, color=colour, linestyle=style,
                            linewidth=CURVE_WIDTH, gid=f"curve:{gid}")
                    key = (row, col, result.profile_name)
                    if metric in OPTIMUM_METRICS and key not in drawn_optimum:
                        drawn_optimum.add(key)
                        ax.axhline(level.solution.best_return, color=colour, linestyle=":",
                                   linewidth=OPTIMUM_WIDTH, gid=f"optimum:{result.profile_name}")
        for row, engagement in enumerate(levels):
            for col, metric in enumerate(metrics):
                ax = axes[row, col]
                if metric in ZERO_METRICS:
                    ax.axhline(0.0, color="0.6", linewidth=0.5, zorder=0)
                ax.set_ylabel(METRIC_AXIS.get(metric, metric))
                ax.grid(True, linewidth=0.3, color="0.88")
                ax.margins(x=0)
                if row == 0:
                    ax.set_title(METRIC_TITLES.get(metric, metric))
                if row == len(levels) - 1:
                    ax.set_xlabel("epoch")
            where = "sessions" if engagement == "session" else f"{engagement} engagement"
            axes[row, 0].set_ylabel(f"{where}\n{METRIC_AXIS.get(metrics[0], metrics[0])}")
        handles = [Line2D([], [], color=colours[p], linewidth=2, label=p) for p in profiles]
        handles += [Line2D([], [], color="0.2", linestyle=styles[a], linewidth=CURVE_WIDTH, label=a)
                    for a in agents]
        handles.append(Line2D([], [], color="0.2", linestyle=":", linewidth=OPTIMUM_WIDTH,
                              label="exact optimum V*"))
        handles.append(Patch(color="0.2", alpha=BAND_ALPHA, linewidth=0, label="95% interval"))
        figure.legend(handles=handles, loc="outside lower center", ncols=-(-len(handles) // 2),
                      frameon=False, handlelength=2.6, columnspacing=1.4)
        figure.suptitle(title if title is not None else default_title(results))
    return figure


def figure_files(figure) -> dict[str, bytes]:
    """A results folder's figure files: ``figure.png`` and ``figure.pdf``."""
    return {f"figure.{fmt}": figure_bytes(figure, fmt) for fmt in ("png", "pdf")}


def figure_format(path: Path) -> str:
    """The format of a figure file from its extension; ``ResultsError`` for another one."""
    fmt = FIGURE_FORMATS.get(Path(path).suffix.lower())
    if fmt is None:
        raise ResultsError(f"{path}: cannot tell the figure format from '{Path(path).suffix}'; "
                           "give a file ending in .png, .svg or .pdf")
    return fmt


def plot_target(path: Path, *, force: bool = False) -> str:
    """What ``pwdsim plot --out PATH`` writes: ``"file"`` for a name ending in .png, .svg or
    .pdf, ``"folder"`` for an existing folder or a name without an extension. Raises
    ``ResultsError`` for another extension, or for an existing figure file without ``force``
    (before a long run, not after it)."""
    path = Path(path)
    if path.is_dir():
        return "folder"
    if path.suffix.lower() in FIGURE_FORMATS:
        if path.exists() and not force:
            raise ResultsError(f"{path} already exists; choose another name, or pass --force to "
                               "replace it")
        return "file"
    if path.suffix:
        raise ResultsError(f"{path}: cannot tell the figure format from '{path.suffix}'; give a "
                           "file ending in .png, .svg or .pdf, or a folder name without an "
                           "extension for the figure and the result files")
    return "folder"


def figure_bytes(figure, fmt: str) -> bytes:
    """The figure rendered as ``fmt`` (png, svg or pdf), without dates in its metadata."""
    matplotlib = require_matplotlib()
    buffer = io.BytesIO()
    with matplotlib.rc_context(STYLE):
        figure.savefig(buffer, format=fmt, dpi=PNG_DPI, metadata=_NO_DATES[fmt])
    return buffer.getvalue()


def save_figure(figure, path: Path, *, overwrite: bool = False) -> None:
    """Write ``figure`` to ``path`` in the format its extension names, atomically; an
    existing file is refused unless ``overwrite`` (``ResultsError``)."""
    from pwdsim.results.atomic import write_atomic

    path = Path(path)
    fmt = figure_format(path)
    if path.exists() and not overwrite:
        raise ResultsError(f"{path} already exists; choose another name, or pass --force to replace it")
    write_atomic(path, figure_bytes(figure, fmt), overwrite=overwrite)
