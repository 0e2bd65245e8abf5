"""Question banks: the follow-up questions a robot asks, by difficulty and topic.

A bank is a YAML file (``questions.yaml``)::

    name: general                 # optional: what the bank is
    person: mrs-k                 # optional: whose own topics these are
    questions:
      - {difficulty: easy, topic: your garden, text: "Are the roses out in your garden?"}
      - ...

Each question has a ``difficulty`` (easy, moderate, difficult), a ``topic`` (text) and its
``text``; no other keys, no question twice. Read strictly, like a profile: every mistake is a
``FILE:LINE:COL: error: ...`` line. pwdsim ships a general bank (``GENERAL``, beside this
module) and an example of a person's own topics (``mrs-k.questions.yaml``); a robot may be
given several banks, and draws from all of them.

``QuestionPicker`` picks, for a session, a question of the chosen difficulty that the session
has not asked yet (evenly among those left, from the robot's question stream), and None once
every question of that difficulty has been asked.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pwdsim.errors import PwdsimError
from pwdsim.vocab import DIFFICULTIES

#: The general bank shipped with pwdsim.
GENERAL = Path(__file__).with_name("questions.yaml")
#: An example of a person's own topics.
EXAMPLE_PERSON = Path(__file__).with_name("mrs-k.questions.yaml")
KEYS = ("difficulty", "topic", "text")


class QuestionsError(PwdsimError):
    """A question bank could not be read or is invalid; each line says where and why."""


@dataclass(frozen=True)
class Question:
    """One question: its ``text``, ``difficulty``, ``topic`` and the bank it came from."""

    text: str
    difficulty: str
    topic: str
    bank: str


def load_questions(paths) -> tuple[Question, ...]:
    """Every question of the banks at ``paths`` (a path or several; ``"general"`` names the
    shipped bank); ``QuestionsError`` with every problem found."""
    if isinstance(paths, str | Path):
        paths = [paths]
    found: list[Question] = []
    problems: list[str] = []
    for spec in paths:
        questions, wrong = _bank(spec)
        found += questions
        problems += wrong
    if problems:
        raise QuestionsError(problems=problems)
    return tuple(found)


def _bank(spec) -> tuple[list[Question], list[str]]:
    """The questions of one bank, and its problems as ``FILE:LINE:COL`` lines."""
    from pwdsim.profiles.diagnostics import Diagnostic
    from pwdsim.profiles.yamlio import read_yaml

    path = GENERAL if str(spec) == "general" else Path(spec)
    name = str(spec)
    found: list[Question] = []
    problems: list[str] = []
    try:
        data, pos = read_yaml(path, display=name, profile=False,
                              empty="the question bank is empty; see docs/robot.md",
                              spreadsheet=None)
    except PwdsimError as exc:
        return [], exc.lines()

    def fail(where: tuple, message: str, key: bool = False) -> None:
        line, col = pos.of_key(where) if key else pos.of_value(where)
        problems.append(Diagnostic(name, line, col, "error", ".".join(map(str, where)),
                                   message).format())

    if not isinstance(data, dict):
        fail((), "a question bank is a mapping with a 'questions' list; see docs/robot.md")
        return [], problems
    for key in data:
        if key not in ("name", "person", "questions"):
            fail((key,), f"unknown key {key!r}; a bank has name, person and questions", True)
    items = data.get("questions")
    if not isinstance(items, list) or not items:
        fail(("questions",) if "questions" in data else (),
             "'questions' is a list of {difficulty, topic, text}")
        return [], problems
    bank = str(data.get("person") or data.get("name") or path.stem)
    seen: set[str] = set()
    for i, item in enumerate(items):
        where = ("questions", i)
        if not isinstance(item, dict):
            fail(where, "a question is {difficulty: ..., topic: ..., text: ...}")
            continue
        bad = [k for k in item if k not in KEYS]
        for k in bad:
            fail((*where, k), f"unknown key {k!r}; a question has {', '.join(KEYS)}", True)
        missing = [k for k in KEYS if k not in item]
        if missing:
            fail(where, f"missing {', '.join(missing)}; a question has {', '.join(KEYS)}")
        if bad or missing:
            continue
        if item["difficulty"] not in DIFFICULTIES:
            fail((*where, "difficulty"), f"unknown difficulty {item['difficulty']!r}; use "
                 f"{', '.join(DIFFICULTIES)}")
            continue
        text, topic = item["text"], item["topic"]
        if not isinstance(text, str) or not text.strip():
            fail((*where, "text"), "the question's text, as text")
            continue
        if not isinstance(topic, str) or not topic.strip():
            fail((*where, "topic"), "a topic, as text (\"your garden\")")
            continue
        if text.strip() in seen:
            fail((*where, "text"), "this question is already in the bank; ask it once")
            continue
        seen.add(text.strip())
        found.append(Question(text.strip(), item["difficulty"], topic.strip(), bank))
    return found, problems


class QuestionPicker:
    """A session's questions: each pick a question of the difficulty not yet asked in it."""

    def __init__(self, questions: tuple[Question, ...], rng) -> None:
        self.by_difficulty = {d: [q for q in questions if q.difficulty == d] for d in DIFFICULTIES}
        self.asked: set[Question] = set()
        self.rng = rng

    def pick(self, difficulty: str) -> Question | None:
        """A question of ``difficulty`` this session has not asked (None when none is left)."""
        left = [q for q in self.by_difficulty[difficulty] if q not in self.asked]
        if not left:
            return None
        q = left[int(self.rng.integers(len(left)))]
        self.asked.add(q)
        return q
