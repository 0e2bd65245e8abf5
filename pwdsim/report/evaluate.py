"""Renderables and JSON for ``pwdsim evaluate`` and ``pwdsim improve``.

Pure functions over ``pwdsim.offline.from_log.LogEvaluation`` (and the improvement and plan
results): each estimator's value, 95% interval and (1 - delta) lower bound, the gain over the
policy in use, the logging policy's own value beside them, the effective sample size and the
verdict.
"""

from __future__ import annotations

import math
from typing import Any

from rich import box
from rich.console import Group
from rich.table import Table
from rich.text import Text


def _num(x: float) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3f}"


def _finite(x: float) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def estimates_table(evaluation, title: str = "") -> Table:
    """One row per estimator, the gain and the logging policy's own value."""
    conf = f"{100 * (1 - evaluation.delta):g}%"
    table = Table(box=box.HEAVY_HEAD, title=title or None)
    for name in ("estimator", "value", "95% interval", f"{conf} lower bound"):
        table.add_column(name, justify="left" if name == "estimator" else "right")
    for e in evaluation.estimates.values():
        mark = " *" if e.name == evaluation.headline else ""
        table.add_row(e.name + mark, _num(e.value), f"{_num(e.low)} to {_num(e.high)}",
                      _num(e.lower))
    g = evaluation.gain
    table.add_row(f"gain over the policy in use ({evaluation.headline})", _num(g.value),
                  f"{_num(g.low)} to {_num(g.high)}", _num(g.lower))
    lg = evaluation.logged
    table.add_row("the policy in use (on-policy)", _num(lg.value), f"{_num(lg.low)} to "
                  f"{_num(lg.high)}", _num(lg.lower))
    return table


def evaluation_view(result) -> Group:
    """What ``pwdsim evaluate`` prints."""
    ev = result.evaluation
    turns = f"{ev.turns} turn{'s' if ev.turns != 1 else ''}"
    head = (f"{result.candidate} on {result.log}: {ev.sessions:,} sessions of up to {turns}, "
            f"logged under {result.logging or 'a policy whose file was not found'}; "
            f"model: {result.model or 'none (importance sampling only)'}")
    parts: list[Any] = [Text(head), estimates_table(ev),
                        Text(f"* the headline: its bound is the verdict's. Effective sample "
                             f"size {ev.ess:,.1f} of {ev.sessions:,}."),
                        Text(ev.verdict())]
    if ev.bootstrap:
        b = ev.bootstrap
        parts.append(Text(f"Bootstrap ({b['resamples']:,} resamples; assumes the mean's "
                          f"bootstrap distribution is near its own): the {ev.headline} value "
                          f"is at least {b['value_lower']:.3f}, the gain at least "
                          f"{b['gain_lower']:.3f}, with {100 * (1 - ev.delta):g}% confidence."))
    parts += [Text(f"note: {n}") for n in result.notes]
    return Group(*parts)


def estimate_json(e) -> dict[str, Any]:
    return {"name": e.name, "value": _finite(e.value), "low": _finite(e.low),
            "high": _finite(e.high), "lower_bound": _finite(e.lower), "bound": e.method}


def evaluation_json(result) -> dict[str, Any]:
    """What ``pwdsim evaluate --json`` prints."""
    ev = result.evaluation
    return {
        "log": result.log, "policy": result.candidate, "logging_policy": result.logging,
        "model": result.model, "sessions": ev.sessions, "turns": ev.turns, "delta": ev.delta,
        "pooled": ev.pooled, "headline": ev.headline,
        "estimates": [estimate_json(e) for e in ev.estimates.values()],
        "gain": estimate_json(ev.gain), "logged": estimate_json(ev.logged),
        "effective_sample_size": ev.ess, "certified": ev.certified, "verdict": ev.verdict(),
        "bootstrap": ev.bootstrap,
        "notes": list(result.notes),
    }


def improvement_view(result, out) -> Group:
    """What ``pwdsim improve`` prints."""
    imp = result.improvement
    kept = int(imp.bootstrapped.sum())
    parts: list[Any] = [Text(
        f"SPIBB from {result.baseline} on {result.log} (threshold {result.threshold}): "
        f"{kept} of {imp.bootstrapped.size} (observation, action) pairs seen too rarely keep "
        f"the baseline's probability. On the fitted model the new policy earns "
        f"{imp.model_value:.3f} a session against the baseline's {imp.model_baseline:.3f}.")]
    if result.evaluation is not None:
        ev = result.evaluation.evaluation
        conf = f"{100 * (1 - ev.delta):g}%"
        parts.append(estimates_table(ev, title="the new policy, evaluated on the same log"))
        parts.append(Text(f"Estimated gain {ev.gain.value:.3f} a session, {conf} lower bound "
                          f"{ev.gain.lower:.3f} ({ev.headline})."))
    parts += [Text(f"note: {n}") for n in result.notes]
    parts.append(Text(f"wrote {out}; check it with: pwdsim validate {out}"))
    return Group(*parts)


def improvement_json(result, out) -> dict[str, Any]:
    imp = result.improvement
    return {
        "log": result.log, "baseline": result.baseline, "threshold": result.threshold,
        "out": str(out), "bootstrapped_pairs": int(imp.bootstrapped.sum()),
        "pairs": int(imp.bootstrapped.size), "model_value": imp.model_value,
        "model_baseline": imp.model_baseline,
        "evaluation": None if result.evaluation is None else evaluation_json(result.evaluation),
        "notes": list(result.notes),
    }


def plan_view(plan) -> Group:
    """What ``pwdsim evaluate --plan`` prints."""
    conf = f"{100 * (1 - plan.delta):g}%"
    table = Table(box=box.HEAVY_HEAD, title=f"power: the share of {plan.studies} simulated "
                  f"studies whose {conf} lower bound certifies the gain")
    for name in ("sessions", "importance sampling", "doubly robust, right model"):
        table.add_column(name, justify="right")
    for n, p1, (l1, h1), p2, (l2, h2) in plan.rows:
        table.add_row(f"{n:,}", f"{p1:.0%} ({l1:.0%}-{h1:.0%})", f"{p2:.0%} ({l2:.0%}-{h2:.0%})")
    lines = [Text(f"{plan.candidate} against {plan.baseline} on {plan.profile}: the exact gain "
                  f"is {plan.gain:.3f} a session."), table]
    for (analysis, p), n in plan.needed.items():
        said = f"{n:,} sessions" if n else f"more than {plan.rows[-1][0]:,} sessions"
        lines.append(Text(f"{p:.0%} power with {analysis}: {said}."))
    return Group(*lines)


def plan_json(plan) -> dict[str, Any]:
    return {
        "candidate": plan.candidate, "baseline": plan.baseline, "profile": plan.profile,
        "gain": plan.gain, "delta": plan.delta, "studies": plan.studies,
        "sizes": [{"sessions": n, "power_is": p1, "power_is_interval": list(i1),
                   "power_dr": p2, "power_dr_interval": list(i2)}
                  for n, p1, i1, p2, i2 in plan.rows],
        "needed": [{"analysis": a, "power": p, "sessions": n}
                   for (a, p), n in plan.needed.items()],
    }
