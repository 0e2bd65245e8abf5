"""The robot runtime: a policy file played turn by turn by a robot's dialogue manager.

::

    from pwdsim.robot import Robot
    robot = Robot.load("mrs-k.policy.json", seed=7, log="mrs-k.log.csv",
                       questions=["general", "mrs-k.questions.yaml"])
    session = robot.start_session(person="mrs-k")
    step = session.next(readings=None)   # the action: step.ask, step.rate, step.difficulty,
                                         # step.propensity, step.question, step.reason
    session.record("relevant")           # relevant | irrelevant | none, or None: no follow-up
    ...
    session.close()

A turn is ``next`` then ``record``; any other order is refused with a ``PolicyError`` saying
what to call instead, and the session goes on. ``readings`` (sensor name -> level, this
turn's, before the robot chooses) feed a policy that conditions on engagement (its
``engagement_from`` reading, ``engagement`` by default: a sensor or an observer naming the
level) and a belief policy's filter sensors. A policy that conditions on engagement needs
that reading every turn: a robot loaded with ``sensors=()`` (blind) or with sensors that do
not include it is refused at load, with the reason; one loaded without ``sensors`` is refused
at the turn whose readings lack it.

Randomness: session k (0-based, in the order this robot started them) draws its exploration,
whether it follows up (with probability the rate) and its questions from three streams of the
seed (``pwdsim.policy.format.robot_generator``): the same seed gives the same choices, and the
choices are those ``pwdsim simulate --policy`` makes on the same seed.

Each recorded turn is one line appended to the log (``pwdsim.robot.logfile``): pwdsim's log
columns plus ``policy`` and ``propensity``, written before ``record`` returns (and forced to
the disk with ``fsync=True``). What
``followed_up`` and ``response`` say is what ``record`` was told: a dialogue manager that did not
ask the follow-up ``step.ask`` suggested records None.

Imports neither numba nor scipy, nor any of pwdsim's simulation: numpy, the policy format and
the log format only (tested in a fresh process).
"""

from __future__ import annotations

import datetime
from dataclasses import asdict, dataclass
from pathlib import Path

from pwdsim.errors import PolicyError
from pwdsim.policy.format import (
    ASK_STREAM,
    CHOICE_STREAM,
    QUESTION_STREAM,
    Policy,
    draw_action,
    load_policy,
    outcome_of,
    robot_generator,
    turn_reward,
)

RESPONSES = ("relevant", "irrelevant", "none")


@dataclass(frozen=True)
class Step:
    """The robot's action at a turn. ``action`` its index in the policy's action set,
    ``label`` as the paper writes it; ``ask`` whether to ask the follow-up (drawn with
    probability ``rate``); ``propensity`` the probability the policy gave this action;
    ``question`` and ``topic`` from the bank (None without one, or when every question of the
    difficulty was asked this session); ``reason`` what the robot chose from, in words;
    ``belief`` (belief policies) the belief over ``levels`` it chose from."""

    session: str
    turn: int
    action: int
    label: str
    rate: float
    difficulty: str
    ask: bool
    propensity: float
    question: str | None
    topic: str | None
    reason: str
    engagement: str | None
    belief: tuple[float, ...] | None

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Recorded:
    """A recorded turn: its ``outcome`` (NF, RR, IR, NR), the paper's ``reward`` of it and
    the session's running ``score`` (None when the policy file records no rewards)."""

    turn: int
    outcome: str
    reward: float | None
    score: float | None


class Robot:
    """A loaded policy, the log it writes and the question banks it asks from."""

    def __init__(self, policy: Policy, *, seed: int = 0, log=None, questions=(),
                 sensors: tuple[str, ...] | None = None, fsync: bool = False) -> None:
        from pwdsim.robot.logfile import TurnLog

        self.policy, self.seed = policy, seed
        robot_generator(seed, 0, 0)  # checks the seed now
        self.sensors = None if sensors is None else tuple(sensors)
        if policy.requires and self.sensors is not None and (
                policy.engagement_from not in self.sensors):
            have = ", ".join(self.sensors) if self.sensors else "none: a blind robot"
            raise PolicyError(
                f"policy {policy.id!r} ({policy.kind}) conditions on the engagement level, read "
                f"each turn as {policy.engagement_from!r}; this robot's sensors are {have}. "
                "Give it that sensor, or export a belief or last-outcome policy, which need "
                "none (pwdsim export PROFILE --policy belief)")
        self.questions = tuple(questions or ())
        columns = tuple(dict.fromkeys([*(self.sensors or ()),
                                       *(policy.filter.sensors if policy.filter else ())]))
        self.log = None if log is None else TurnLog(log, columns, fsync)
        self.started = 0
        self.current: Session | None = None

    @classmethod
    def load(cls, path: str | Path, *, seed: int = 0, log: str | Path | None = None,
             questions=None, sensors: tuple[str, ...] | None = None,
             fsync: bool = False) -> Robot:
        """The robot of the policy file at ``path``; ``log`` the session log to append to;
        ``questions`` question banks (paths, or ``"general"``); ``sensors`` the readings the
        robot has (None: not declared; ``()``: none); ``fsync`` each turn forced to the disk
        (a power cut loses no recorded turn; about 5 ms a turn). ``PolicyError`` (or
        ``QuestionsError``) with ``FILE:LINE:COL`` for a bad file, and for a policy this robot
        cannot play."""
        bank = ()
        if questions:
            from pwdsim.robot.questions import load_questions

            bank = load_questions(questions)
        return cls(load_policy(path), seed=seed, log=log, questions=bank, sensors=sensors,
                   fsync=fsync)

    @property
    def notes(self) -> list[str]:
        """What opening the log repaired (an incomplete last line dropped)."""
        return [] if self.log is None else list(self.log.notes)

    def start_session(self, person: str = "", session: str | None = None) -> Session:
        """A new session with ``person``; ``session`` its id in the log (by default the UTC
        time it started). Refused while another session is open."""
        if self.current is not None and not self.current.closed:
            raise PolicyError(f"session {self.current.id!r} is still open; close it "
                              "(session.close(), or {\"session\": \"end\"}) before starting "
                              "another")
        sid = session or datetime.datetime.now(datetime.timezone.utc).strftime(
            "%Y-%m-%dT%H:%M:%SZ") + f"-{self.started + 1}"
        self.current = Session(self, str(person), str(sid), self.started)
        self.started += 1
        return self.current

    def close(self) -> None:
        """Close the open session (if any) and the log."""
        if self.current is not None and not self.current.closed:
            self.current.close()
        if self.log is not None:
            self.log.close()


class Session:
    """One session: ``next`` and ``record`` in turn, then ``close``."""

    def __init__(self, robot: Robot, person: str, sid: str, k: int) -> None:
        from pwdsim.robot.questions import QuestionPicker

        self.robot, self.person, self.id = robot, person, sid
        policy = robot.policy
        self.tracker = policy.tracker()
        self.choices = robot_generator(robot.seed, k, CHOICE_STREAM)
        self.asks = robot_generator(robot.seed, k, ASK_STREAM)
        self.picker = QuestionPicker(robot.questions, robot_generator(robot.seed, k,
                                                                      QUESTION_STREAM))
        self.pending: Step | None = None
        self.readings: dict[str, str] = {}
        self.closed = False
        self.score: float | None = 0.0
        self.turns = 0

    @property
    def turn(self) -> int:
        """The turn the robot is at (1-based)."""
        return self.tracker.turn

    def next(self, readings: dict | None = None) -> Step:
        """The robot's action at this turn, from this turn's ``readings``."""
        self._open()
        policy = self.robot.policy
        if self.pending is not None:
            raise PolicyError(f"turn {self.pending.turn} is waiting for its response: record it "
                              "first (session.record(RESPONSE), or {\"response\": ...})")
        readings = self._checked(readings)
        if policy.requires and policy.engagement_from not in readings:
            raise PolicyError(
                f"policy {policy.id!r} ({policy.kind}) conditions on the engagement level, and "
                f"this turn has no reading {policy.engagement_from!r}: give readings "
                f"{{{policy.engagement_from!r}: LEVEL}} from a sensor each turn (levels "
                f"{', '.join(policy.levels)}); a robot without one needs a belief or "
                "last-outcome policy")
        self.tracker.see(readings)
        probs = self.tracker.probabilities()
        a = draw_action(probs, self.choices)
        rate, difficulty = policy.actions[a]
        ask = bool(self.asks.random() < rate)
        question = self.picker.pick(difficulty) if ask else None
        self.readings = readings
        belief = self.tracker.belief
        self.pending = Step(
            self.id, self.turn, a, policy.action_label(a), rate, difficulty, ask, probs[a],
            question.text if question else None, question.topic if question else None,
            self._reason(), self.tracker.engagement,
            None if belief is None else tuple(float(x) for x in belief))
        return self.pending

    def record(self, response: str | None) -> Recorded:
        """What the person did after this turn's action: ``relevant``, ``irrelevant``,
        ``none`` (no answer), or None when no follow-up was asked. Logged before it returns."""
        self._open()
        step = self.pending
        if step is None:
            raise PolicyError(f"no action is waiting for a response at turn {self.turn}: ask "
                              "for one first (session.next(), or {\"readings\": {...}})")
        if response is not None and response not in RESPONSES:
            raise PolicyError(f"unknown response {response!r}; use relevant, irrelevant, none "
                              "(no answer), or null when no follow-up was asked")
        outcome = outcome_of(response is not None, response)
        policy = self.robot.policy
        if self.robot.log is not None:
            record = {"person": self.person, "session": self.id, "turn": step.turn,
                      "engagement": self.readings.get("engagement"), "rate": step.rate,
                      "difficulty": step.difficulty, "followed_up": response is not None,
                      "response": response, "policy": policy.ref, "propensity": step.propensity,
                      **{k: v for k, v in self.readings.items() if k != "engagement"}}
            self.robot.log.write(record)
        self.tracker.advance(step.action, outcome)
        self.pending = None
        self.turns += 1
        reward = turn_reward(policy.provenance.get("settings"), step.difficulty, outcome)
        self.score = None if reward is None or self.score is None else self.score + reward
        return Recorded(step.turn, outcome, reward, self.score)

    def close(self) -> int:
        """End the session; a turn chosen but not recorded is dropped (not logged). The number
        of turns recorded."""
        self._open()
        self.closed = True
        self.pending = None
        return self.turns

    def _open(self) -> None:
        if self.closed:
            raise PolicyError(f"session {self.id!r} is closed; start a new one "
                              "(robot.start_session(), or {\"session\": \"start\"})")

    def _checked(self, readings) -> dict[str, str]:
        if readings is None:
            return {}
        if not isinstance(readings, dict):
            raise PolicyError("readings are an object: sensor name -> level, such as "
                              '{"camera": "low"}')
        policy, sensors = self.robot.policy, self.robot.sensors
        out = {}
        for name, value in readings.items():
            if sensors is not None and name not in sensors:
                raise PolicyError(f"reading {name!r}: this robot has no such sensor (its "
                                  f"sensors: {', '.join(sensors) or 'none'})")
            if value is None:
                continue
            if value not in policy.levels:
                raise PolicyError(f"reading {name!r}: {value!r} is not an engagement level; "
                                  f"use {', '.join(policy.levels)}")
            out[str(name)] = value
        return out

    def _reason(self) -> str:
        t, policy = self.tracker, self.robot.policy
        if policy.kind == "constant":
            return "the same action every turn"
        if policy.kind == "last-outcome":
            return f"the last outcome: {_OUTCOME_WORDS[t.last_outcome]}"
        if policy.kind == "engagement":
            return f"engagement {t.engagement}"
        if policy.kind == "turn-engagement":
            return f"turn {t.turn}, engagement {t.engagement}"
        return "belief " + " ".join(f"{lvl} {b:.2f}" for lvl, b in zip(policy.levels, t.belief,
                                                                       strict=True))


_OUTCOME_WORDS = {"Q": "the session's first question", "NF": "no follow-up",
                  "RR": "a relevant answer", "IR": "an irrelevant answer",
                  "NR": "no answer"}
