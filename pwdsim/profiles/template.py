"""A commented profile to start from, as ``pwdsim new`` writes it.

The text explains every field where it stands, so that a clinician can edit it without the
manual open; it validates as written (a test checks this for every built-in starting point).
"""

from __future__ import annotations

import json
from typing import Any

from pwdsim.vocab import COGNITION_LEVELS, DIFFICULTIES

#: The built-in profile ``pwdsim new`` copies its numbers from when no ``--from`` is given.
DEFAULT_BASE = "moderate"


def new_profile(name: str, base: str | None = None, *, dynamics: bool | None = None,
                caregiver: bool = False, sensors: bool | None = None) -> str:
    """``pwdsim new``: the text of a new profile called ``name`` (checked: ``SettingsError``
    for a name a profile cannot have) from the profile ``base`` (a file or a built-in name;
    default ``DEFAULT_BASE``), as ``profile_template`` writes it."""
    from pwdsim.profiles.check import load_profile
    from pwdsim.profiles.model import check_name

    check_name(name, option=None)
    return profile_template(name, load_profile(base or DEFAULT_BASE), dynamics=dynamics,
                            caregiver=caregiver, sensors=sensors)


def profile_template(name: str, base: Any, *, dynamics: bool | None = None,
                     caregiver: bool = False, sensors: bool | None = None) -> str:
    """YAML text of a new profile called ``name`` with the numbers of the profile ``base``;
    with ``dynamics``, a commented ``dynamics`` section too (``base``'s when it has one, else
    the illustrative rows of the shipped session users). ``None``: the section when ``base``
    has one, so that a profile made from a session profile has sessions too. With
    ``caregiver`` (which implies ``dynamics``), commented ``caregiver`` and ``safety``
    sections (``base``'s when it has them). ``sensors`` like ``dynamics`` for a commented
    ``sensors`` section (which needs sessions, so it brings the dynamics section with it)."""
    with_sensors = sensors or (sensors is None and bool(base.sensors))
    if with_sensors and not dynamics and base.dynamics is None:
        dynamics = True
    lines = [
        "# To have an editor check this file as you type, run",
        "#     pwdsim schema > profile.schema.json",
        "# beside it; the next line tells the editor where the schema is.",
        "# yaml-language-server: $schema=profile.schema.json",
        "#",
        f"# A pwdsim user profile, started from '{base.name}'. Edit the numbers, then run",
        f"#     pwdsim validate {name}.yaml",
        "# The authoring guide, with every rule and error message, is docs/profiles.md.",
        "",
        "# name: a short identifier (letters, digits, '-', '_', '.')",
        f"name: {name}",
        f"# cognition: one of {', '.join(COGNITION_LEVELS)}",
        f"cognition: {base.cognition}",
        "description: Describe the person this profile stands for",
        "source: Say where the numbers come from (a study, a clinician's estimate)",
        "",
        "# Optional clinical scores, for the record; they do not change the simulation.",
        "# clinical:",
        "#   mmse: 18        # Mini-Mental State Examination, 0-30",
        "#   cdr: 1          # Clinical Dementia Rating: 0, 0.5, 1, 2 or 3",
        "",
        *_waiver_lines(base),
        "",
        "# For each engagement level (high, medium, low: give one or more) and each question",
        "# difficulty (all three), the probabilities of a relevant and an irrelevant response",
        "# to the robot's follow-up question. No response is the rest: 1 - relevant - irrelevant.",
        "# Rules: harder questions never get more relevant responses, nor fewer no-responses;",
        "# lower engagement never gets more responses (relevant + irrelevant).",
        "# A number you are unsure of can be a range, low..high: relevant: 0.6..0.8 (then leave",
        "# none out); pwdsim recommend says how settled the advice is over the ranges.",
        "responses:",
    ]
    for level in base.levels:
        lines.append(f"  {level}:")
        for difficulty in DIFFICULTIES:
            rates = base.level(level).rates(difficulty)
            pad = " " * (len("difficult") - len(difficulty))
            lines.append(
                f"    {difficulty}:{pad} {{relevant: {rates.relevant_range.text()}, "
                f"irrelevant: {rates.irrelevant_range.text()}}}"
            )
    if caregiver or dynamics or (dynamics is None and base.dynamics is not None):
        lines += dynamics_template(base)
    if caregiver or base.caregiver is not None or base.safety is not None:
        lines += caregiver_template(base)
    if with_sensors:
        lines += sensors_template(base)
    return "\n".join(lines) + "\n"


def _waiver_lines(base: Any) -> list[str]:
    """The ``waivers:`` section: ``base``'s rules waived with their reasons, else an example
    in comments."""
    import json

    waivers = getattr(base, "waivers", None) or {}
    if not waivers:
        return ["# A rule this person knowingly breaks can be waived, with the reason:",
                "# waivers:",
                "#   difficulty-order: Finds yes/no questions patronising and ignores them"]
    return ["# Rules this person knowingly breaks, each with the reason (pwdsim validate",
            "# reports them as waived, not as errors):", "waivers:",
            *(f"  {rule}: {json.dumps(reason, ensure_ascii=False)}"
              for rule, reason in waivers.items())]


def caregiver_template(base: Any) -> list[str]:
    """The lines of commented ``caregiver`` and ``safety`` sections for ``base``'s levels
    (``base``'s own numbers when it has the sections)."""
    levels = base.levels
    caregiver, safety = base.caregiver, base.safety
    if caregiver is not None:
        cost, comes = caregiver.cost, caregiver.comes
        after = caregiver.after.given()
        otherwise = None if caregiver.otherwise is None else caregiver.otherwise.given()
    else:
        cost, comes = 1.5, 0.9
        after = _restricted({"after": {"high": 0.6, "medium": 0.4}}, levels)["after"]
        otherwise = None
    if otherwise is None and any(
            getattr(base.dynamics.engagement, lvl).no_follow_up.easy is not None
            for lvl in levels if base.dynamics is not None
            and getattr(base.dynamics.engagement, lvl) is not None):
        otherwise = {levels[-1]: 1.0}
    lines = [
        "",
        "# Optional: a caregiver the robot can call instead of a follow-up (docs/caregiver.md).",
        "caregiver:",
        "  source: " + (caregiver.source if caregiver is not None and caregiver.source else
                        "Say where these numbers come from (illustrative, not measured, until "
                        "then)"),
        f"  cost: {float(cost)!r}            # reward points a call costs (the caregiver's time)",
        f"  comes: {float(comes)!r}           # the chance the caregiver comes when called",
        f"  after: {_flow(after)}   # the person's engagement after a visit",
        "  # the engagement after a call nobody answered; without it, the no_follow_up row of",
        "  # the level the turn started at (required when that row depends on the difficulty)",
        (f"  otherwise: {_flow(otherwise)}" if otherwise is not None
         else f"  # otherwise: {_flow({levels[-1]: 1.0})}"),
        "",
        "# Optional: limits every session must keep, in expectation (docs/caregiver.md).",
        "safety:",
        f"  low_turns: {safety.low_turns if safety is not None else 3}"
        f"    # at most this many turns a session at {levels[-1]} engagement",
        (f"  calls: {safety.calls}" if safety is not None and safety.calls is not None
         else "  # calls: 1       # at most this many caregiver calls a session"),
    ]
    return lines


def sensors_template(base: Any) -> list[str]:
    """The lines of a commented ``sensors`` section for ``base``'s levels: ``base``'s sensors
    when it has some, else one every-turn camera right 75% of the time (wrong readings shared
    evenly)."""
    levels = base.levels
    if base.sensors:
        sensors = {}
        for name, s in base.sensors.items():
            rows = {lvl: dict(zip(levels, row, strict=True))
                    for lvl, row in zip(levels, s.rows(levels), strict=True)}
            sensors[name] = (s.source, rows, s.cost, s.when)
    else:
        n = len(levels)
        right, wrong = (1.0, 0.0) if n == 1 else (0.75, round(0.25 / (n - 1), 6))
        rows = {lvl: {other: (right if other == lvl else wrong) for other in levels}
                for lvl in levels}
        if n > 1:  # the rounding's rest on the right reading, so each row sums to 1 as written
            for lvl in levels:
                rows[lvl][lvl] = round(1 - wrong * (n - 1), 6)
        sensors = {"camera": ("Say where these numbers come from (illustrative until then)",
                              rows, 0.0, "every-turn")}
    lines = [
        "",
        "# Optional, with sessions: sensors that read engagement (docs/sensing.md). For each",
        "# sensor, what it reads when the person is at each level (a row per level, each",
        "# summing to 1; levels left out are 0), the reward points a reading costs, and when",
        "# it is read: every-turn (at the start of each turn, before the robot chooses) or",
        "# on-request (when the robot decides to look). For example 'low: {..., low: 0.75}':",
        "# when the person is at low engagement, the camera says low 3 times in 4.",
        "sensors:",
    ]
    for name, (source, rows, cost, when) in sensors.items():
        lines.append(f"  {name}:")
        if source:
            plain = not any(c in source for c in ":#'\"{}[],&*!|>%@`")
            lines.append(f"    source: {source if plain else json.dumps(source)}")
        lines.append("    reads:")
        for lvl in levels:
            pad = " " * (len("medium") - len(lvl))
            lines.append(f"      {lvl}:{pad} {_flow(rows[lvl])}")
        lines += [f"    cost: {float(cost)!r}            # reward points per reading",
                  f"    when: {when}   # every-turn or on-request"]
    return lines


#: The illustrative rows ``dynamics_template`` writes for a profile without dynamics: follow-ups
#: tire, rest restores (the shipped session users' rows, docs/sessions.md).
ILLUSTRATIVE_ROWS = {
    "high": {"no_follow_up": {"high": 0.9, "medium": 0.1},
             "relevant": {"easy": {"high": 0.85, "medium": 0.15},
                          "moderate": {"high": 0.75, "medium": 0.25},
                          "difficult": {"high": 0.6, "medium": 0.3, "low": 0.1}},
             "irrelevant": {"high": 0.5, "medium": 0.4, "low": 0.1},
             "none": {"high": 0.3, "medium": 0.4, "low": 0.3}},
    "medium": {"no_follow_up": {"high": 0.3, "medium": 0.6, "low": 0.1},
               "relevant": {"easy": {"high": 0.3, "medium": 0.6, "low": 0.1},
                            "moderate": {"high": 0.25, "medium": 0.6, "low": 0.15},
                            "difficult": {"high": 0.15, "medium": 0.55, "low": 0.3}},
               "irrelevant": {"high": 0.1, "medium": 0.5, "low": 0.4},
               "none": {"medium": 0.4, "low": 0.6}},
    "low": {"no_follow_up": {"medium": 0.6, "low": 0.4},
            "relevant": {"easy": {"medium": 0.3, "low": 0.7},
                         "moderate": {"medium": 0.2, "low": 0.8},
                         "difficult": {"medium": 0.1, "low": 0.9}},
            "irrelevant": {"medium": 0.1, "low": 0.9},
            "none": {"low": 1.0}},
}


def dynamics_template(base: Any) -> list[str]:
    """The lines of a commented ``dynamics`` section for ``base``'s levels."""
    levels = base.levels
    if base.dynamics is not None:
        rows = {lvl: _rows_of(getattr(base.dynamics.engagement, lvl), levels) for lvl in levels}
        start = base.dynamics.start.given()
        turns = base.dynamics.turns
    else:
        rows = {lvl: _restricted(ILLUSTRATIVE_ROWS[lvl], levels) for lvl in levels}
        start = {lvl: round(1 / len(levels), 6) for lvl in levels}
        start[levels[0]] = round(1 - sum(v for k, v in start.items() if k != levels[0]), 6)
        turns = 20
    lines = [
        "",
        "# Optional: sessions of several turns in which engagement changes (docs/sessions.md).",
        "# Without this section every episode is the paper's single exchange.",
        "dynamics:",
        "  source: Say where these numbers come from (illustrative, not measured, until then)",
        f"  turns: {turns}                 # repetitive questions (turns) per session",
        f"  start: {_flow(start)}   # engagement at a session's first turn",
        "  # After each turn, the next engagement, given this one and what happened: after no",
        "  # follow-up, and after a relevant, an irrelevant or no response. A row may depend on",
        "  # the difficulty asked (give easy, moderate and difficult). Each row sums to 1;",
        "  # levels left out are 0. For example 'high: 0.6' after a difficult question answered",
        "  # relevantly: a highly engaged person stays highly engaged 6 times in 10.",
        "  engagement:",
    ]
    for lvl in levels:
        lines.append(f"    {lvl}:")
        for outcome in ("no_follow_up", "relevant", "irrelevant", "none"):
            row = rows[lvl][outcome]
            if any(d in row for d in DIFFICULTIES):
                lines.append(f"      {outcome}:")
                for d in DIFFICULTIES:
                    pad = " " * (len("difficult") - len(d))
                    lines.append(f"        {d}:{pad} {_flow(row[d])}")
            else:
                lines.append(f"      {outcome}: {_flow(row)}")
    lines += [
        "  # Optional: cognition declining across sessions, toward another profile:",
        "  # progression:",
        "  #   toward: severe     # a built-in user, or a profile file beside this one",
        "  #   sessions: 200      # sessions until the responses equal the target's",
    ]
    return lines


def _flow(dist: dict[str, float | str]) -> str:
    """``{high: 0.9, medium: 0.05..0.2}``: numbers as floats, ranges as written."""
    return "{" + ", ".join(f"{k}: {v if isinstance(v, str) else repr(float(v))}"
                           for k, v in dist.items()) + "}"


def _restricted(rows: dict, levels: tuple[str, ...]) -> dict:
    """Illustrative rows over ``levels`` only: a level the profile lacks gives its share to the
    nearest level it has, so that every row still sums to 1."""
    def fold(dist: dict[str, float]) -> dict[str, float]:
        out: dict[str, float] = {}
        order = ("high", "medium", "low")
        for lvl, p in dist.items():
            target = lvl if lvl in levels else min(levels, key=lambda x: abs(order.index(x) - order.index(lvl)))
            out[target] = round(out.get(target, 0.0) + p, 10)
        return out
    return {outcome: ({d: fold(row[d]) for d in DIFFICULTIES} if "easy" in row else fold(row))
            for outcome, row in rows.items()}


def _rows_of(level_dynamics: Any, levels: tuple[str, ...]) -> dict:
    out = {}
    for outcome in ("no_follow_up", "relevant", "irrelevant", "none"):
        row = getattr(level_dynamics, outcome)
        out[outcome] = ({d: getattr(row, d).written() for d in DIFFICULTIES}
                        if row.easy is not None else row.written())
    return out
