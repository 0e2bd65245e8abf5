"""Renderables and JSON for policy files and robot sessions: ``pwdsim show POLICY``,
``validate POLICY``, ``export`` and the rehearsal's turns. Pure functions: they never print.
"""

from __future__ import annotations

from typing import Any

from rich.console import Group
from rich.table import Table
from rich.text import Text

from pwdsim.policy.format import OUTCOMES

_OUTCOME_WORDS = {"Q": "first turn (Q)", "NF": "no follow-up (NF)", "RR": "relevant (RR)",
                  "IR": "irrelevant (IR)", "NR": "no answer (NR)"}
_CONDITIONS = {
    "constant": "nothing: the same action every turn",
    "last-outcome": "the last outcome (Q at a session's first turn, then NF, RR, IR, NR)",
    "engagement": "the engagement level, read each turn (needs a sensor)",
    "turn-engagement": "the turn and the engagement level, read each turn (needs a sensor)",
    "belief": "its belief over the hidden engagement, updated by Bayes' rule after each outcome",
}


def choice_text(policy: Any, choice: int) -> str:
    """A distinct choice as the paper writes an action, or its probabilities."""
    probs = policy.distributions[choice]
    if 1.0 in probs:
        return policy.action_label(probs.index(1.0))
    return ", ".join(f"{policy.action_label(a)} {p:.2f}" for a, p in enumerate(probs) if p > 0)


def policy_view(policy: Any, value: Any = None, profile_name: str = "") -> Group:
    """The policy as a table of its rule, with what it conditions on and where it came from;
    ``value`` (a ``PolicyValue``) its exact expected session return on ``profile_name``."""
    prov = policy.provenance if isinstance(policy.provenance, dict) else {}
    lines = [
        f"{policy.id}: {policy.description}" if policy.description else policy.id,
        f"  conditions on: {_CONDITIONS[policy.kind]}",
        f"  actions: {len(policy.actions)}; planned for "
        f"{policy.turns if policy.turns else 'any number of'} turns"
        + (f"; explores {policy.explore:g} (every action at least "
           f"{policy.explore / len(policy.actions):.4f})" if policy.explore else ""),
        f"  from: profile {prov.get('profile', '?')} (sha256 "
        f"{str(prov.get('profile_sha256', '?'))[:12]}), seed {prov.get('seed', '?')}",
        f"  made by pwdsim {prov.get('pwdsim', '?')} on {prov.get('created', '?')}",
        f"  file sha256 {policy.sha256}",
    ]
    parts: list[Any] = [Text("\n".join(lines))]
    parts.append(rule_table(policy))
    if value is not None:
        parts.append(Text(value_text(value, profile_name)))
    return Group(*parts)


def rule_table(policy: Any) -> Table:
    """The rule: one row per case (turns grouped where a turn-engagement rule is the same)."""
    kind = policy.kind
    if kind == "constant":
        table = Table(title="every turn", title_justify="left")
        table.add_column("action")
        table.add_row(choice_text(policy, policy.table))
    elif kind == "last-outcome":
        table = Table(title="after each outcome", title_justify="left")
        table.add_column("last outcome")
        table.add_column("action")
        for o in OUTCOMES:
            table.add_row(_OUTCOME_WORDS[o], choice_text(policy, policy.table[o]))
    elif kind == "engagement":
        table = Table(title="by engagement", title_justify="left")
        table.add_column("engagement")
        table.add_column("action")
        for lvl in policy.levels:
            table.add_row(lvl, choice_text(policy, policy.table[lvl]))
    elif kind == "turn-engagement":
        blocks: list[tuple[int, int]] = []
        for t, row in enumerate(policy.table):
            if blocks and row == policy.table[t - 1]:
                blocks[-1] = (blocks[-1][0], t + 1)
            else:
                blocks.append((t + 1, t + 1))
        table = Table(title="by engagement and turn", title_justify="left")
        table.add_column("engagement")
        for first, last in blocks:
            table.add_column(f"turn {first}" if first == last else f"turns {first}-{last}",
                             no_wrap=True)
        for lvl in policy.levels:
            table.add_row(lvl, *(choice_text(policy, policy.table[first - 1][lvl])
                                 for first, _ in blocks))
    else:
        f = policy.filter
        table = Table(title="alpha-vectors by turn (the highest at the belief chooses)",
                      title_justify="left")
        table.add_column("turn", justify="right")
        table.add_column("alpha-vectors", justify="right")
        table.add_column("actions they take")
        for t, (alphas, choices) in enumerate(zip(f.alphas, f.choices, strict=True)):
            used = sorted(set(choices), key=choices.index)
            table.add_row(str(t + 1), str(len(alphas)), ", ".join(choice_text(policy, c)
                                                                  for c in used))
        start = " ".join(f"{lvl} {b:.2f}" for lvl, b in zip(policy.levels, f.start, strict=True))
        table.caption = (f"start belief {start}; first action "
                         f"{choice_text(policy, policy.choice(1, belief=f.start))}")
    return table


def value_text(value: Any, profile_name: str) -> str:
    """The exact expected session return, in words (``value`` a ``PolicyValue``, or the reason
    it could not be computed)."""
    if isinstance(value, str):
        return f"its value on {profile_name} is not computed exactly: {value}"
    if value.exact:
        return (f"exact expected session return on {profile_name}: {value.value:.3f} "
                f"({value.method})")
    return (f"expected session return on {profile_name}: at least {value.lower:.4f}, at most "
            f"{value.upper:.4f} ({value.method})")


def policy_json(policy: Any, value: Any = None, profile_name: str = "") -> dict[str, Any]:
    """``show POLICY --json``: the file's fields, its sha256 and ref, and its value."""
    out = {"path": policy.path, "id": policy.id, "ref": policy.ref, "sha256": policy.sha256,
           "kind": policy.kind, "requires": list(policy.requires), "explore": policy.explore,
           "turns": policy.turns, "levels": list(policy.levels),
           "actions": [{"rate": r, "difficulty": d} for r, d in policy.actions],
           "provenance": policy.provenance}
    if isinstance(value, str):
        out["value"] = {"profile": profile_name, "error": value}
    elif value is not None:
        out["value"] = {"profile": profile_name, "value": value.value, "lower": value.lower,
                        "upper": value.upper, "exact": value.exact, "method": value.method}
    return out


def validated_text(policy: Any) -> str:
    """``validate POLICY``'s line for a valid file."""
    needs = " (needs an engagement reading each turn)" if policy.requires else ""
    return (f"{policy.path}: ok: policy {policy.id}, {policy.kind}, {len(policy.actions)} "
            f"actions{needs}")


def exported_text(path: Any, policy: Any, value: Any, profile_name: str) -> str:
    """``export``'s summary line (stderr)."""
    return (f"wrote {path}: {policy.kind} policy {policy.id}; {value_text(value, profile_name)}; "
            f"check it with: pwdsim show {path}")


def turn_view(step: Any, recorded: Any = None, beside: str | None = None) -> Text:
    """One turn of the rehearsal: what the robot asks, and why."""
    text = Text()
    text.append(f"turn {step.turn}: ", style="bold")
    if step.ask:
        text.append(f"the robot asks a {step.difficulty} follow-up {step.label}")
        if step.question:
            text.append(f": \"{step.question}\"", style="cyan")
            text.append(f" ({step.topic})")
    else:
        text.append(f"the robot answers and does not follow up this time {step.label}")
    text.append(f"\n  why: {step.reason}; probability of this action {step.propensity:.3f}")
    if beside:
        text.append(f"\n  the simulated person: {beside}", style="magenta")
    return text


def recorded_text(recorded: Any) -> str:
    """The running score after a recorded turn."""
    if recorded.reward is None:
        return f"  recorded {recorded.outcome}"
    return (f"  recorded {recorded.outcome}: reward {recorded.reward:+.1f}, "
            f"score {recorded.score:+.1f}")
