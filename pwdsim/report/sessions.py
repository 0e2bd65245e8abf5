"""Renderables and JSON for sessions: the exact references, and one session turn by turn.

Pure functions over ``pwdsim.sim.model.session`` and ``pwdsim.sim.exact.oracle`` results.
"""

from __future__ import annotations

from typing import Any

from rich.console import Group
from rich.table import Table
from rich.text import Text

from pwdsim.report.runs import label


def turn_blocks(policy: Any) -> list[tuple[int, int]]:
    """Runs of turns over which the oracle's policy (T, E) does not change, as 1-based
    inclusive ``(first, last)`` pairs."""
    blocks: list[tuple[int, int]] = []
    for t in range(policy.shape[0]):
        if blocks and (policy[t] == policy[t - 1]).all():
            blocks[-1] = (blocks[-1][0], t + 1)
        else:
            blocks.append((t + 1, t + 1))
    return blocks


def session_view(profile: Any, session: Any, refs: Any, hidden: Any = None) -> Group:
    """The references in words and numbers, and the oracle's policy as a table of engagement
    level x turns (turns grouped where the policy does not change)."""
    actions = session.actions
    blocks = turn_blocks(refs.oracle_policy)
    table = Table(title=f"{profile.name}: the best plan with engagement visible (oracle), "
                  f"{session.turns} turns", title_justify="left")
    table.add_column("engagement")
    for first, last in blocks:
        table.add_column(f"turn {first}" if first == last else f"turns {first}-{last}",
                         no_wrap=True)
    for e, level in enumerate(session.levels):
        table.add_row(level, *(Text(label(actions[refs.oracle_policy[first - 1, e]]))
                               for first, _ in blocks))
    best = refs.best_constant
    myopic = ", ".join(f"{level} {label(actions[a])}"
                       for level, a in zip(session.levels, refs.myopic_policy))
    lines = [
        f"expected return of a session (from the start distribution{_progression(session)}):",
        f"  oracle: sees engagement, plans ahead     {refs.oracle_value:8.3f}",
        f"  myopic: the one-step optimum each turn   {refs.myopic_value:8.3f}",
        f"          ({myopic})",
        f"  best single action at every turn         {refs.constant_values[best]:8.3f}"
        f"  {label(actions[best])}",
    ]
    if hidden is not None:
        sol, mem = hidden.solution, hidden.memoryless
        lines[2:2] = [
            f"  hidden: the best plan on the belief      {sol.lower:8.3f}  "
            f"in [{sol.lower:.4f}, {sol.upper:.4f}]"]
        lines += [
            f"value of sensing engagement (oracle - hidden): {refs.oracle_value - sol.lower:.3f}"]
        if mem is not None:
            after = ", ".join(f"{o} {label(actions[a])}"
                              for o, a in zip(session.outcomes, mem.policy, strict=True))
            lines[3:3] = [
                f"  last outcome alone, the best such robot  {mem.value:8.3f}",
                f"          ({after})"]
            lines.append(
                f"cost of forgetting (hidden - last outcome alone): {sol.lower - mem.value:.3f}")
    return Group(table, Text("\n".join(lines)))


def _progression(session: Any) -> str:
    return ", first session" if session.n_sessions > 1 else ""


def session_json(session: Any, refs: Any, hidden: Any = None) -> dict[str, Any]:
    """``{"turns", "oracle": {"value", "policy": [{"turn", "engagement", "rate",
    "difficulty", "value"}]}, "myopic": {"value", "policy"}, "constant": {...}}``; every
    ``value`` is a whole session's expected return from the start distribution (the first
    session's, under progression), except a policy row's, which is ``V_t`` at that level."""
    actions = session.actions
    policy = [
        {"turn": t + 1, "engagement": level, "rate": actions[a][0], "difficulty": actions[a][1],
         "value": float(refs.oracle_level_values[t, e])}
        for t in range(session.turns)
        for e, level in enumerate(session.levels)
        for a in [int(refs.oracle_policy[t, e])]
    ]
    best = refs.best_constant
    extra: dict[str, Any] = {}
    if hidden is not None:
        sol, mem = hidden.solution, hidden.memoryless
        extra = {"hidden": {"value": sol.lower, "lower": sol.lower, "upper": sol.upper}}
        if mem is not None:
            extra["last_outcome"] = {
                "value": mem.value, "policies_valued": mem.count, "policy": [
                    {"observation": o, "rate": actions[a][0], "difficulty": actions[a][1]}
                    for o, a in zip(session.outcomes, map(int, mem.policy), strict=True)]}
        extra["value_of_sensing"] = refs.oracle_value - sol.lower
        if mem is not None:
            extra["cost_of_forgetting"] = sol.lower - mem.value
    return {
        "turns": session.turns,
        "sessions_distinct": session.n_sessions,
        "oracle": {"value": refs.oracle_value, "policy": policy},
        "myopic": {"value": refs.myopic_value, "policy": [
            {"engagement": level, "rate": actions[a][0], "difficulty": actions[a][1]}
            for level, a in zip(session.levels, map(int, refs.myopic_policy))]},
        "constant": {"value": float(refs.constant_values[best]), "rate": actions[best][0],
                     "difficulty": actions[best][1]},
        **extra,
    }


def play_table(shown: Any) -> Group:
    """One session, a row per turn; engagement is what the robot does not see."""
    table = Table(title=f"{shown.profile}: one session played by {shown.policy} (seed "
                  f"{shown.seed})", title_justify="left")
    beliefs = shown.turns and shown.turns[0].belief is not None
    columns = [("turn", "right"), ("engagement", "left"), ("robot", "left"),
               ("response", "left"), ("reward", "right"), ("then", "left")]
    readings = shown.turns and shown.turns[0].reading is not None
    if beliefs:
        columns.insert(2, ("belief", "left"))
    if readings:
        columns.insert(2, ("reading", "left"))
    for column, justify in columns:
        table.add_column(column, justify=justify, no_wrap=True)
    for t in shown.turns:
        cells = [str(t.turn), t.engagement, label((t.rate, t.difficulty)),
                 RESPONSE_WORDS[t.outcome], f"{t.reward:+.1f}", t.engagement_after]
        if beliefs:
            cells.insert(2, " ".join(f"{p:.2f}".lstrip("0") for p in t.belief))
        if readings:
            cells.insert(2, t.reading)
        table.add_row(*cells)
    summary = Text(f"'robot' is the rate and difficulty chosen, 'not asked' a turn its rate did "
                   f"not follow up; a learner does not see the engagement (the oracle and the "
                   f"myopic robot do).\nthis session's "
                   f"return {shown.total:+.2f}; this policy's expected return per session "
                   f"{shown.expected:.3f}")
    return Group(table, summary)


#: How a turn's outcome reads in a table.
RESPONSE_WORDS = {"NF": "not asked", "RR": "relevant", "IR": "irrelevant", "NR": "none",
                  "CG": "caregiver came"}


def play_json(shown: Any) -> dict[str, Any]:
    """``{"profile", "policy", "seed", "return", "expected_return", "turns": [{"turn",
    "engagement", "rate", "difficulty", "followed_up", "response", "reward",
    "engagement_after"[, "belief"][, "reading"]}]}``; ``response`` is relevant, irrelevant, none, caregiver (a call the
    caregiver answered), or null without a follow-up."""
    words = {"NF": None, "RR": "relevant", "IR": "irrelevant", "NR": "none", "CG": "caregiver"}
    return {
        "profile": shown.profile, "policy": shown.policy, "seed": shown.seed,
        "return": shown.total, "expected_return": shown.expected,
        "turns": [{"turn": t.turn, "engagement": t.engagement, "rate": t.rate,
                   "difficulty": t.difficulty, "followed_up": t.followed_up,
                   "response": words[t.outcome], "reward": t.reward,
                   "engagement_after": t.engagement_after,
                   **({} if t.belief is None else {"belief": list(t.belief)}),
                   **({} if t.reading is None else {"reading": t.reading})}
                  for t in shown.turns],
    }
