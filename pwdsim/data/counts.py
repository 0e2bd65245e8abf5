"""A log's counts, streamed: responses per (engagement, difficulty, response) and, for session
logs, the engagement after each turn per (engagement, outcome, difficulty).

Level, difficulty and response indices follow ``pwdsim.vocab`` (most favourable first); the
outcome rows of the dynamics follow ``pwdsim.profiles.sessions.ROWS`` (no_follow_up, relevant,
irrelevant, none).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from pwdsim.data.logs import LogRow
from pwdsim.profiles.sessions import ROWS
from pwdsim.vocab import DIFFICULTIES, ENGAGEMENT_LEVELS, OUTCOMES

_LEVEL = {lvl: i for i, lvl in enumerate(ENGAGEMENT_LEVELS)}
_DIFF = {d: i for i, d in enumerate(DIFFICULTIES)}
_OUT = {o: i for i, o in enumerate(OUTCOMES)}
_ROW = {None: 0, "relevant": 1, "irrelevant": 2, "none": 3}


@dataclass
class Counts:
    """``responses`` (3, 3, 3): follow-ups answered, per (level, difficulty, response), of the
    rows whose engagement is annotated; ``hidden`` (3, 3): the same per (difficulty, response)
    for rows without engagement; ``start`` (3,): sessions starting at each level;
    ``transitions`` (3, 4, 3, 3): per (level, outcome row, difficulty asked, next level);
    ``lengths``: how many sessions had each number of turns; ``rows``, ``sessions``."""

    responses: np.ndarray = field(default_factory=lambda: np.zeros((3, 3, 3)))
    hidden: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    start: np.ndarray = field(default_factory=lambda: np.zeros(3))
    transitions: np.ndarray = field(default_factory=lambda: np.zeros((3, len(ROWS), 3, 3)))
    lengths: Counter = field(default_factory=Counter)
    rows: int = 0
    sessions: int = 0
    annotated_rows: int = 0

    @property
    def levels(self) -> tuple[str, ...]:
        """The engagement levels the annotated rows show, most engaged first."""
        seen = self.responses.sum(axis=(1, 2)) + self.start + self.transitions.sum(axis=(1, 2, 3))
        return tuple(lvl for i, lvl in enumerate(ENGAGEMENT_LEVELS) if seen[i] > 0)

    @property
    def is_sessions(self) -> bool:
        """Whether any session has more than one turn."""
        return any(n > 1 for n in self.lengths)

    @property
    def turns(self) -> int:
        """The most common session length (the longest among ties)."""
        return max(self.lengths, key=lambda n: (self.lengths[n], n)) if self.lengths else 0


def count_rows(rows: Iterable[LogRow]) -> Counts:
    """The counts of ``rows`` (in file order: a session's turns together, in order), holding
    only the previous row."""
    counts = Counts()
    previous: LogRow | None = None
    length = 0
    for row in rows:
        counts.rows += 1
        new = previous is None or (row.person, row.session) != (previous.person, previous.session)
        if new:
            if previous is not None:
                counts.lengths[length] += 1
            counts.sessions += 1
            length = 0
            if row.engagement is not None:
                counts.start[_LEVEL[row.engagement]] += 1
        elif previous.engagement is not None and row.engagement is not None:
            counts.transitions[_LEVEL[previous.engagement], _ROW[previous.response],
                               _DIFF[previous.difficulty], _LEVEL[row.engagement]] += 1
        length += 1
        if row.engagement is not None:
            counts.annotated_rows += 1
        if row.response is not None:
            if row.engagement is None:
                counts.hidden[_DIFF[row.difficulty], _OUT[row.response]] += 1
            else:
                counts.responses[_LEVEL[row.engagement], _DIFF[row.difficulty],
                                 _OUT[row.response]] += 1
        previous = row
    if previous is not None:
        counts.lengths[length] += 1
    return counts
