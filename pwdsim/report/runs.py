"""Renderables and JSON documents for the simulation commands (solve, train, table).

Pure functions over the library's results: nothing here prints, simulates or reads files.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from rich.console import Group
from rich.table import Table
from rich.text import Text

from pwdsim.report.notation import PolicyText, label, policy_legend
from pwdsim.vocab import ENGAGEMENT_LEVELS

#: The metrics of a training curve, with the label a table gives them.
METRIC_LABELS = {
    "average_return": "average return",
    "v_question": "V(Question)",
    "sum_updates": "sum of Q updates",
    "sum_abs_updates": "sum of |Q updates|",
    "regret": "regret (V* - return)",
    "cumulative_regret": "cumulative regret",
    "correct_policy": "correct-policy rate",
}

#: Policy shares below this are left out of a Table VI cell (they are in the JSON).
SHARE_SHOWN = 0.005


def _number(x: float) -> float | None:
    """A float for JSON: NaN (an interval of one replica) becomes null."""
    x = float(x)
    return None if math.isnan(x) else x


def _action(action: tuple[float, str], **extra: Any) -> dict[str, Any]:
    return {"rate": action[0], "difficulty": action[1], **extra}


# ---- solve ---------------------------------------------------------------------------------


def where(engagement: str) -> str:
    """``high engagement``, or ``sessions`` for a session model's single level."""
    return "sessions" if engagement == "session" else f"{engagement} engagement"


def optimum_text(solution: Any, *, gap: bool = True) -> str:
    """The exact optimum a learner is measured against, in words: the paper's model's optimal
    action and V*; for sessions, the oracle's first question at the most likely start level
    (what a learner's recommended first question is compared with) and the oracle's expected
    session return (what its regret is measured against)."""
    optimal = ", ".join(label(solution.actions[a]) for a in solution.optimal)
    if solution.session_value is not None:
        return (f"oracle's first question {optimal} at the likeliest start level, oracle "
                f"session value {solution.best_return:.3f}")
    rest = "" if not gap or math.isinf(solution.gap) else f", next best {solution.gap:.4f} lower"
    return f"exact optimum {optimal} (V* = {solution.v_star:.4f}{rest})"


def solution_table(profile: Any, solution: Any, settings: Any) -> Table:
    """Q*(Question, a) of every action: rows follow-up rates, columns difficulties; the optimal
    action(s) highlighted, and the gap to the best non-optimal action in the caption."""
    table = Table(
        title=f"{profile.name} ({profile.cognition}), {solution.engagement} engagement: Q*(Question, a)",
        title_justify="left",
        caption=PolicyText(
            f"optimal: {', '.join(label(solution.actions[a]) for a in solution.optimal)}"
            f" = {solution.q[solution.optimal[0]]:.4f}; next best is {solution.gap:.4f} lower"),
        caption_justify="left",
    )
    table.add_column("rate \\ difficulty")
    for difficulty in settings.difficulties:
        table.add_column(difficulty, justify="right")
    for rate in settings.rates:
        cells = []
        for difficulty in settings.difficulties:
            a = solution.actions.index((float(rate), difficulty))
            style = "bold green" if a in solution.optimal else ""
            cells.append(Text(f"{solution.q[a]:+.4f}", style=style))
        table.add_row(f"{float(rate):.1f}", *cells)
    return table


def solution_json(profile: Any, solutions: Sequence[Any]) -> dict[str, Any]:
    """``{"profile", "levels": [{"engagement", "actions", "optimal", "gap"}]}``."""
    return {
        "profile": profile.name,
        "levels": [
            {
                "engagement": s.engagement,
                "actions": [_action(act, value=float(s.q[a])) for a, act in enumerate(s.actions)],
                "optimal": [_action(s.actions[a], value=float(s.q[a])) for a in s.optimal],
                "gap": _number(s.gap),
            }
            for s in solutions
        ],
    }


# ---- train ---------------------------------------------------------------------------------


def shares_text(level: Any, limit: int = 3, sep: str = " · ") -> str:
    """``[1.0, M] 74% · [1.0, D] 25%``: the learned policies, most common first."""
    shares = [(a, s) for a, s in level.policy_shares() if s >= SHARE_SHOWN][:limit]
    if len(shares) == 1 and shares[0][1] == 1.0:
        return label(level.solution.actions[shares[0][0]])
    return sep.join(f"{label(level.solution.actions[a])} {s:.0%}" for a, s in shares)


def training_table(result: Any, level: Any) -> Table:
    """One level of a training run: the learned policy beside the exact optimum, the last
    epoch's metrics with 95% intervals, and the convergence epoch."""
    s = result.settings
    solution = level.solution
    median, q1, q3 = level.convergence_summary()
    table = Table(
        title=f"{result.profile_name}, {where(level.engagement)}: {result.agent}, "
        f"{s.seeds} replica{'s' if s.seeds != 1 else ''} x {s.epochs} epochs x "
        f"{s.episodes_per_epoch} episodes",
        title_justify="left",
        caption=PolicyText(
            f"{optimum_text(solution, gap=False)}; "
            f"learned {shares_text(level)}; greedy policy settled by epoch {median:g} "
            f"(IQR {q1:g}-{q3:g})"),
        caption_justify="left",
    )
    table.add_column(f"epoch {s.epochs}")
    table.add_column("mean", justify="right")
    table.add_column("95% interval", justify="right")
    table.add_column(f"epochs 1-{s.epochs}", no_wrap=True, min_width=min(SPARK_WIDTH, s.epochs))
    for metric, name in METRIC_LABELS.items():
        curve = level.curves.get(metric)
        if curve is None:
            continue
        low, high = curve.low[-1], curve.high[-1]
        shown = _percent if metric == "correct_policy" else _signed
        interval = "-" if math.isnan(low) else f"{shown(low)} .. {shown(high)}"
        table.add_row(name, shown(curve.mean[-1]), interval,
                      sparkline(curve.mean, curve.low, curve.high))
    return table


def _signed(x: float) -> str:
    """Four decimals for values of the rewards' size, one for sums in the thousands."""
    return f"{x:+.4f}" if abs(x) < 100 else f"{x:+.1f}"


def _percent(x: float) -> str:
    return f"{x:.1%}"


#: The bars of a sparkline, lowest first.
SPARK_BARS = "▁▂▃▄▅▆▇█"
#: Bars in a sparkline, each the mean of a run of consecutive epochs.
SPARK_WIDTH = 20
#: A sparkline's scale spans at least this many times the curve's mean 95% interval width.
SPARK_NOISE_SPAN = 2.0


def sparkline(mean: Any, low: Any = None, high: Any = None, width: int = SPARK_WIDTH) -> str:
    """A curve as a line of ``width`` bars (one per epoch when there are fewer epochs).

    ``mean``, ``low``, ``high``: (E,), the curve and its 95% interval. Each bar is the mean
    of a run of consecutive epochs, scaled between the lowest and highest bar; the scale
    spans at least ``SPARK_NOISE_SPAN`` times the curve's mean interval width, so that a curve which only wanders
    within its own uncertainty (learning has settled, or never started) draws as a nearly
    flat line instead of as noise blown up to full height.
    """
    import numpy as np

    mean = np.asarray(mean, dtype=np.float64)
    if mean.size == 0 or np.isnan(mean).all():
        return ""
    bins = [chunk for chunk in np.array_split(mean, min(width, mean.size)) if chunk.size]
    values = np.array([np.nanmean(chunk) if not np.isnan(chunk).all() else np.nan for chunk in bins])
    lo, hi = np.nanmin(values), np.nanmax(values)
    if low is not None and high is not None:
        widths = np.asarray(high, dtype=np.float64) - np.asarray(low, dtype=np.float64)
        noise = SPARK_NOISE_SPAN * float(np.nanmean(widths)) if not np.isnan(widths).all() else 0.0
        if hi - lo < noise:
            middle = (hi + lo) / 2
            lo, hi = middle - noise / 2, middle + noise / 2
    top = len(SPARK_BARS) - 1
    if hi - lo <= 0:
        return SPARK_BARS[top // 2] * len(values)
    levels = np.clip(np.rint((values - lo) / (hi - lo) * top), 0, top)
    return "".join(" " if np.isnan(v) else SPARK_BARS[int(v)] for v in levels)


def training_view(result: Any) -> Group:
    """Every level of a training run, one table each, and what a policy's notation means."""
    return Group(*(training_table(result, level) for level in result.levels),
                 PolicyText(policy_legend()))


def training_json(result: Any) -> dict[str, Any]:
    """The ``pwdsim train --json`` document (see docs/experiment.md for its fields)."""
    return {
        "profile": result.profile_name,
        "agent": result.agent,
        "seeds": result.settings.seeds,
        "settings": result.settings.model_dump(mode="json"),
        "levels": [_level_json(level) for level in result.levels],
    }


def _level_json(level: Any) -> dict[str, Any]:
    actions = level.solution.actions
    return {
        "engagement": level.engagement,
        "optimal": [_action(actions[a], value=float(level.solution.q[a])) for a in level.solution.optimal],
        "learned": [_action(actions[a], share=float(s)) for a, s in level.policy_shares()],
        "curves": {
            metric: {
                "mean": [_number(x) for x in curve.mean],
                "low": [_number(x) for x in curve.low],
                "high": [_number(x) for x in curve.high],
            }
            for metric, curve in level.curves.items()
        },
        "replicas": [
            {
                "replica": k,
                "action": _action(actions[int(a)]),
                "final_v": float(v),
                "converged_epoch": int(c),
                **({} if level.greedy_values is None
                   else {"greedy_value": float(level.greedy_values[k])}),
            }
            for k, (a, v, c) in enumerate(zip(level.final_action, level.final_v, level.converged_epoch))
        ],
        **({} if level.greedy_values is None else {"greedy_value": greedy_value_json(level)}),
    }


def greedy_value_json(level: Any) -> dict[str, Any]:
    """A session level's exact values of the replicas' final greedy policies: their mean,
    smallest and largest (each replica's is in ``replicas``)."""
    values = level.greedy_values
    return {"mean": float(values.mean()), "min": float(values.min()),
            "max": float(values.max())}


# ---- table (the paper's Table VI) -------------------------------------------------------------


def policy_cell(level: Any) -> Text:
    """A Table VI cell: the learned policy (with shares when there are several replicas), and
    a mark where the most common learned policy is not exactly optimal."""
    text = PolicyText(shares_text(level, sep="\n"))
    top = level.policy_shares()[0][0]
    if top not in level.solution.optimal:
        optimal = ", ".join(label(level.solution.actions[a]) for a in level.solution.optimal)
        text.append(f"\n✗ optimum {optimal}", style="bold red")
    return text


def policy_table(results: Sequence[Any], profiles: Sequence[Any]) -> Table:
    """The paper's Table VI: rows engagement levels, columns users in cognition order."""
    agent = results[0].agent if results else ""
    seeds = results[0].settings.seeds if results else 0
    table = Table(
        show_lines=True,
        title=f"Learned policy ({agent}, {seeds} replica{'s' if seeds != 1 else ''} each)",
        title_justify="left",
        caption=PolicyText(f"{policy_legend()} ✗: the most common learned policy is not the "
                           "exact optimum."),
        caption_justify="left",
    )
    table.add_column("engagement")
    for profile in profiles:
        table.add_column(f"{profile.name} ({profile.cognition})" if profile.name != profile.cognition
                         else profile.name)
    levels = [lvl for lvl in ENGAGEMENT_LEVELS
              if any(lvl in p.levels and p.dynamics is None for p in profiles)]
    if any(p.dynamics is not None for p in profiles):
        levels.append("session")  # engagement moves within a session: one row, the first question
    for engagement in levels:
        cells: list[Text | str] = []
        for result in results:
            found = [lv for lv in result.levels if lv.engagement == engagement]
            cells.append(policy_cell(found[0]) if found else "-")
        table.add_row("sessions (first question)" if engagement == "session" else engagement,
                      *cells)
    return table


def policy_json(results: Sequence[Any], profiles: Sequence[Any]) -> dict[str, Any]:
    """``{"seeds", "agent", "rows": [{"profile", "cognition", "engagement", "optimal", "learned"}]}``."""
    rows = []
    for result, profile in zip(results, profiles):
        for level in result.levels:
            actions = level.solution.actions
            rows.append({
                "profile": profile.name,
                "cognition": profile.cognition,
                "engagement": level.engagement,
                "optimal": [_action(actions[a], value=float(level.solution.q[a]))
                            for a in level.solution.optimal],
                "learned": [_action(actions[a], share=float(s)) for a, s in level.policy_shares()],
            })
    return {
        "seeds": results[0].settings.seeds if results else 0,
        "agent": results[0].agent if results else None,
        "rows": rows,
    }
