"""The paper's notation for a policy, ``[1.0, D]``: how it is written, kept whole, and explained.

rich wraps text at any space, so in a narrow table cell, a caption at 80 columns or a pipe a
policy would print as ``[1.0,`` on one line and ``D]`` on the next. ``PolicyText`` is a rich
``Text`` that wraps only outside brackets; every renderable naming a policy uses it.
"""

from __future__ import annotations

import re
from typing import Any

from rich.cells import cell_len
from rich.containers import Lines
from rich.measure import Measurement
from rich.text import Text

from pwdsim.vocab import CALL_ACTION, DIFFICULTY_LETTERS
from pwdsim.vocab import DIFFICULTIES as _DIFFS
from pwdsim.vocab import ENGAGEMENT_LEVELS as _LEVELS

#: A unit of wrapping: a run of characters and whole ``[...]`` groups, with the spaces after it.
_WORD = re.compile(r"(?:\[[^\]\n]*\]|[^\s\[]|\[)+\s*")


def label(action: tuple[float, str]) -> str:
    """``(1.0, 'difficult')`` -> ``[1.0, D]``, as the paper writes a policy; the caregiver
    call -> ``call``."""
    if tuple(action) == CALL_ACTION:
        return "call"
    rate, difficulty = action
    return f"[{rate:.1f}, {DIFFICULTY_LETTERS[difficulty]}]"


def policy_legend() -> str:
    """What ``[1.0, M]`` means, for under any table that shows policies."""
    letters = ", ".join(f"{letter} {name}" for name, letter in DIFFICULTY_LETTERS.items())
    return ("[rate, difficulty]: after answering, the robot asks a follow-up question with "
            f"probability rate (1.0: every time) and of that difficulty: {letters}.")


def _breaks(line: str, width: int) -> list[int]:
    """Offsets at which to break ``line`` so that each piece fits ``width`` cells, breaking only
    between words (a ``[...]`` group is one word); a word wider than a line is folded, as rich
    folds one."""
    offsets: list[int] = []
    used = 0
    for word in _WORD.finditer(line):
        if used and used + cell_len(word.group().rstrip()) > width:
            offsets.append(word.start())
            used = 0
        if cell_len(word.group().rstrip()) <= width:
            used += cell_len(word.group())
            continue
        for position, char in enumerate(word.group(), word.start()):
            if used and used + cell_len(char) > width and not char.isspace():
                offsets.append(position)
                used = 0
            used += cell_len(char)
    return offsets


class PolicyText(Text):
    """A rich ``Text`` that never breaks a line inside ``[...]``: ``[1.0, D]`` stays whole.

    Only wrapping and measuring differ from ``Text``; a word wider than the line is folded, as
    rich folds one. Render it inside another renderable (a ``Table``, a ``Group``):
    ``Console.print`` joins bare ``Text`` arguments into a plain ``Text`` before wrapping."""

    def wrap(self, console: Any, width: int, *, justify: Any = None, overflow: Any = None,
             tab_size: int = 8, no_wrap: bool | None = None) -> Lines:
        if no_wrap or (no_wrap is None and self.no_wrap) or overflow == "ignore":
            return super().wrap(console, width, justify=justify, overflow=overflow,
                                tab_size=tab_size, no_wrap=no_wrap)
        justify = justify or self.justify or "default"
        overflow = overflow or self.overflow or "fold"
        lines = Lines()
        for line in self.split(allow_blank=True):
            if "\t" in line:
                line.expand_tabs(tab_size)
            pieces = line.divide(_breaks(line.plain, width))
            for piece in pieces:
                piece.rstrip_end(width)
            pieces.justify(console, width, justify=justify, overflow=overflow)
            for piece in pieces:
                piece.truncate(width, overflow=overflow)
            lines.extend(pieces)
        return lines

    def __rich_measure__(self, console: Any, options: Any) -> Measurement:
        lines = self.plain.splitlines() or [""]
        widest = max(cell_len(line) for line in lines)
        words = [w.group().rstrip() for line in lines for w in _WORD.finditer(line)]
        return Measurement(max((cell_len(w) for w in words), default=widest), widest)


#: How a clinician names the parts of a profile, for the page and ``recommend``'s sentences.
_OUTCOME_WORDS = {"relevant": "relevant answers", "irrelevant": "irrelevant answers",
                  "none": "no response"}
_FIELD_WORDS = {"name": "Name", "cognition": "Cognition", "description": "Description",
                "source": "Source of the numbers", "responses": "Responses",
                "clinical": "Clinical scores", "clinical.mmse": "MMSE score",
                "clinical.moca": "MoCA score", "clinical.cdr": "CDR global score",
                "clinical.notes": "Clinical notes", "waivers": "Waivers",
                "provenance": "Where the numbers came from", "dynamics": "Sessions",
                "dynamics.start": "Sessions: engagement at the start",
                "dynamics.turns": "Sessions: turns per session",
                "caregiver": "Caregiver", "caregiver.cost": "Caregiver: the cost of a call",
                "caregiver.comes": "Caregiver: the chance they come when called",
                "caregiver.after": "Caregiver: engagement after a visit",
                "caregiver.otherwise": "Caregiver: engagement after a call nobody answered",
                "safety": "Safety limits",
                "safety.low_turns": "Safety: the most turns at low engagement a session",
                "safety.calls": "Safety: the most caregiver calls a session",
                "sensors": "Sensors"}
_AFTER = {"no_follow_up": "after no follow-up question", "relevant": "after a relevant answer",
          "irrelevant": "after an irrelevant answer", "none": "after no response"}


def place_name(where: str) -> str:
    """A place in a profile as a clinician names it: ``responses.low.difficult.relevant`` ->
    ``Low engagement, difficult question, relevant answers``; ``clinical.mmse`` -> ``MMSE
    score``; ``dynamics.engagement.high.relevant.easy`` -> ``Sessions: from high engagement,
    after a relevant answer to an easy question``. A path it does not know is given as it is
    (the file's own words are better than a wrong name)."""
    parts = where.split(".") if where else []
    if not parts:
        return "The whole file"
    if parts[0] == "responses" and len(parts) >= 2 and parts[1] in _LEVELS:
        words = [f"{parts[1].capitalize()} engagement"]
        if len(parts) >= 3 and parts[2] in _DIFFS:
            words.append(f"{parts[2]} question")
            if len(parts) >= 4:
                words.append(_OUTCOME_WORDS.get(parts[3], parts[3]))
        return ", ".join(words)
    if parts[0] == "waivers" and len(parts) == 2:
        return f"Waiver of the rule {parts[1]}"
    if parts[:2] == ["dynamics", "start"] and len(parts) == 3:
        return f"Sessions: starting at {parts[2]} engagement"
    if parts[:2] == ["dynamics", "engagement"] and len(parts) >= 3:
        text = f"Sessions: from {parts[2]} engagement"
        if len(parts) >= 4:
            text += ", " + _AFTER.get(parts[3], parts[3])
            if len(parts) >= 5 and parts[4] in _DIFFS:
                text += f" to {'an' if parts[4] == 'easy' else 'a'} {parts[4]} question"
            elif len(parts) >= 5 and parts[4] in _LEVELS:
                text += f", to {parts[4]} engagement"
            if len(parts) >= 6 and parts[5] in _LEVELS:
                text += f", to {parts[5]} engagement"
        return text
    if parts[0] == "sensors" and len(parts) >= 2:
        text = f"Sensor {parts[1]}"
        if len(parts) >= 4 and parts[2] == "reads" and parts[3] in _LEVELS:
            text += f": what it reads when the person is at {parts[3]} engagement"
            if len(parts) >= 5 and parts[4] in _LEVELS:
                text += f", reading {parts[4]}"
        elif len(parts) >= 3:
            text += ": " + _SENSOR_WORDS.get(parts[2], parts[2])
        return text
    return _FIELD_WORDS.get(where, where)


_SENSOR_WORDS = {"cost": "the cost of a reading", "when": "when it is read",
                 "source": "where its numbers come from", "reads": "what it reads"}


def number_phrase(name: str) -> str:
    """One of ``recommend``'s numbers, ``high.difficult.relevant``, inside a sentence: ``the
    share of relevant answers to a difficult question at high engagement``."""
    parts = name.split(".")
    if len(parts) == 3 and parts[0] in _LEVELS and parts[1] in _DIFFS:
        outcome = _OUTCOME_WORDS.get(parts[2], parts[2])
        article = "an" if parts[1] == "easy" else "a"
        return f"the share of {outcome} to {article} {parts[1]} question at {parts[0]} engagement"
    return name

