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
