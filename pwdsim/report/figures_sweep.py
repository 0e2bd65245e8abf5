"""The figure of a sweep (``pwdsim plot --sweep``): a heatmap of a metric over two axes, its
value written in each cell, or lines over one axis.

Takes plain rows (``cells.csv``'s, as text), not the sweep face's objects. The axes not drawn
that vary make panels (a heatmap each) or lines (one each); the replicate axes, ``copy`` and
``seed`` (and ``profile`` in a sweep of perturbed copies, whose ``base`` names the person),
are averaged over instead. Failed cells are left out (a heatmap cell without any is blank).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from pwdsim.errors import ResultsError
from pwdsim.report.sweeps import NUMERIC, axis_columns, number

#: Panels a heatmap figure may have: more means an axis that should be drawn or fixed.
MAX_PANELS = 12

PANEL_INCHES = 3.4


def replicate_axes(columns: Sequence[str]) -> set[str]:
    """The axes a figure averages over."""
    out = {"copy", "seed"}
    if "base" in columns:
        out.add("profile")
    return out


def _order(values: list[str]) -> list[str]:
    """Distinct values: numerically sorted if all are numbers, else in order of appearance."""
    distinct = list(dict.fromkeys(values))
    try:
        return sorted(distinct, key=float)
    except ValueError:
        return distinct


def sweep_figure(rows: Sequence[dict[str, str]], columns: Sequence[str], *, x: str,
                 y: str | None = None, metric: str = "correct_rate", title: str | None = None):
    """The figure (``matplotlib.figure.Figure``) of ``metric`` over axis ``x`` (and ``y``).
    ``ResultsError`` naming the choices for an axis or metric the rows lack."""
    from pwdsim.report.figures import require_matplotlib

    require_matplotlib()
    from matplotlib.figure import Figure

    axes = axis_columns(columns)
    for option, name in (("--x", x), ("--y", y)):
        if name is not None and name not in axes:
            raise ResultsError(f"{option}: '{name[:40]}' is not an axis of this sweep; use one of "
                               f"{', '.join(axes)}")
    if y == x:
        raise ResultsError("--y: give another axis than --x")
    if metric not in NUMERIC:
        raise ResultsError(f"--metric: '{metric[:40]}' is not a metric of cells.csv; use one of "
                           f"{', '.join(NUMERIC)}")
    ok = [r for r in rows if r["status"] == "ok"]
    if not ok:
        raise ResultsError("no cell of this sweep has finished without failing: nothing to draw")
    averaged = (replicate_axes(columns) & set(axes)) - {x, y}
    facets = [a for a in axes if a not in (x, y) and a not in averaged
              and len({r[a] for r in ok}) > 1]
    groups: dict[tuple, list[dict[str, str]]] = {}
    for r in ok:
        groups.setdefault(tuple(r[a] for a in facets), []).append(r)
    xs = _order([r[x] for r in ok])
    label = metric.replace("_", " ")
    mean_note = (f"; mean over {', '.join(sorted(a for a in averaged if len({r[a] for r in ok}) > 1))}"
                 if any(len({r[a] for r in ok}) > 1 for a in averaged) else "")

    def mean(cells: list[dict[str, str]]) -> float:
        values = [number(r[metric]) for r in cells]
        values = [v for v in values if not math.isnan(v)]
        return sum(values) / len(values) if values else math.nan

    if y is None:
        figure = Figure(figsize=(6.4, 4.0), layout="constrained")
        ax = figure.add_subplot()
        numeric = _numeric(xs)
        positions = [float(v) for v in xs] if numeric else list(range(len(xs)))
        for key, cells in groups.items():
            values = [mean([r for r in cells if r[x] == v]) for v in xs]
            name = ", ".join(f"{a} {k}" for a, k in zip(facets, key)) or label
            line = ax.plot(positions, values, marker="o", label=name)[0]
            for px, value in zip(positions, values):
                if not math.isnan(value):
                    ax.annotate(_fmt(value, metric), (px, value), textcoords="offset points",
                                xytext=(0, 5), ha="center", fontsize=7, color=line.get_color())
        if numeric and min(positions) > 0 and max(positions) / min(positions) > 20:
            ax.set_xscale("log")
        if not numeric:
            ax.set_xticks(positions, xs)
        ax.set_xlabel(x)
        ax.set_ylabel(label)
        if len(groups) > 1:
            ax.legend(fontsize=7)
        figure.suptitle(title or f"{label} over {x}{mean_note}", fontsize=9)
        return figure
    if len(groups) > MAX_PANELS:
        raise ResultsError(f"{len(groups)} panels (one per value of {', '.join(facets)}): more than "
                           f"{MAX_PANELS}; draw one of those axes as --x or --y instead")
    ys = _order([r[y] for r in ok])
    n = len(groups)
    cols = min(n, 3)
    rows_n = math.ceil(n / cols)
    figure = Figure(figsize=(PANEL_INCHES * cols + 0.8, PANEL_INCHES * 0.85 * rows_n + 0.6),
                    layout="constrained")
    panels = figure.subplots(rows_n, cols, squeeze=False)
    low, high = _limits(metric, ok)
    image = None
    for k, (key, cells) in enumerate(groups.items()):
        ax = panels[k // cols][k % cols]
        grid = [[mean([r for r in cells if r[x] == vx and r[y] == vy]) for vx in xs] for vy in ys]
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", vmin=low, vmax=high)
        for i, row in enumerate(grid):
            for j, value in enumerate(row):
                if not math.isnan(value):
                    shade = (value - low) / (high - low) if high > low else 0.5
                    ax.text(j, i, _fmt(value, metric), ha="center", va="center", fontsize=6.5,
                            color="black" if shade > 0.6 else "white")
        ax.set_xticks(range(len(xs)), [_short(v) for v in xs], fontsize=6.5, rotation=45)
        ax.set_yticks(range(len(ys)), [_short(v) for v in ys], fontsize=6.5)
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(", ".join(f"{a} {v}" for a, v in zip(facets, key)) or label, fontsize=8)
    for k in range(n, rows_n * cols):
        panels[k // cols][k % cols].set_visible(False)
    if image is not None:
        figure.colorbar(image, ax=panels.ravel().tolist(), label=label, shrink=0.8)
    figure.suptitle(title or f"{label} over {x} and {y}{mean_note}", fontsize=9)
    return figure


def _numeric(values: list[str]) -> bool:
    try:
        [float(v) for v in values]
    except ValueError:
        return False
    return True


def _short(value: str) -> str:
    try:
        return f"{float(value):.3g}"
    except ValueError:
        return value


def _fmt(value: float, metric: str) -> str:
    if metric in ("correct_rate", "learned_share"):
        return f"{value:.0%}"
    if math.isinf(value):
        return "never"
    return f"{value:.3g}"


def _limits(metric: str, rows: list[dict[str, str]]) -> tuple[float, float]:
    if metric in ("correct_rate", "learned_share"):
        return 0.0, 1.0
    values = [number(r[metric]) for r in rows]
    values = [v for v in values if math.isfinite(v)]
    return (min(values), max(values)) if values else (0.0, 1.0)
