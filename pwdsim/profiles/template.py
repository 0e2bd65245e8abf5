"""A commented profile to start from, as ``pwdsim new`` writes it.

The text explains every field where it stands, so that a clinician can edit it without the
manual open; it validates as written (a test checks this for every built-in starting point).
"""

from __future__ import annotations

from typing import Any

from pwdsim.vocab import COGNITION_LEVELS, DIFFICULTIES

#: The built-in profile ``pwdsim new`` copies its numbers from when no ``--from`` is given.
DEFAULT_BASE = "moderate"


def profile_template(name: str, base: Any) -> str:
    """YAML text of a new profile called ``name`` with the numbers of the profile ``base``."""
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
        "# A rule this person knowingly breaks can be waived, with the reason:",
        "# waivers:",
        "#   difficulty-order: Finds yes/no questions patronising and ignores them",
        "",
        "# For each engagement level (high, medium, low: give one or more) and each question",
        "# difficulty (all three), the probabilities of a relevant and an irrelevant response",
        "# to the robot's follow-up question. No response is the rest: 1 - relevant - irrelevant.",
        "# Rules: harder questions never get more relevant responses, nor fewer no-responses;",
        "# lower engagement never gets more responses (relevant + irrelevant).",
        "responses:",
    ]
    for level in base.levels:
        lines.append(f"  {level}:")
        for difficulty in DIFFICULTIES:
            rates = base.level(level).rates(difficulty)
            pad = " " * (len("difficult") - len(difficulty))
            lines.append(
                f"    {difficulty}:{pad} {{relevant: {float(rates.relevant)!r}, "
                f"irrelevant: {float(rates.irrelevant)!r}}}"
            )
    return "\n".join(lines) + "\n"
