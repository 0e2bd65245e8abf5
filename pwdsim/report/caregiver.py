"""Renderables and JSON for the safety limits: the constrained optima, the price of the limit
in plain words, and the care home's rule beside them.

Pure functions over ``pwdsim.sim.exact.safety.SafetyReferences``.
"""

from __future__ import annotations

from typing import Any

from rich.console import Group
from rich.table import Table
from rich.text import Text

from pwdsim.report.notation import label

_WORDS = {"low_turns": "low turns", "calls": "calls"}


def _times(calls: float) -> str:
    """A number of calls a session in words: 'about once', 'about 2.7 times'."""
    if calls < 0.05:
        return "almost never"
    if 0.75 <= calls < 1.25:
        return "about once"
    return f"about {calls:.1f} times"


def price_words(profile: Any, refs: Any) -> str:
    """The price of the limit in plain words, for the robot that cannot see engagement (and
    for one that can)."""
    limits = " and ".join(f"at most {v:g} {_WORDS[k]}" for k, v in refs.limits.items())
    oracle = refs.oracle
    seeing = (f"a robot that sees engagement pays {refs.free_visible.value - oracle.value:.2f} "
              f"points ({refs.free_visible.value:.3f} to {oracle.value:.3f})")
    if refs.caregiver:
        seeing += f" and calls {_times(oracle.expected['calls'])} a session"
    hidden = refs.hidden
    if not hidden.feasible:
        lo, hi = hidden.least
        certain = hidden.upper is None
        return (f"keeping {profile.name} to {limits} a session: {seeing}; the robot that cannot "
                f"see engagement {'cannot' if certain else 'was not found to'} keep it: its "
                f"least expected low turns are {'' if certain else 'between '}{lo:.3f}"
                f"{'' if certain else f' and {hi:.3f}'}, against {refs.least_visible:.3f} "
                "with engagement visible")
    price = refs.free_interval[0] - hidden.lower
    calls = (f": it calls the caregiver {_times(hidden.counts['calls'])} a session"
             if refs.caregiver else "")
    return (f"keeping {profile.name} to {limits} a session costs the robot that cannot see "
            f"engagement {price:.2f} points ({refs.free_interval[0]:.3f} to {hidden.lower:.3f})"
            f"{calls}; {seeing}")


def sensed_words(profile: Any, refs: Any) -> str:
    """What the sensors save under the limit, in plain words: the limit's price and the calls
    of the robot that reads them, against the robot without them."""
    sensed = refs.sensed
    names = "the " + " + ".join(sensed.names)
    hidden, blind = sensed.hidden, refs.hidden
    if not hidden.feasible:
        lo, hi = hidden.least
        certain = hidden.upper is None
        return (f"with {names}, the robot that cannot see engagement "
                f"{'cannot' if certain else 'was not found to'} keep the limit either: its "
                f"least expected low turns are {'' if certain else 'between '}{lo:.3f}"
                f"{'' if certain else f' and {hi:.3f}'}")
    free = sensed.free_interval[0]
    price = free - hidden.lower
    words = (f"with {names}, the robot that cannot see engagement earns {hidden.lower:.3f} "
             f"under the limit; the limit costs it {price:.2f} points ({free:.3f} to "
             f"{hidden.lower:.3f})")
    if blind.feasible:
        blind_price = refs.free_interval[0] - blind.lower
        words += (f" instead of {blind_price:.2f}: {names} saves {blind_price - price:.2f} "
                  f"points of the limit's price, and is worth {hidden.lower - blind.lower:.2f} "
                  f"under the limit against {free - refs.free_interval[0]:.2f} without it")
    elif blind.upper is None:
        words += f": a limit no robot without {names} can keep"
    else:
        words += f"; no robot without {names} was found to keep it"
    if refs.caregiver:
        calls = hidden.counts["calls"]
        words += f"; it calls the caregiver {_times(calls)} a session"
        if blind.feasible:
            change = blind.counts["calls"] - calls
            words += (f", {abs(change):.2f} {'fewer' if change >= 0 else 'more'} than without "
                      f"{names} ({blind.counts['calls']:.3f})")
    return words


def limit_words(profile: Any, limits: dict[str, float]) -> str:
    """The limits as a nurse says them: 'at low engagement for at most 3 turns a session'
    (the profile's last level is the lowest), 'and calls the caregiver at most 2 times'."""
    lowest = profile.levels[-1]
    parts = []
    if "low_turns" in limits:
        turns = limits["low_turns"]
        parts.append(f"at {lowest} engagement for at most {turns:g} turn"
                     f"{'' if turns == 1 else 's'} a session")
    if "calls" in limits:
        parts.append(f"calling the caregiver at most {limits['calls']:g} times a session")
    return " and ".join(parts)


def safety_plain(profile: Any, refs: Any) -> str:
    """The price of the safety limit in plain words, for the care team: what keeping the
    person within it costs the robot that cannot see engagement (the robot that runs), and how
    often it then calls the caregiver; then the same for a robot that sees engagement. Every
    number is read from ``refs`` (``pwdsim.sim.exact.safety.SafetyReferences``)."""
    limit = limit_words(profile, refs.limits)
    hidden, oracle = refs.hidden, refs.oracle
    seeing_price = refs.free_visible.value - oracle.value
    seeing = f"a robot that could see engagement would pay {seeing_price:.1f} points"
    if refs.caregiver:
        seeing += f" and call {_times(oracle.expected['calls'])} a session"
    if not hidden.feasible:
        lo, hi = hidden.least
        least = f"{lo:.1f}" if hidden.upper is None else f"between {lo:.1f} and {hi:.1f}"
        return (f"The robot cannot keep {profile.name} {limit}: without seeing engagement, its "
                f"fewest turns at {profile.levels[-1]} engagement are {least} a session; "
                f"{seeing}.")
    price = refs.free_interval[0] - hidden.lower
    calls = (f"; the robot calls the caregiver {_times(hidden.counts['calls'])} a session"
             if refs.caregiver else "")
    words = (f"Keeping {profile.name} {limit} costs {price:.1f} points a session (the robot "
             f"earns {hidden.lower:.1f} instead of {refs.free_interval[0]:.1f}){calls}. For "
             f"comparison, {seeing}.")
    sensed = refs.sensed
    if sensed is not None and sensed.hidden.feasible:
        free = sensed.free_interval[0]
        words += (f" With the {' + '.join(sensed.names)}, it costs "
                  f"{free - sensed.hidden.lower:.1f} points (the robot earns "
                  f"{sensed.hidden.lower:.1f} instead of {free:.1f})"
                  + (f" and calls {_times(sensed.hidden.counts['calls'])} a session"
                     if refs.caregiver else "") + ".")
    return words


def _mixed(refs: Any, session: Any) -> list[str]:
    """Where the visible plan randomises: 'turn 13, medium: [1.0, M] 62%, call 38%'."""
    policy = refs.oracle.policy
    out = []
    for t, e in refs.oracle.randomised:
        shares = ", ".join(f"{label(session.actions[a])} {p:.0%}"
                           for a, p in enumerate(policy[t, e]) if p > 1e-9)
        out.append(f"turn {t + 1}, {session.levels[e]}: {shares}")
    return out


def caregiver_tables(profile: Any) -> list[Table]:
    """The caregiver and the limits as a person reads them (``pwdsim show``): the call's cost
    and chance, the next engagement after a visit and after a call nobody answered; the
    limits."""
    tables = []
    caregiver, levels = profile.caregiver, profile.levels
    if caregiver is not None:
        table = Table(title=f"calling the caregiver: costs {caregiver.cost:g} points, the "
                      f"caregiver comes {caregiver.comes:g} of the time; next engagement",
                      title_justify="left")
        table.add_column("after")
        for level in levels:
            table.add_column(level, justify="right")
        table.add_row("a visit", *(f"{p:g}" for p in caregiver.after.vector(levels)))
        if caregiver.otherwise is not None:
            table.add_row("a call nobody answered",
                          *(f"{p:g}" for p in caregiver.otherwise.vector(levels)))
        else:
            table.caption = "a call nobody answered: as after no follow-up at that level"
            table.caption_justify = "left"
        tables.append(table)
    safety = profile.safety
    if safety is not None:
        table = Table(title="safety limits, in expectation per session", title_justify="left")
        table.add_column("limit")
        table.add_column("at most", justify="right")
        table.add_row(f"turns at {levels[-1]} engagement", f"{safety.low_turns:g}")
        if safety.calls is not None:
            table.add_row("caregiver calls", f"{safety.calls:g}")
        tables.append(table)
    return tables


def safety_view(profile: Any, session: Any, refs: Any) -> Group:
    """The constrained optima and the rules, as text and a table."""
    oracle, hidden = refs.oracle, refs.hidden
    limits = ", ".join(f"{_WORDS[k]} <= {v:g}" for k, v in refs.limits.items())
    lines = [
        f"safety limits, in expectation per session: {limits}",
        f"  oracle (sees engagement), constrained   {oracle.value:8.3f}  low turns "
        f"{oracle.expected['low_turns']:.3f}, calls {oracle.expected['calls']:.3f}; "
        + ", ".join(f"multiplier of {_WORDS[k]} {m:.3f}" for k, m in oracle.multipliers.items()),
        f"          its least possible low turns {refs.least_visible:.3f}; it randomises at "
        + ("; ".join(_mixed(refs, session)) or "no state"),
    ]
    sensed = refs.sensed
    if hidden.feasible:
        lines += _hidden_lines("hidden (sees outcomes" + (", no sensor" if sensed else "") + ")",
                               hidden)
    if sensed is not None and sensed.hidden.feasible:
        lines += _hidden_lines(f"with {' + '.join(sensed.names)} (sees outcomes and readings)",
                               sensed.hidden)
    free = refs.free_hidden
    lines += [
        f"  without the limits: oracle {refs.free_visible.value:.3f} (low turns "
        f"{refs.free_visible.expected['low_turns']:.3f}), hidden {refs.free_interval[0]:.3f} "
        f"(low turns {free.counts['low_turns']:.3f}, calls {free.counts['calls']:.3f})"
        + ("" if sensed is None else
           f", with {' + '.join(sensed.names)} {sensed.free_interval[0]:.3f} (low turns "
           f"{sensed.free.counts['low_turns']:.3f}, calls {sensed.free.counts['calls']:.3f})"),
        price_words(profile, refs),
    ]
    if sensed is not None:
        lines.append(sensed_words(profile, refs))
    parts: list[Any] = [Text("\n".join(lines))]
    if refs.rules:
        table = Table(title="the care home's rule: call the caregiver after k unanswered "
                      "follow-ups in a row, against the optimum at the rule's low turns",
                      title_justify="left")
        for column in ("k", "value", "low", "calls", "blind", "calls", "seeing", "calls",
                       "fewest"):
            table.add_column(column, justify="right")
        table.caption = ("value, low turns and calls of the rule; blind: the constrained optimum "
                         "with engagement hidden at the rule's low turns, and its calls; seeing: "
                         "with engagement visible; fewest: the fewest calls a robot that sees "
                         "engagement needs to keep the rule's low turns")
        table.caption_justify = "left"
        for c in refs.rules:
            table.add_row(str(c.rule.k), f"{c.rule.value:.3f}", f"{c.rule.low_turns:.3f}",
                          f"{c.rule.calls:.3f}", f"{c.hidden.lower:.3f}",
                          f"{c.hidden.counts['calls']:.3f}", f"{c.visible.value:.3f}",
                          f"{c.visible.expected['calls']:.3f}", f"{c.fewest_calls:.3f}")
        parts.append(table)
    return Group(*parts)


def _hidden_lines(who: str, hidden: Any) -> list[str]:
    reads = "".join(f", {name} read {r:.2f} times" for name, r in hidden.reads.items())
    return [
        (f"  {who}, constrained" + " ").ljust(42) + f"{hidden.lower:8.3f}  in "
        f"[{hidden.lower:.4f}, {hidden.upper:.4f}] (gap {hidden.gap / abs(hidden.upper):.3%}); "
        f"low turns {hidden.counts['low_turns']:.3f}, calls {hidden.counts['calls']:.3f}{reads}",
        "          a mixture of " + str(int((hidden.mixture > 1e-9).sum())) + " plans drawn "
        "once a session; the bound's multiplier: " + ", ".join(
            f"{_WORDS[k]} {m:.3f}" for k, m in hidden.multipliers.items()),
    ]


def _hidden_json(hidden: Any) -> dict[str, Any]:
    """The certified interval of a ``HiddenConstrained`` as JSON."""
    document: dict[str, Any] = {
        "value": hidden.lower, "lower": hidden.lower, "upper": hidden.upper,
        "gap": None if hidden.lower is None else hidden.gap,
        "feasible": hidden.feasible,
        "multiplier": hidden.multipliers.get("low_turns"), "multipliers": hidden.multipliers}
    if hidden.feasible:
        document |= {"low_turns": hidden.counts["low_turns"], "calls": hidden.counts["calls"],
                     "mixture": [{"weight": float(w), "value": p.value, **p.counts,
                                  **({"reads_per_session": dict(p.reads)} if p.reads else {})}
                                 for w, p in zip(hidden.mixture, hidden.plans, strict=True)
                                 if w > 1e-9]}
        if hidden.reads:
            document["reads_per_session"] = dict(hidden.reads)
    else:
        document["least_low_turns"] = list(hidden.least)
    return document


def _sensed_json(refs: Any) -> dict[str, Any]:
    """``"with_sensors"``: the constrained optimum with the profile's sensors, its optimum
    without the limits, the limit's price, and what the sensors save against the robot
    without them (``"saves"``: points of the price and calls a session; null where either
    robot keeps no limit)."""
    sensed, blind = refs.sensed, refs.hidden
    hidden = sensed.hidden
    price = None if hidden.lower is None else sensed.free_interval[0] - hidden.lower
    blind_price = None if blind.lower is None else refs.free_interval[0] - blind.lower
    both = price is not None and blind_price is not None
    return {"sensors": list(sensed.names), **_hidden_json(hidden),
            "unconstrained": {"value": sensed.free_interval[0],
                              "lower": sensed.free_interval[0],
                              "upper": sensed.free_interval[1], **sensed.free.counts,
                              **({"reads_per_session": dict(sensed.free.reads)}
                                 if sensed.free.reads else {})},
            "price": price,
            "saves": {"price": blind_price - price if both else None,
                      "calls": (blind.counts["calls"] - hidden.counts["calls"]) if both
                      else None}}


def safety_json(session: Any, refs: Any) -> dict[str, Any]:
    """``{"limit", "oracle": {"value", "low_turns", "calls", "multiplier", "multipliers",
    "least_low_turns", "randomised"}, "hidden": {"value", "lower", "upper", "gap",
    "low_turns", "calls", "multiplier", "multipliers", "feasible", ...}, "unconstrained":
    {"oracle", "hidden"}, "price", "rules"}``, and ``"with_sensors"`` (``_sensed_json``) on a
    profile with sensors; values are a session's expected return, counts a session's expected
    numbers."""
    oracle, hidden = refs.oracle, refs.hidden
    randomised = [
        {"turn": t + 1, "engagement": session.levels[e], "actions": [
            {"action": label(session.actions[a]), "probability": float(p)}
            for a, p in enumerate(oracle.policy[t, e]) if p > 1e-9]}
        for t, e in oracle.randomised]
    hidden_doc = _hidden_json(hidden)
    free = refs.free_hidden
    document = {
        "limit": refs.limits,
        "oracle": {"value": oracle.value, "low_turns": oracle.expected["low_turns"],
                   "calls": oracle.expected["calls"],
                   "multiplier": oracle.multipliers.get("low_turns"),
                   "multipliers": oracle.multipliers, "least_low_turns": refs.least_visible,
                   "randomised": randomised},
        "hidden": hidden_doc,
        "unconstrained": {
            "oracle": {"value": refs.free_visible.value, **refs.free_visible.expected},
            "hidden": {"value": refs.free_interval[0], "lower": refs.free_interval[0],
                       "upper": refs.free_interval[1], **free.counts}},
        "price": {"oracle": refs.free_visible.value - oracle.value,
                  "hidden": (None if hidden.lower is None
                             else refs.free_interval[0] - hidden.lower)},
        "rules": [{"k": c.rule.k, "value": c.rule.value, "low_turns": c.rule.low_turns,
                   "calls": c.rule.calls,
                   "hidden_optimum": {"value": c.hidden.lower, "upper": c.hidden.upper,
                                      "calls": c.hidden.counts.get("calls")},
                   "oracle_optimum": {"value": c.visible.value,
                                      "calls": c.visible.expected["calls"]},
                   "fewest_calls_visible": c.fewest_calls} for c in refs.rules],
    }
    if refs.sensed is not None:
        document["with_sensors"] = _sensed_json(refs)
    return document
