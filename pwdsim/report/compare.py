"""Renderables and JSON documents of ``pwdsim compare``: learners side by side.

Pure functions over a ``pwdsim.sim.compare.Comparison``: nothing here prints, simulates or reads
files.
"""

from __future__ import annotations

import math
from typing import Any

from rich.console import Group
from rich.table import Table
from rich.text import Text

from pwdsim.report.notation import PolicyText, policy_legend
from pwdsim.report.runs import greedy_value_json, optimum_text, where

#: How a column's best value is marked (besides bold), so that it shows without colour too.
BEST_MARK = "*"

#: The curves a results folder keeps for ``pwdsim plot --compare``.
PLOTTED = ("cumulative_regret", "correct_policy")


def _finite(x: float) -> float | None:
    """A float for JSON: NaN and infinity (an undefined interval, never optimal) become null."""
    x = float(x)
    return x if math.isfinite(x) else None


def _span(low: float, high: float) -> str:
    """An interval as a table cell: "1174-1783", or "-488 to 1427" where a bound is negative
    (a hyphen between would read as a minus)."""
    if low < 0 or high < 0:
        return f"{low:.0f} to {high:.0f}"
    return f"{low:.0f}-{high:.0f}"


def _best(values: list[float], higher: bool) -> set[int]:
    """The indices of the best of ``values`` (every tie), ignoring NaN."""
    usable = [v for v in values if not math.isnan(v)]
    if not usable:
        return set()
    target = max(usable) if higher else min(usable)
    return {i for i, v in enumerate(values) if v == target}


def _epoch(x: float) -> str:
    return "never" if math.isinf(x) else f"{x:g}"


def compare_table(row: Any, seeds: int) -> Table:
    """One profile at one level: a line per learner with its correct-policy rate, cumulative
    regret (mean and 95% interval), last epoch's average return and median epoch at which
    its policy became optimal; the best of each column in bold and marked ``*``."""
    hidden = getattr(row, "hidden", None)
    blind = "" if hidden is None else f", hidden (belief-space) optimum {hidden:.3f}"
    table = Table(
        title=PolicyText(
            f"{row.profile_name}, {where(row.engagement)}: {optimum_text(row.solution)}"
            f"{blind}, {seeds} replica{'s' if seeds != 1 else ''}"),
        title_justify="left",
    )
    table.add_column("learner", no_wrap=True)
    table.add_column("correct", justify="right")
    table.add_column("regret", justify="right")
    table.add_column("95% interval", justify="right", no_wrap=True)
    table.add_column("return", justify="right")
    table.add_column("optimal\nfrom", justify="right")
    if hidden is not None:
        table.add_column("below\nhidden", justify="right")
    summaries = row.summaries()
    best = [
        _best([s.correct_rate for s in summaries], higher=True),
        _best([s.regret_mean for s in summaries], higher=False),
        _best([s.last_return for s in summaries], higher=True),
        _best([s.median_epoch_optimal for s in summaries], higher=False),
    ]
    for i, s in enumerate(summaries):
        interval = "-" if s.regret_ci is None else _span(*s.regret_ci)
        cells = [f"{s.correct_rate:.1%}", f"{s.regret_mean:.1f}", f"{s.last_return:+.3f}",
                 _epoch(s.median_epoch_optimal)]
        marked = [Text(c + BEST_MARK, style="bold") if i in b and not (k == 3 and c == "never")
                  else Text(c) for k, (c, b) in enumerate(zip(cells, best))]
        extra = [] if hidden is None else [Text(f"{s.hidden_gap:+.3f}")]
        table.add_row(s.agent, marked[0], marked[1], interval, marked[2], marked[3], *extra)
    return table


def compare_view(comparison: Any) -> Group:
    """Every row of a comparison, one table each, what the columns mean and what a policy's
    notation means."""
    seeds = int(comparison.settings.seeds)
    s = comparison.settings
    note = Text(
        f"{s.epochs} epochs x {s.episodes_per_epoch} episodes. correct: share of replicas "
        "whose recommended action at the end is exactly optimal; regret: cumulative, the sum "
        "over every episode of V* - Q*(chosen action), mean and 95% interval; return: mean "
        "return of the last epoch; optimal from: median first epoch from which the recommended "
        "action stays optimal (never: not in half the replicas); below hidden (sessions): "
        "the belief-space optimum, the best a robot that cannot see engagement can expect, "
        "minus the last epoch's return (the regret is against the oracle, who sees it). "
        "*: the best in its column."
    )
    return Group(*(compare_table(row, seeds) for row in comparison.rows), note,
                 PolicyText(policy_legend()))


def _summary_json(s: Any) -> dict[str, Any]:
    return {
        "agent": s.agent,
        "correct_rate": s.correct_rate,
        "regret_mean": s.regret_mean,
        "regret_ci": None if s.regret_ci is None else [s.regret_ci[0], s.regret_ci[1]],
        "last_return": s.last_return,
        "median_epoch_optimal": _finite(s.median_epoch_optimal),
        **({} if s.hidden_gap is None else {
            "hidden_gap": s.hidden_gap,
            "hidden_gap_ci": None if s.hidden_gap_ci is None else list(s.hidden_gap_ci)}),
    }


def compare_json(comparison: Any, *, curves: bool = False) -> dict[str, Any]:
    """``{"seeds", "rows": [{"profile", "engagement", "optimal", "learners": [{"agent",
    "correct_rate", "regret_mean", "regret_ci", "last_return", "median_epoch_optimal"}]}]}``;
    a session row also has ``"hidden"`` (the belief-space optimum) and each of its learners
    ``"hidden_gap"`` (that minus ``last_return``) and ``"hidden_gap_ci"``, and, for a learner
    acting greedily on its ``q``, ``"greedy_value"``: the exact expected session return of each
    replica's final greedy policy (``per_replica``) with their ``mean``, ``min`` and ``max``.

    ``median_epoch_optimal`` is null when fewer than half the replicas end optimal. With
    ``curves``, each learner also carries ``"curves"``: ``{metric: {"mean", "low", "high"}}``
    over epochs for the metrics of ``PLOTTED`` (what ``pwdsim plot --compare`` draws), and
    the document ``"settings"``.
    """
    rows = []
    for row in comparison.rows:
        actions = row.solution.actions
        learners = []
        for s, level in zip(row.summaries(), row.results.values()):
            entry = _summary_json(s)
            if getattr(level, "greedy_values", None) is not None:
                entry["greedy_value"] = {**greedy_value_json(level),
                                         "per_replica": [float(v) for v in level.greedy_values]}
            if curves:
                entry["curves"] = {
                    m: {part: [_finite(x) for x in getattr(level.curves[m], part)]
                        for part in ("mean", "low", "high")}
                    for m in PLOTTED
                }
            learners.append(entry)
        rows.append({
            "profile": row.profile_name,
            "engagement": row.engagement,
            "optimal": [{"rate": actions[a][0], "difficulty": actions[a][1],
                         "value": float(row.solution.q[a])} for a in row.solution.optimal],
            "learners": learners,
            **({} if getattr(row, "hidden", None) is None else {"hidden": row.hidden}),
        })
    document: dict[str, Any] = {"seeds": int(comparison.settings.seeds), "rows": rows}
    if curves:
        document["settings"] = comparison.settings.model_dump(mode="json")
    return document
