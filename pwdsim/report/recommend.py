"""What ``pwdsim recommend`` prints: the advice in plain words, a table per level, and JSON.

Pure functions: nothing prints. The numbers come from ``pwdsim.data.recommend``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from rich.console import Group
from rich.table import Table
from rich.text import Text

_WORDS = {"easy": "an easy", "moderate": "a moderate", "difficult": "a difficult"}


def _how_often(rate: float) -> str:
    """``after every answer``, ``after 7 answers in 10``, ``after 45% of answers``."""
    if rate >= 1:
        return "after every answer"
    tenths = rate * 10
    if abs(tenths - round(tenths)) < 1e-9:
        return f"after {round(tenths)} answer{'s' if round(tenths) != 1 else ''} in 10"
    return f"after {rate:.0%} of answers"


def _share(share: float) -> str:
    if share >= 1:
        return "100%"
    return f"{share:.1%}" if share >= 0.995 or share < 0.01 else f"{share:.0%}"


def action_words(action: tuple[float, str]) -> str:
    """``(1.0, 'difficult')`` -> ``Ask a difficult question after every answer.``: a policy
    as a caregiver is told it."""
    from pwdsim.vocab import CALL_ACTION

    if tuple(action) == CALL_ACTION:
        return "Call the caregiver instead of a follow-up question."
    rate, difficulty = action
    if rate <= 0:
        return "Ask no follow-up question."
    return f"Ask {_WORDS[difficulty]} question {_how_often(rate)}."


def advice(verdict: Any) -> str:
    """The recommendation at one level in plain words, as a caregiver is told it."""
    rate, difficulty = verdict.actions[verdict.best]
    best = verdict.share[verdict.best]
    sentence = action_words((rate, difficulty))
    if verdict.runner_up is None:
        return sentence + " This is best in every profile these numbers allow."
    other_rate, other = verdict.actions[verdict.runner_up]
    if other_rate == rate:
        otherwise, chosen = f"{_WORDS[other]} one", difficulty
    else:
        otherwise = f"asking {_WORDS[other]} question {_how_often(other_rate)}"
        chosen = verdict.labels[verdict.best]
    cost = (f"otherwise {otherwise} is best, and choosing {chosen} then costs "
            f"{verdict.cost:.2f} points per question.")
    if verdict.settled:
        return f"{sentence} This is best in {_share(best)} of the profiles these numbers allow; {cost}"
    asking = f"asking {_WORDS[difficulty]} question {_how_often(rate)}"
    text = (f"Not settled: {asking} is best in only {_share(best)} of the profiles these "
            f"numbers allow (below the {_share(verdict.threshold)} asked for); {cost}")
    return text + " " + _what_settles(verdict)


def _what_settles(verdict: Any) -> str:
    top = [s for s in verdict.sensitivity[:3]]
    parts = []
    if top:
        first, value, share = top[0]
        known = (f"knowing it exactly is worth {value:.4f} points per question" if value > 0 else
                 f"it explains {share:.0%} of the uncertainty in the margin between the two")
        from pwdsim.report.notation import number_phrase

        first = number_phrase(first)
        rest = ", then ".join(number_phrase(name) for name, *_ in top[1:])
        parts.append(f"The number that matters most is {first} ({known})"
                     + (f"; then {rest}." if rest else "."))
    if verdict.more_data:
        if verdict.settles_at is not None:
            sessions = ("" if verdict.settles_at_sessions is None else
                        f" (about {verdict.settles_at_sessions:,} more sessions like the log's)")
            parts.append(f"About {verdict.settles_at:,} more observed responses{sessions}, spread "
                         "over the cells as the log's are, would settle it (in at least half of "
                         "the futures the counts allow).")
        else:
            most = verdict.more_data[-1][1]
            parts.append(f"Even {most:,} more observed responses in the log's mix would not "
                         "settle it in half the futures the counts allow: observe the cells "
                         "named above instead.")
    return " ".join(parts)


def recommendation_view(rec: Any) -> Group:
    """Per level: the advice, then a table of the actions optimal in any draw."""
    parts: list[Any] = [Text(f"{rec.profile.name}: {len(rec.draws.tables):,} profiles drawn "
                             f"({rec.draws.sampler}; seed {rec.seed})")]
    for verdict in rec.verdicts:
        table = Table(title=f"{verdict.engagement} engagement", title_justify="left")
        table.add_column("action")
        table.add_column("best in", justify="right")
        table.add_column("expected regret", justify="right")
        shown = [a for a in range(len(verdict.labels)) if verdict.share[a] > 0 or a == verdict.best]
        for a in sorted(shown, key=lambda a: -verdict.share[a]):
            table.add_row(verdict.labels[a], _share(float(verdict.share[a])),
                          f"{verdict.regret[a]:.4f}")
        parts += [table, Text(advice(verdict)), Text("")]
    return Group(*parts)


def recommendation_json(rec: Any) -> dict[str, Any]:
    """``{"profile", "draws", "source", "sampler", "acceptance", "seed", "levels": [...]}``."""
    levels = []
    for v in rec.verdicts:
        levels.append({
            "engagement": v.engagement,
            "recommended": v.labels[v.best],
            "settled": v.settled,
            "threshold": v.threshold,
            "advice": advice(v),
            "actions": [{"action": v.labels[a], "share_optimal": float(v.share[a]),
                         # the share's Monte Carlo standard error, sqrt(p (1 - p) / N)
                         "share_se": float(np.sqrt(v.share[a] * (1 - v.share[a]) / v.draws)),
                         "expected_regret": float(v.regret[a])} for a in range(len(v.labels))],
            "runner_up": v.labels[v.runner_up] if v.runner_up is not None else None,
            "cost_when_not_best": v.cost,
            "evpi": v.evpi,
            "sensitivity": [{"number": name, "evppi": value, "margin_variance_share": share}
                            for name, value, share in v.sensitivity],
            "more_data": [{"factor": f, "responses": n, "share_settled": s, "left_out": k}
                          for f, n, s, k in v.more_data],
            "settles_at": v.settles_at,
            "settles_at_sessions": v.settles_at_sessions,
        })
    return {"profile": rec.profile.name, "draws": len(rec.draws.tables),
            "source": rec.draws.source, "sampler": rec.draws.sampler,
            "acceptance": rec.draws.acceptance, "seed": rec.seed, "observed": rec.observed,
            "levels": levels}


# ---- sessions ---------------------------------------------------------------------------------

_AFTER_WORDS = {"Q": "first question of a session", "NF": "after no follow-up question",
                "RR": "after a relevant answer", "IR": "after an irrelevant answer",
                "NR": "after no response", "CG": "after the caregiver's visit"}


def _ranked(counter: Any, draws: int) -> list[tuple[int, float]]:
    return sorted(((a, n / draws) for a, n in counter.items()), key=lambda x: (-x[1], x[0]))


def session_recommendation_json(rec: Any) -> dict[str, Any]:
    """``{"profile", "draws", "source", "sampler", "dynamics_sampler", "seed",
    "first_question": {level: [...]}, "rule_after": {observation: [...]}, "rules": [...],
    "oracle_value_mean", "memoryless_value_mean", "oracle_minus_last_outcome_mean", "hidden",
    "safety"}``; each list of ``{"action"|"policy", "share"}``, most common first. Without a
    last-outcome rule (a caregiver) its fields are empty or null; ``hidden`` (null without any
    hidden solve): ``{"draws", "first_question": [...], "lower_mean", "upper_mean",
    "sensing_mean", "lower", "upper"}``; ``safety`` (null without a limit): ``{"limits",
    "draws_kept", "infeasible", "first_question", "value_mean", "low_turns_mean",
    "calls_mean", "price_mean", "price_min", "price_max", "as_written"}``, ``as_written`` the
    safety references of the profile as written (``pwdsim solve --json``'s ``safety``) or
    ``{"refused": why}``."""
    from pwdsim.report.notation import label

    n = rec.draws
    names = [label(a) for a in rec.actions]
    memoryless = rec.memoryless_values
    hidden = None
    if rec.hidden is not None:
        h = rec.hidden
        hidden = {"draws": rec.hidden_draws,
                  "first_question": [{"action": names[a], "share": s}
                                     for a, s in _ranked(h["first"], rec.hidden_draws)],
                  "lower_mean": float(h["lower"].mean()), "upper_mean": float(h["upper"].mean()),
                  "sensing_mean": float(h["sensing"].mean()),
                  "lower": float(h["lower"][0]), "upper": float(h["upper"][0])}
        if rec.exact:  # one solve: the profile's own certified interval
            hidden["first_question_exact"] = hidden["first_question"][0]["action"]
    safety = None
    if rec.safety is not None:
        sd = rec.safety
        kept = len(sd.values)

        def mean(x: np.ndarray) -> float | None:
            return float(x.mean()) if len(x) else None

        as_written: dict[str, Any] = {"refused": sd.point_refused}
        if sd.point is not None:
            from pwdsim.report.caregiver import safety_json

            as_written = safety_json(sd.point_session, sd.point)
        safety = {"limits": sd.limits, "draws_kept": kept, "infeasible": sd.infeasible,
                  "first_question": {lvl: [{"action": names[a], "share": s}
                                           for a, s in _ranked(c, max(kept, 1))]
                                     for lvl, c in sd.first.items()},
                  "value_mean": mean(sd.values), "low_turns_mean": mean(sd.low_turns),
                  "calls_mean": mean(sd.calls), "price_mean": mean(sd.price),
                  "price_min": float(sd.price.min()) if kept else None,
                  "price_max": float(sd.price.max()) if kept else None,
                  "as_written": as_written}
    return {
        "profile": rec.profile.name, "draws": n, "source": rec.source, "sampler": rec.sampler,
        "dynamics_sampler": rec.dynamics_sampler or None, "seed": rec.seed,
        "first_question": {lvl: [{"action": names[a], "share": s} for a, s in _ranked(c, n)]
                           for lvl, c in rec.first.items()},
        "rule_after": {o: [{"action": names[a], "share": s} for a, s in _ranked(c, n)]
                       for o, c in rec.rule_after.items()},
        "rules": [{"policy": {o: names[a] for o, a in zip(rec.observations, p, strict=True)},
                   "share": s} for p, s in _ranked(rec.rules, n)],
        "oracle_value_mean": float(rec.oracle_values.mean()),
        "memoryless_value_mean": float(memoryless.mean()) if len(memoryless) else None,
        "oracle_minus_last_outcome_mean": (float((rec.oracle_values - memoryless).mean())
                                           if len(memoryless) else None),
        "hidden": hidden,
        "safety": safety,
    }


def session_recommendation_view(rec: Any, threshold: float = 0.9) -> Group:
    """``session_recommendation_lines`` as rich text, for the terminal."""
    return Group(*(Text(line) for line in session_recommendation_lines(rec, threshold)))


def session_recommendation_lines(rec: Any, threshold: float = 0.9) -> list[str]:
    """The session advice in plain words: the first question per start level (the oracle's)
    and the rule after each outcome (the best last-outcome robot's), each with its share of
    the draws and whether it is settled (best in at least ``threshold`` of them); the hidden
    optimum's first question and the value of sensing; with a safety limit, its price."""
    from pwdsim.report.notation import label

    n = rec.draws

    def line(counter: Any, draws: int = n) -> str:
        ranked = _ranked(counter, draws)
        (a, share), rest = ranked[0], ranked[1:]
        word = "settled" if share >= threshold else "not settled"
        text = (f"{action_words(rec.actions[a])[:-1]} ({label(rec.actions[a])}): best in "
                f"{_share(share)} of the draws, {word}")
        if rest:
            text += "; otherwise " + ", ".join(f"{label(rec.actions[b])} ({_share(s)})"
                                              for b, s in rest[:3])
        return text + "."

    drawn = ("its numbers are exact, so every draw is the profile itself" if rec.exact
             else f"{n:,} profiles drawn ({_drawn_words(rec)}; seed {rec.seed})")
    rows = ("" if rec.dynamics_sampler or rec.exact else " The changes of engagement (the "
            "dynamics rows) are taken as written.")
    robots = ("the robot that sees engagement (the oracle), and that robot kept to the safety "
              "limit" if rec.caregiver or rec.safety is not None else
              "the robot that sees engagement (the oracle) and the best robot that acts on "
              "the last outcome alone")
    parts = [
        f"{rec.profile.name}: sessions of {rec.profile.dynamics.turns} turns; {drawn}, each "
        f"solved exactly: {robots}.{rows}",
        "The first question of a session, engagement seen:"]
    for level, counter in rec.first.items():
        parts.append(f"  at {level} engagement: {line(counter)}")
    if rec.rules:
        parts += _rule_lines(rec, line)
    elif rec.caregiver:
        parts.append("The best robot that acts on the last outcome alone is not computed with a "
                     "caregiver (13^6 rules to compare, seconds a draw); pwdsim solve compares "
                     "the care home's calling rules.")
    if rec.hidden is not None:
        h = rec.hidden
        (a, share), *_ = _ranked(h["first"], rec.hidden_draws)
        width = float((h["upper"] - h["lower"]).max())
        over = ("" if rec.exact or rec.hidden_draws == n else
                f" (solved on the first {rec.hidden_draws} draws only: each takes about half "
                "a second)")
        share_words = "" if rec.exact else f" in {_share(share)} of them"
        parts.append(
            f"Without seeing engagement, the best robot (exact, within {width:.1e} points)"
            f"{over} starts with: {action_words(rec.actions[a])[:-1]} "
            f"({label(rec.actions[a])}){share_words}; seeing engagement is worth "
            f"{h['sensing'].mean():.3f} points per session against it (the value of sensing).")
    if len(rec.memoryless_values):
        more = float((rec.oracle_values - rec.memoryless_values).mean())
        parts.append(f"Seeing engagement earns {more:.3f} points per session more than acting "
                     "on the last outcome, on average over the draws (the oracle's "
                     f"{rec.oracle_values.mean():.3f} against "
                     f"{rec.memoryless_values.mean():.3f}).")
    if rec.safety is not None:
        parts += safety_lines(rec, line)
    return parts


def _drawn_words(rec: Any) -> str:
    """How the draws were made, responses and dynamics rows."""
    words = [] if rec.source == "point" else [f"responses: {rec.sampler}"]
    if rec.dynamics_sampler:
        words.append(f"changes of engagement: {rec.dynamics_sampler}")
    return "; ".join(words) or rec.sampler


def _rule_lines(rec: Any, line: Any) -> list[str]:
    from pwdsim.report.notation import label

    n = rec.draws
    parts = ["The robot that acts on the last outcome alone:"]
    for o in rec.observations:
        if o == "NF" and all(rec.actions[a][0] >= 1 for p in rec.rules for a, q in
                             zip(p, rec.observations, strict=True) if q != "NF"):
            # no follow-up is skipped when one is asked after every answer: never observed
            parts.append(f"  {_AFTER_WORDS[o]}: never happens, since the robot asks a "
                         "follow-up after every answer (any rule will do).")
            continue
        parts.append(f"  {_AFTER_WORDS[o]}: {line(rec.rule_after[o])}")
    (policy, share), *_ = _ranked(rec.rules, n)
    whole = ", ".join(f"{_AFTER_WORDS[o].replace('first question of a session', 'first')} "
                      f"{label(rec.actions[a])}" for o, a in zip(rec.observations, policy,
                                                                  strict=True))
    parts.append(f"Its whole rule ({whole}) is the best in {_share(share)} of the draws.")
    return parts


def safety_lines(rec: Any, line: Any) -> list[str]:
    """The safety limit over the draws, and its price on the profile as written in plain words
    (``pwdsim.report.caregiver.safety_plain`` of the library's safety references)."""
    from pwdsim.report.caregiver import limit_words, safety_plain

    sd = rec.safety
    kept = len(sd.values)
    limit = limit_words(rec.profile, sd.limits)
    parts = []
    if sd.point is not None:
        words = safety_plain(rec.profile, sd.point)
        if not rec.exact:
            words = ("For the numbers as written (the middle of their ranges): "
                     + words[0].lower() + words[1:])
        parts.append(words)
    else:
        parts.append(f"No robot keeps {limit} for the numbers as written: {sd.point_refused}")
    if rec.exact:
        return parts
    if kept:
        parts.append(f"Keeping {rec.profile.name} {limit}, the robot that sees engagement, over "
                     "the draws:")
        for level, counter in sd.first.items():
            parts.append(f"  first question at {level} engagement: {line(counter, kept)}")
        spread = (f"{sd.price.mean():.2f} points a session on average (from {sd.price.min():.2f} "
                  f"to {sd.price.max():.2f})")
        calls = (f"; it calls the caregiver {sd.calls.mean():.1f} times a session on average"
                 if rec.caregiver else "")
        parts.append(f"  the limit costs it {spread}{calls}.")
    if sd.infeasible:
        parts.append(f"In {sd.infeasible} of the {rec.draws} draws no robot keeps {limit}, even "
                     "seeing engagement: the limit is out of reach for those numbers.")
    return parts


def session_plan_lines(rec: Any) -> list[str]:
    """The session plan for the care team in a few sentences: the first question at each
    start level (the robot that sees engagement), what the robot that cannot see it starts
    with and what seeing is worth, and the price of the safety limit (``safety_plain``)."""
    from pwdsim.report.caregiver import safety_plain

    n = rec.draws
    out = []
    starts = []
    for level, counter in rec.first.items():
        (a, share), *_ = _ranked(counter, n)
        sure = "" if rec.exact else f", best in {_share(share)} of the profiles the numbers allow"
        starts.append(f"at {level} engagement: {action_words(rec.actions[a])[:-1].lower()}{sure}")
    out.append(f"Sessions of {rec.profile.dynamics.turns} turns. With engagement seen, the first "
               "question: " + "; ".join(starts) + ".")
    if rec.hidden is not None:
        h = rec.hidden
        (a, share), *_ = _ranked(h["first"], rec.hidden_draws)
        out.append(f"Without seeing engagement, the robot starts with: "
                   f"{action_words(rec.actions[a])[:-1].lower()}; seeing engagement would "
                   f"earn {h['sensing'].mean():.1f} points more a session.")
    if rec.safety is not None:
        sd = rec.safety
        if sd.point is not None:
            out.append(safety_plain(rec.profile, sd.point))
        else:
            out.append(f"The safety limit cannot be kept: {sd.point_refused}")
    return out
