"""The policy file: what it holds, how it is read and checked, and each action's probability.

A policy file (``NAME.policy.json``, UTF-8 JSON) is a strategy that has left pwdsim: what a
robot's dialogue manager conditions on each turn, the action (follow-up rate, difficulty)
for each case, and where it came from. Its JSON Schema is ``pwdsim.policy.schema`` (and
``docs/policy.schema.json``); the rules a schema cannot say (indices within the action set,
rows summing to 1, one rule per turn) are checked here, each error as
``FILE:LINE:COL: error: PATH: what is wrong; what to do``.

Fields (version 1)::

    format       "pwdsim-policy"
    version      1
    id           a name for logs ("moderate-sessions-belief"): letters, digits, - _ . :
    kind         what the robot conditions on at a turn:
                 "constant"         nothing: one action every turn
                 "last-outcome"     the last outcome: Q (a session's first turn), NF, RR, IR, NR
                 "engagement"       the engagement level now (needs a sensor)
                 "turn-engagement"  the turn and the engagement level (needs a sensor)
                 "belief"           the belief over the hidden level, kept by Bayes' rule
    description  what it is, in words
    levels       the engagement levels, most engaged first (["high", "medium", "low"])
    actions      the action set: [{"rate": 0.1, "difficulty": "easy"}, ...], rate-major as
                 pwdsim numbers them (index 0 is the first)
    turns        the session length it was planned for (an int, or null: any)
    explore      ε in [0, 1): with probability ε the action is drawn evenly from the action set,
                 so every action keeps probability at least ε / A (0 by default)
    engagement_from  (engagement kinds) the key of ``readings`` that gives the level
                 ("engagement" by default: a sensor or an observer that names a level)
    rule         the action for each case (a CHOICE is an action index, or a list of A
                 probabilities summing to 1 for a stochastic rule):
                   constant:        CHOICE
                   last-outcome:    {"Q": CHOICE, "NF": ..., "RR": ..., "IR": ..., "NR": ...}
                   engagement:      {"high": CHOICE, ...} one per level
                   turn-engagement: [{"high": CHOICE, ...}, ...] one per turn (turn 1 first)
                   belief:          {"alphas": [[[E numbers], ...] per turn],
                                     "choices": [[CHOICE per alpha-vector] per turn]}
                                    the action of the alpha-vector highest at the belief
                                    (the first among equals)
    filter       (belief) the Bayes filter's numbers: {"start": [E], "kernel": E×A×4×E
                 P(outcome o in NF, RR, IR, NR, next level e' | level e, action a),
                 "sensors": {NAME: E×E P(reading r | level e)} (optional)}
    provenance   where it came from: {"profile", "profile_sha256", "settings", "seed",
                 "pwdsim", "created", "source"} (an object; export fills them all)

Past its last planned turn a "turn-engagement" or "belief" policy keeps its last turn's rule.

Python API (no numba, no scipy; numpy only for belief policies)::

    from pwdsim.policy.format import load_policy, outcome_of
    policy = load_policy("mrs-k.policy.json")   # PolicyError: FILE:LINE:COL lines
    policy.id, policy.sha256, policy.ref        # ref = "ID@sha256:HEX", the log's `policy`
    policy.kind, policy.levels, policy.actions  # actions: ((rate, difficulty), ...)
    policy.requires                             # ("engagement",) for engagement kinds, else ()
    policy.action_index(1.0, "moderate")        # -> 10
    # each action's probability (A,), given what the robot conditions on (turn is 1-based):
    policy.probabilities(turn=3, last_outcome="RR", engagement="low", belief=None)
    # the filter, for belief policies (numpy arrays (E,)):
    b = policy.start_belief(); b = policy.update_belief(b, a, "NR"); b = policy.read(b, readings)
    # a session, turn by turn (the runtime and the evaluation both use this):
    tracker = policy.tracker()                  # turn 1, last outcome Q, the start belief
    tracker.see({"engagement": "low"})          # this turn's readings, before choosing
    p = tracker.probabilities()                 # (A,)
    tracker.advance(a, "RR")                    # the action index taken and its outcome
    # the propensity of each logged turn of ONE session (rows as pwdsim.data.logs reads them:
    # rate, difficulty, followed_up, response, engagement and sensor columns):
    policy.propensities(rows)                   # [float, ...]

``outcome_of(followed_up, response)`` maps a log row to NF, RR, IR, NR. A log written under a
policy file has two more columns: ``policy`` (its ``ref``) and ``propensity`` (the probability
the policy gave the action taken, at that turn).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Any

from pwdsim.errors import PolicyError
from pwdsim.policy.positions import json_positions

FORMAT = "pwdsim-policy"
VERSION = 1
KINDS = ("constant", "last-outcome", "engagement", "turn-engagement", "belief")
#: Kinds that condition on the engagement level, which a blind robot cannot see.
NEEDS_ENGAGEMENT = ("engagement", "turn-engagement")
#: The last outcome a robot has seen (``pwdsim.sim.model.mdp.STATES``; a test checks).
OUTCOMES = ("Q", "NF", "RR", "IR", "NR")
#: What a turn can end with, in the filter's order (``OUTCOMES`` without Q).
TURN_OUTCOMES = OUTCOMES[1:]
#: A response (None: no follow-up asked) -> the outcome.
RESPONSE_OUTCOME = {None: "NF", "relevant": "RR", "irrelevant": "IR", "none": "NR"}
DIFFICULTIES = ("easy", "moderate", "difficult")
LETTERS = {"easy": "E", "moderate": "M", "difficult": "D"}
#: The log's two columns of a turn played under a policy file.
POLICY_COLUMN, PROPENSITY_COLUMN = "policy", "propensity"
#: The readings key an engagement policy reads the level from, unless the file names another.
ENGAGEMENT_READING = "engagement"
#: How far a row of probabilities may be from summing to 1 (as profiles' rows).
SUM_TOLERANCE = 1e-9
ID_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.:-]*$")
FIELDS = ("format", "version", "id", "kind", "description", "levels", "actions", "turns",
          "explore", "engagement_from", "rule", "filter", "provenance")


def outcome_of(followed_up: bool, response: str | None) -> str:
    """The outcome of a turn (NF, RR, IR, NR) from a log row's ``followed_up`` and ``response``."""
    return "NF" if not followed_up else RESPONSE_OUTCOME[response]


@dataclass(frozen=True, eq=False)
class BeliefFilter:
    """A belief policy's Bayes filter and rule. E levels, A actions, T planned turns.

    ``start`` (E,); ``kernel`` (E, A, 4, E) P(outcome, next level | level, action) over
    ``TURN_OUTCOMES``; ``sensors`` name -> (E, E) P(reading | level); ``alphas[t]`` (n_t, E)
    and ``choices[t]`` (n_t,) indices into the policy's distinct choices."""

    start: Any
    kernel: Any
    sensors: dict[str, Any]
    alphas: list[Any]
    choices: list[list[int]]


@dataclass(frozen=True, eq=False)
class Policy:
    """A loaded, checked policy file. ``distributions`` holds each distinct choice as a tuple
    of A base probabilities (before exploration); ``table`` maps a case to its index there:
    constant -> int; last-outcome -> {outcome: int}; engagement -> {level: int};
    turn-engagement -> [{level: int}] per turn; belief -> None (``filter.choices``)."""

    id: str
    kind: str
    description: str
    levels: tuple[str, ...]
    actions: tuple[tuple[float, str], ...]
    turns: int | None
    explore: float
    engagement_from: str
    distributions: tuple[tuple[float, ...], ...]
    table: Any
    filter: BeliefFilter | None
    provenance: dict[str, Any]
    sha256: str
    path: str = ""
    document: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def ref(self) -> str:
        """What the log's ``policy`` column holds: ``ID@sha256:HEX`` (the file's bytes)."""
        return f"{self.id}@sha256:{self.sha256}"

    @property
    def requires(self) -> tuple[str, ...]:
        """What the robot must sense: ``("engagement",)`` for engagement kinds."""
        return ("engagement",) if self.kind in NEEDS_ENGAGEMENT else ()

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    def action_label(self, a: int) -> str:
        """Action ``a`` as the paper writes it, ``[1.0, M]``."""
        rate, difficulty = self.actions[a]
        return f"[{rate:.1f}, {LETTERS[difficulty]}]"

    def action_index(self, rate: float, difficulty: str) -> int:
        """The index of (rate, difficulty); ``PolicyError`` if the action set lacks it."""
        for a, (r, d) in enumerate(self.actions):
            if d == difficulty and math.isclose(r, float(rate), rel_tol=0, abs_tol=1e-9):
                return a
        labels = ", ".join(map(self.action_label, range(self.n_actions)))
        raise PolicyError(f"[{rate}, {difficulty}] is not in the action set of policy "
                          f"{self.id!r} ({labels})")

    # -- what the robot conditions on -> each action's probability

    def choice(self, turn: int, last_outcome: str = "Q", engagement: str | None = None,
               belief=None) -> int:
        """The index into ``distributions`` of the case (``turn`` 1-based)."""
        kind = self.kind
        if kind == "constant":
            return self.table
        if kind == "last-outcome":
            if last_outcome not in OUTCOMES:
                raise PolicyError(f"unknown last outcome {last_outcome!r}; use one of "
                                  f"{', '.join(OUTCOMES)}")
            return self.table[last_outcome]
        if kind == "belief":
            if belief is None:
                raise PolicyError(f"policy {self.id!r} chooses from a belief; give one "
                                  "(policy.tracker() keeps it)")
            return self._belief_choice(turn, belief)
        if engagement is None:
            raise PolicyError(f"policy {self.id!r} conditions on the engagement level, which "
                              f"this turn's readings do not give (readings "
                              f"{{{self.engagement_from!r}: LEVEL}}, from a sensor); a robot "
                              "without one needs a belief or last-outcome policy")
        if engagement not in self.levels:
            raise PolicyError(f"unknown engagement level {engagement!r}; use one of "
                              f"{', '.join(self.levels)}")
        if kind == "engagement":
            return self.table[engagement]
        return self.table[min(turn, len(self.table)) - 1][engagement]

    def _belief_choice(self, turn: int, belief) -> int:
        import numpy as np

        f = self.filter
        t = min(turn, len(f.alphas)) - 1
        return f.choices[t][int(np.argmax(f.alphas[t] @ belief))]

    def probabilities(self, turn: int = 1, last_outcome: str = "Q",
                      engagement: str | None = None, belief=None) -> tuple[float, ...]:
        """Each action's probability (A,) at ``turn`` (1-based) given the last outcome (Q at a
        session's first turn), the engagement level (engagement kinds) or the belief (E,)
        (belief kind): ``(1 - explore) * rule + explore / A``."""
        return self.mix(self.choice(turn, last_outcome, engagement, belief))

    def mix(self, choice: int) -> tuple[float, ...]:
        """The probabilities (A,) of distinct choice ``choice`` with exploration mixed in."""
        base, eps = self.distributions[choice], self.explore
        if eps == 0:
            return base
        even = eps / len(base)
        return tuple((1.0 - eps) * p + even for p in base)

    # -- the filter (belief kind)

    def start_belief(self):
        """The belief (E,) at a session's first turn (a copy)."""
        return self._filter().start.copy()

    def update_belief(self, belief, action: int, outcome: str):
        """Bayes' rule after ``action`` ended in ``outcome`` (NF, RR, IR, NR):
        ``b'(e') = sum_e b(e) kernel[e, a, o, e'] / P(o)``; unchanged where P(o) is 0
        (as ``pwdsim.sim.model.pomdp.update``, computed the same way)."""
        joint = belief @ self._filter().kernel[:, action, TURN_OUTCOMES.index(outcome), :]
        p = float(joint.sum())
        return joint / p if p > 0 else belief

    def read(self, belief, readings: dict | None):
        """The belief after this turn's readings of the filter's sensors (others ignored):
        ``b(e) ∝ b(e) P(reading | e)`` for each, in the filter's sensor order."""
        f = self._filter()
        for name, rows in f.sensors.items():
            value = (readings or {}).get(name)
            if value is None:
                continue
            if value not in self.levels:
                raise PolicyError(f"reading {name}: {value!r} is not a level; use one of "
                                  f"{', '.join(self.levels)}")
            joint = belief * rows[:, self.levels.index(value)]
            p = float(joint.sum())
            belief = joint / p if p > 0 else belief
        return belief

    def _filter(self) -> BeliefFilter:
        if self.filter is None:
            raise PolicyError(f"policy {self.id!r} ({self.kind}) keeps no belief")
        return self.filter

    def tracker(self) -> Tracker:
        """What the robot knows at a session's start: turn 1, last outcome Q, the start belief."""
        return Tracker(self)

    def propensities(self, rows) -> list[float]:
        """The probability this policy gives each logged turn's action, for the rows (dicts as
        ``pwdsim.data.logs`` reads them) of one session in turn order."""
        tracker, out = self.tracker(), []
        for row in rows:
            readings = {k: row.get(k) for k in (self.engagement_from, ENGAGEMENT_READING,
                                                *(self.filter.sensors if self.filter else ()))
                        if row.get(k) not in (None, "")}
            tracker.see(readings)
            a = self.action_index(float(row["rate"]), row["difficulty"])
            out.append(tracker.probabilities()[a])
            tracker.advance(a, outcome_of(bool(row["followed_up"]), row.get("response") or None))
        return out


class Tracker:
    """One session as the policy sees it: ``turn`` (1-based), ``last_outcome``, the
    ``engagement`` of this turn's readings, and the ``belief`` (belief kind)."""

    def __init__(self, policy: Policy) -> None:
        self.policy = policy
        self.turn = 1
        self.last_outcome = "Q"
        self.engagement: str | None = None
        self.belief = policy.start_belief() if policy.kind == "belief" else None

    def see(self, readings: dict | None) -> None:
        """This turn's readings (sensor name -> level), before the robot chooses."""
        p = self.policy
        self.engagement = (readings or {}).get(p.engagement_from)
        if self.belief is not None:
            self.belief = p.read(self.belief, readings)

    def choice(self) -> int:
        return self.policy.choice(self.turn, self.last_outcome, self.engagement, self.belief)

    def probabilities(self) -> tuple[float, ...]:
        """Each action's probability (A,) now."""
        return self.policy.mix(self.choice())

    def advance(self, action: int, outcome: str) -> None:
        """The turn ended: ``action`` (an index) was taken and ended in ``outcome``."""
        if outcome not in TURN_OUTCOMES:
            raise PolicyError(f"unknown outcome {outcome!r}; use one of {', '.join(TURN_OUTCOMES)}")
        if self.belief is not None:
            self.belief = self.policy.update_belief(self.belief, action, outcome)
        self.turn += 1
        self.last_outcome = outcome
        self.engagement = None


# -- reading and checking


def load_policy(path: str | FilePath) -> Policy:
    """Read and check the policy file at ``path``; ``PolicyError`` with one
    ``FILE:LINE:COL: error: ...`` line a problem."""
    name = str(path)
    try:
        raw = FilePath(path).read_bytes()
    except OSError as exc:
        raise PolicyError(problems=[f"{name}: error: cannot read the policy file: "
                                    f"{exc.strerror or exc}"]) from None
    return parse_policy(raw, name)


def parse_policy(raw: bytes, name: str = "<policy>") -> Policy:
    """The policy file whose bytes are ``raw`` (``name`` for messages)."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise PolicyError(problems=[f"{name}:{line}:{col}: error: a byte that is not UTF-8; "
                                    "save the file as UTF-8"]) from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PolicyError(problems=[f"{name}:{exc.lineno}:{exc.colno}: error: not valid JSON: "
                                    f"{exc.msg}"]) from None
    checker = _Checker(name, doc, lambda: json_positions(text))
    policy = checker.policy(hashlib.sha256(raw).hexdigest())
    if checker.problems:
        raise PolicyError(problems=checker.problems)
    return policy


class _Checker:
    """Checks a parsed document field by field, collecting ``FILE:LINE:COL`` lines."""

    def __init__(self, name: str, doc: Any, positions) -> None:
        """``positions()`` gives the document's positions (scanned only when a problem is
        found: a valid file is read at ``json``'s speed)."""
        self.name, self.doc, self._positions = name, doc, positions
        self.positions: dict | None = None
        self.problems: list[str] = []
        self.choices: list[tuple[float, ...]] = []

    def fail(self, path: tuple, message: str) -> None:
        if self.positions is None:
            self.positions = self._positions()
        for end in range(len(path), -1, -1):
            if path[:end] in self.positions:
                line, col = self.positions[path[:end]]
                break
        where = ".".join(str(p) for p in path)
        self.problems.append(f"{self.name}:{line}:{col}: error: "
                             f"{where + ': ' if where else ''}{message}")

    def policy(self, sha256: str) -> Policy | None:
        doc = self.doc
        if not isinstance(doc, dict):
            self.fail((), "a policy file is a JSON object; see docs/robot.md")
            return None
        for key in doc:
            if key not in FIELDS:
                self.fail((key,), f"unknown field; the fields are {', '.join(FIELDS)}")
        for key in ("format", "version", "id", "kind", "levels", "actions", "rule"):
            if key not in doc:
                self.fail((), f"the field {key!r} is missing; see docs/robot.md")
        if self.problems:
            return None
        if doc["format"] != FORMAT:
            self.fail(("format",), f"not a policy file: format must be {FORMAT!r}")
        if doc["version"] != VERSION or isinstance(doc["version"], bool):
            self.fail(("version",), f"version {doc['version']!r} is not known to this pwdsim "
                                    f"(it reads version {VERSION}); upgrade pwdsim")
        pid = doc["id"]
        if not isinstance(pid, str) or not ID_PATTERN.match(pid):
            self.fail(("id",), "an id is letters, digits and - _ . : (a name for logs)")
        kind = doc["kind"]
        if kind not in KINDS:
            self.fail(("kind",), f"unknown kind {kind!r}; use one of {', '.join(KINDS)}")
            return None
        levels = self.levels()
        actions = self.actions()
        turns = doc.get("turns")
        if turns is not None and (isinstance(turns, bool) or not isinstance(turns, int)
                                  or turns < 1):
            self.fail(("turns",), "turns is a whole number from 1, or null")
            turns = None
        explore = doc.get("explore", 0.0)
        if isinstance(explore, bool) or not isinstance(explore, int | float) or not (
                0 <= explore < 1):
            self.fail(("explore",), "explore is a number from 0 up to (not including) 1")
            explore = 0.0
        source = doc.get("engagement_from", ENGAGEMENT_READING)
        if not isinstance(source, str) or not source:
            self.fail(("engagement_from",), "the name of a reading (a sensor), as text")
        provenance = doc.get("provenance", {})
        if not isinstance(provenance, dict):
            self.fail(("provenance",), "an object (profile, settings, seed, pwdsim, created)")
        description = doc.get("description", "")
        if not isinstance(description, str):
            self.fail(("description",), "text")
        if levels is None or actions is None:
            return None
        table, belief = self.rule(kind, levels, len(actions), turns)
        if kind != "belief" and "filter" in doc:
            self.fail(("filter",), f"only a belief policy has a filter (this one is {kind})")
        return Policy(pid, kind, description, levels, actions, turns, float(explore), source,
                      tuple(self.choices), table, belief, provenance, sha256, self.name, doc)

    def levels(self) -> tuple[str, ...] | None:
        levels = self.doc["levels"]
        if (not isinstance(levels, list) or not levels
                or not all(isinstance(x, str) and x for x in levels)):
            self.fail(("levels",), "a list of level names, most engaged first")
            return None
        if len(set(levels)) != len(levels):
            self.fail(("levels",), "a level is named twice")
            return None
        return tuple(levels)

    def actions(self) -> tuple[tuple[float, str], ...] | None:
        actions = self.doc["actions"]
        if not isinstance(actions, list) or not actions:
            self.fail(("actions",), 'a list of {"rate": R, "difficulty": D}')
            return None
        out = []
        for i, item in enumerate(actions):
            if not isinstance(item, dict) or set(item) != {"rate", "difficulty"}:
                self.fail(("actions", i), 'an action is {"rate": R, "difficulty": D}')
                continue
            rate, difficulty = item["rate"], item["difficulty"]
            if isinstance(rate, bool) or not isinstance(rate, int | float) or not 0 <= rate <= 1:
                self.fail(("actions", i, "rate"), "a rate is a probability, 0 to 1")
                continue
            if difficulty not in DIFFICULTIES:
                self.fail(("actions", i, "difficulty"),
                          f"unknown difficulty {difficulty!r}; use {', '.join(DIFFICULTIES)}")
                continue
            out.append((float(rate), difficulty))
        return tuple(out) if len(out) == len(actions) else None

    def choice(self, value: Any, path: tuple, n_actions: int) -> int:
        """The index of ``value``'s distribution in ``self.choices`` (0 after an error)."""
        if isinstance(value, int) and not isinstance(value, bool):
            if not 0 <= value < n_actions:
                self.fail(path, f"action {value} is not in the action set (0 to {n_actions - 1})")
                return 0
            probs = tuple(1.0 if a == value else 0.0 for a in range(n_actions))
        elif isinstance(value, list):
            if len(value) != n_actions or not all(
                    isinstance(p, int | float) and not isinstance(p, bool) and p >= 0
                    for p in value):
                self.fail(path, f"a stochastic rule is a list of {n_actions} probabilities, "
                                "one per action")
                return 0
            if abs(math.fsum(value) - 1.0) > SUM_TOLERANCE:
                self.fail(path, f"the probabilities sum to {math.fsum(value):.6g}, not 1")
                return 0
            probs = tuple(float(p) for p in value)
        else:
            self.fail(path, "a choice is an action index, or a list of probabilities per action")
            return 0
        if probs not in self.choices:
            self.choices.append(probs)
        return self.choices.index(probs)

    def keyed(self, value: Any, path: tuple, keys: tuple[str, ...], n_actions: int) -> dict:
        if not isinstance(value, dict):
            self.fail(path, f"an object with a choice for each of {', '.join(keys)}")
            return {k: 0 for k in keys}
        for key in value:
            if key not in keys:
                self.fail((*path, key), f"unknown case {key!r}; the cases are {', '.join(keys)}")
        missing = [k for k in keys if k not in value]
        if missing:
            self.fail(path, f"no choice for {', '.join(missing)}; give one for each of "
                            f"{', '.join(keys)}")
        return {k: self.choice(value.get(k, 0), (*path, k), n_actions) for k in keys}

    def rule(self, kind: str, levels: tuple[str, ...], n_actions: int, turns: int | None):
        rule, path = self.doc["rule"], ("rule",)
        if kind == "constant":
            return self.choice(rule, path, n_actions), None
        if kind == "last-outcome":
            return self.keyed(rule, path, OUTCOMES, n_actions), None
        if kind == "engagement":
            return self.keyed(rule, path, levels, n_actions), None
        if kind == "turn-engagement":
            if not isinstance(rule, list) or not rule:
                self.fail(path, "a list with an object per turn (turn 1 first)")
                return [], None
            if turns is not None and len(rule) != turns:
                self.fail(path, f"{len(rule)} turns of rules for a policy of {turns} turns")
            return [self.keyed(r, (*path, t), levels, n_actions) for t, r in enumerate(rule)], None
        return None, self.belief(rule, levels, n_actions, turns)

    def belief(self, rule: Any, levels: tuple[str, ...], n_actions: int, turns: int | None):
        import numpy as np

        n_e, path = len(levels), ("rule",)
        if not isinstance(rule, dict) or set(rule) != {"alphas", "choices"}:
            self.fail(path, 'a belief rule is {"alphas": [...], "choices": [...]}')
            return None
        alphas, choices = rule["alphas"], rule["choices"]
        if not isinstance(alphas, list) or not alphas or not isinstance(choices, list) or len(
                choices) != len(alphas):
            self.fail(path, "alphas and choices are lists with one entry per turn, as long as "
                            "each other")
            return None
        if turns is not None and len(alphas) != turns:
            self.fail((*path, "alphas"), f"{len(alphas)} turns of alpha-vectors for a policy of "
                                         f"{turns} turns")
        arrays, indices = [], []
        for t, (vectors, picks) in enumerate(zip(alphas, choices, strict=True)):
            if not isinstance(vectors, list) or not vectors or not self.numbers(
                    vectors, (*path, "alphas", t), (len(vectors), n_e)):
                self.fail((*path, "alphas", t), f"a list of alpha-vectors of {n_e} numbers each")
                return None
            if not isinstance(picks, list) or len(picks) != len(vectors):
                self.fail((*path, "choices", t), f"one choice per alpha-vector ({len(vectors)})")
                return None
            arrays.append(np.array(vectors, dtype=np.float64))
            indices.append([self.choice(c, (*path, "choices", t, i), n_actions)
                            for i, c in enumerate(picks)])
        f = self.doc.get("filter")
        fp = ("filter",)
        if not isinstance(f, dict) or not {"start", "kernel"} <= set(f) or not set(f) <= {
                "start", "kernel", "sensors"}:
            self.fail(fp, 'a belief policy needs its filter: {"start": [...], "kernel": [...], '
                          '"sensors": {...} (optional)}')
            return None
        start, kernel = f["start"], f["kernel"]
        if not self.numbers(start, (*fp, "start"), (n_e,)) or not self.distribution(
                start, (*fp, "start")):
            return None
        if not self.numbers(kernel, (*fp, "kernel"), (n_e, n_actions, len(TURN_OUTCOMES), n_e)):
            self.fail((*fp, "kernel"), f"P(outcome, next level | level, action): {n_e} × "
                                       f"{n_actions} × {len(TURN_OUTCOMES)} × {n_e} numbers")
            return None
        for e in range(n_e):
            for a in range(n_actions):
                total = math.fsum(math.fsum(row) for row in kernel[e][a])
                if abs(total - 1.0) > SUM_TOLERANCE or any(p < 0 for r in kernel[e][a] for p in r):
                    self.fail((*fp, "kernel", e, a), f"level {levels[e]}, action {a}: a "
                                                     f"distribution over (outcome, next level), "
                                                     f"summing to 1 (it sums to {total:.6g})")
                    return None
        sensors = {}
        for sname, rows in (f.get("sensors") or {}).items():
            sp = (*fp, "sensors", sname)
            if not self.numbers(rows, sp, (n_e, n_e)):
                self.fail(sp, f"P(reading | level): {n_e} rows of {n_e} numbers")
                return None
            if not all(self.distribution(r, (*sp, e)) for e, r in enumerate(rows)):
                return None
            sensors[sname] = np.array(rows, dtype=np.float64)
        return BeliefFilter(np.array(start, dtype=np.float64),
                            np.ascontiguousarray(np.array(kernel, dtype=np.float64)), sensors,
                            arrays, indices)

    def numbers(self, value: Any, path: tuple, shape: tuple[int, ...]) -> bool:
        """Whether ``value`` is nested lists of finite numbers of ``shape``."""
        if not shape:
            return (isinstance(value, int | float) and not isinstance(value, bool)
                    and math.isfinite(value))
        return (isinstance(value, list) and len(value) == shape[0]
                and all(self.numbers(v, (*path, i), shape[1:]) for i, v in enumerate(value)))

    def distribution(self, row: list, path: tuple) -> bool:
        if any(p < 0 for p in row) or abs(math.fsum(row) - 1.0) > SUM_TOLERANCE:
            self.fail(path, f"a distribution: numbers from 0 summing to 1 (these sum to "
                            f"{math.fsum(row):.6g})")
            return False
        return True


def policy_text(document: dict[str, Any]) -> str:
    """A policy document as the file's text: two-space indent, a list of numbers or short
    values on one line, numbers as Python writes them (they read back bit for bit), a newline
    at the end."""
    def dump(value: Any, indent: str) -> str:
        inner = indent + "  "
        if isinstance(value, dict) and value:
            items = [f"{inner}{json.dumps(k, ensure_ascii=False)}: {dump(v, inner)}"
                     for k, v in value.items()]
            return "{\n" + ",\n".join(items) + "\n" + indent + "}"
        if isinstance(value, list) and value and any(isinstance(v, dict | list) for v in value):
            return "[\n" + ",\n".join(inner + dump(v, inner) for v in value) + "\n" + indent + "]"
        return json.dumps(value, ensure_ascii=False)

    return dump(document, "") + "\n"


def draw_action(probabilities: tuple[float, ...], rng) -> int:
    """An action index drawn from ``probabilities`` (A,) with ``rng`` (a
    ``numpy.random.Generator``): no draw when one action has probability 1 (a deterministic
    rule takes no randomness, so it plays as the simulator's policy does); else one uniform,
    the first action whose cumulative probability exceeds it (the last forced to 1.0)."""
    if 1.0 in probabilities:
        return probabilities.index(1.0)
    u, total = rng.random(), 0.0
    last = max(a for a, p in enumerate(probabilities) if p > 0)
    for a, p in enumerate(probabilities):
        total += p
        if u < total or a == last:
            return a
    return last  # pragma: no cover - the loop returns at ``last``


#: The spawn key's first word of a robot's sessions (replicas use (k,), shown sessions 2^32-1).
ROBOT_KEY = 2**32 - 2
#: The streams of a robot's session: its choices (exploration), whether it follows up (the
#: rate's draw), and which question of the bank it asks.
CHOICE_STREAM, ASK_STREAM, QUESTION_STREAM = 0, 1, 2


def robot_generator(seed: int, k: int, stream: int):
    """The generator of ``stream`` of a robot's session ``k`` (0-based, in the order started)
    of root seed ``seed``: ``SeedSequence(entropy=seed, spawn_key=(ROBOT_KEY, k, stream))``, so
    each depends only on the seed, k and the stream, apart from every replica's."""
    import numpy as np

    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise PolicyError(f"a seed is a non-negative whole number, not {seed!r}")
    return np.random.Generator(np.random.PCG64(
        np.random.SeedSequence(entropy=seed, spawn_key=(ROBOT_KEY, int(k), int(stream)))))


def turn_reward(settings: dict | None, difficulty: str, outcome: str) -> float | None:
    """The paper's reward of a turn from a settings document (a policy's
    ``provenance["settings"]``: ``rewards`` and ``difficulty_values``), or None without one."""
    try:
        key = {"NF": "no_follow_up", "RR": "relevant", "IR": "irrelevant", "NR": "none"}[outcome]
        rule = settings["rewards"][key]
        return float(rule["base"]) + float(rule["per_difficulty"]) * float(
            settings["difficulty_values"][difficulty])
    except (KeyError, TypeError, ValueError):
        return None
