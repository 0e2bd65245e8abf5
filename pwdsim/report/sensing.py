"""What sensors are worth, as a person reads it: ``pwdsim solve`` on a profile with sensors,
and ``pwdsim sensors``' accuracy curve (tables and ``--json`` documents; the figure is
``pwdsim.report.figures_sensing``)."""

from __future__ import annotations

import math
from typing import Any

from rich.console import Group
from rich.table import Table
from rich.text import Text


def _num(x: float | None) -> float | None:
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)


def _worth_json(w: Any) -> dict[str, Any]:
    document = {"value": w.value, "lower": w.lower, "upper": w.upper, "worth": w.worth,
                "worth_if_free": w.worth_if_free, "share_of_perfect": _num(w.share)}
    if w.reads:
        document["reads_per_session"] = dict(w.reads)
    return document


def worth_json(worth: Any) -> dict[str, Any]:
    """``{"none": V, "none_upper", "perfect": V, "sensors": {name: {"value", "lower",
    "upper", "worth", "worth_if_free", "share_of_perfect"[, "reads_per_session": {name:
    reads}]}}, "all": {...} | null}``: values are whole sessions' expected returns."""
    return {"none": worth.none, "none_upper": worth.none_upper, "perfect": worth.perfect,
            "sensors": {name: _worth_json(w) for name, w in worth.sensors.items()},
            "all": None if worth.all is None else {"sensors": list(worth.all.names),
                                                    **_worth_json(worth.all)}}


def worth_view(profile: Any, worth: Any) -> Group:
    """A row per sensor alone and for all together: the optimum with it (its costs paid),
    its certified interval, its worth before and after its cost, the share of the perfect
    sensing gap it closes, and the reads a session of each on-request sensor."""
    table = Table(title=f"{profile.name}: what each sensor is worth", title_justify="left")
    for column in ("with", "value", "interval", "worth", "worth if free", "share of perfect",
                   "reads a session"):
        table.add_column(column, justify="left" if column == "with" else "right")
    rows = list(worth.sensors.values()) + ([worth.all] if worth.all is not None else [])
    for w in rows:
        share = "" if math.isnan(w.share) else f"{100 * w.share:.0f}%"
        reads = ", ".join(f"{name} {r:.2f}" for name, r in w.reads.items())
        label = " + ".join(w.names) if w is not worth.all else "all: " + " + ".join(w.names)
        table.add_row(label, f"{w.value:.3f}", f"[{w.lower:.4f}, {w.upper:.4f}]",
                      f"{w.worth:+.3f}", f"{w.worth_if_free:+.3f}", share, reads)
    caption = ("a session's expected return, exact (the value of the policy behind the lower "
               f"bound); no sensor (hidden) {worth.none:.3f}; perfect sensing (oracle) "
               f"{worth.perfect:.3f}; worth = value - hidden (its costs paid); share = worth / "
               f"(oracle - hidden); reads: of the on-request sensors, by the policy behind the "
               "lower bound")
    return Group(table, Text(caption))


def curve_json(curve: Any) -> dict[str, Any]:
    """``{"none", "perfect", "cost", "turns", "points": [{"accuracy", "every_turn":
    {"value", "lower", "upper"}, "on_request": {"value", "lower", "upper",
    "reads_per_session"}, "break_even_cost"}], "accuracy_needed": {"every-turn": {"0.5",
    "0.9"}, "on-request": {...}}}``."""
    return {
        "none": curve.none, "perfect": curve.perfect, "cost": curve.cost, "turns": curve.turns,
        "points": [{"accuracy": p.accuracy,
                    "every_turn": {"value": p.every[0], "lower": p.every[0],
                                   "upper": p.every[1]},
                    "on_request": {"value": p.on_request[0], "lower": p.on_request[0],
                                   "upper": p.on_request[1], "reads_per_session": p.reads},
                    "break_even_cost": p.break_even} for p in curve.points],
        "accuracy_needed": {kind: {str(share): a for share, a in shares.items()}
                            for kind, shares in curve.needed.items()},
    }


def curve_view(profile: Any, curve: Any) -> Group:
    """The curve as a table (a row per accuracy), and the accuracy needed in words."""
    table = Table(title=f"{profile.name}: a sensor right with probability a (wrong readings "
                  f"shared evenly), {curve.turns} turns, {curve.cost:g} a reading",
                  title_justify="left")
    for column in ("accuracy", "every turn", "worth", "on request", "worth", "reads a session",
                   "every-turn break-even cost"):
        table.add_column(column, justify="right")
    for p in curve.points:
        table.add_row(f"{p.accuracy:.3f}", f"{p.every[0]:.3f}", f"{p.every[0] - curve.none:+.3f}",
                      f"{p.on_request[0]:.3f}", f"{p.on_request[0] - curve.none:+.3f}",
                      f"{p.reads:.2f}", f"{p.break_even:.4f}")
    gap = curve.perfect - curve.none
    lines = [f"no sensor (hidden) {curve.none:.3f}; perfect sensing (oracle) "
             f"{curve.perfect:.3f}: the value of perfect sensing is {gap:.3f} a session"]
    for kind, words in (("every-turn", "read at every turn"), ("on-request", "read on request")):
        for share, a in curve.needed[kind].items():
            text = "not reached on this curve" if a is None else f"accuracy {a:.3f}"
            lines.append(f"  {words}, {100 * share:.0f}% of it ({curve.none + share * gap:.3f}):"
                         f" {text}")
    lines.append("break-even cost: an every-turn sensor of that accuracy pays while a reading "
                 "costs less (its worth if free / the turns)")
    return Group(table, Text("\n".join(lines)))
