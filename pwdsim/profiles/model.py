"""The user-profile format: pydantic models of one simulated person's response probabilities.

A profile gives, for each engagement level it covers and each question difficulty, the
probabilities that the person answers a follow-up question relevantly, irrelevantly, or not at
all. These models check what one cell or one key can show on its own (types, ranges, sums,
unknown keys); the paper's modelling rules, which compare cells, live in ``pwdsim.profiles.check``.
"""

from __future__ import annotations

import datetime
import math
import re
from decimal import Decimal
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    StrictFloat,
    StrictInt,
    WithJsonSchema,
    model_serializer,
    model_validator,
)

from pwdsim.vocab import (
    DIFFICULTIES,
    ENGAGEMENT_LEVELS,
    Cognition,
    Difficulty,
    Engagement,
    Outcome,
)

#: How far a given ``none`` may be from ``1 - relevant - irrelevant`` (the three summed exactly).
SUM_TOLERANCE = 1e-9

#: A probability as a profile writes it: a real number in [0, 1]. Strict, so that neither text
#: nor a boolean can become a probability by pydantic's lax conversions.
Probability = Annotated[float, Field(strict=True, ge=0, le=1, allow_inf_nan=False)]

#: The named modelling rules a profile may waive (see ``pwdsim.profiles.check``): its own two,
#: and the two that compare it with profiles of other cognition levels.
RuleName = Literal["difficulty-order", "engagement-order", "cognition-relevant",
                   "cognition-irrelevant"]


def _rest(relevant: float, irrelevant: float) -> Decimal:
    """``1 - relevant - irrelevant``, summed exactly on the numbers as written (their shortest
    decimal form), so that 1 - 0.7 - 0.2 is 0.1 and not 0.09999999999999998."""
    return 1 - Decimal(repr(float(relevant))) - Decimal(repr(float(irrelevant)))


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


#: A range as a profile writes it: ``0.6..0.8``, low first (docs/profiles.md, Ranges).
RANGE_PATTERN = r"^\s*[0-9]*\.?[0-9]+\s*\.\.\s*[0-9]*\.?[0-9]+\s*$"
_RANGE = re.compile(r"\s*(\S+?)\s*\.\.\s*(\S+?)\s*")


class Range(_Strict):
    """A probability known to lie between ``low`` and ``high`` (both included). A single number
    is a range of width 0: ``Range(low=x, high=x)``."""

    low: Probability
    high: Probability

    @model_validator(mode="after")
    def _ordered(self) -> Range:
        if self.low > self.high:
            raise ValueError(f"the range {self.low:g}..{self.high:g} is reversed; write the lower "
                             f"number first: {self.high:g}..{self.low:g}")
        return self

    @property
    def width(self) -> float:
        return float(self.high) - float(self.low)

    @property
    def mid(self) -> float:
        """The midpoint; exactly the number itself for a range of width 0."""
        return self.low if self.low == self.high else (float(self.low) + float(self.high)) / 2

    def written(self) -> float | str:
        """As a profile writes it: the number for width 0, else ``text()``."""
        return float(self.low) if self.low == self.high else self.text()

    def text(self) -> str:
        """``0.6..0.8``, or ``0.7`` for width 0: as a profile writes it."""
        if self.low == self.high:
            return repr(float(self.low))
        return f"{float(self.low)!r}..{float(self.high)!r}"


def _range_of(value: Any) -> Any:
    """A number, or text such as ``"0.6..0.8"``, as the mapping of a ``Range``.

    A single number is checked here as ``Probability`` checks one, raising pydantic's own error
    types, so that its messages (a percentage, a decimal comma) are those of any probability."""
    from pydantic_core import PydanticCustomError

    if isinstance(value, Range):
        return value
    if isinstance(value, str) and ".." in value:
        from pwdsim.profiles.inputs import parse_number

        found = _RANGE.fullmatch(value)
        ends = [parse_number(part) for part in found.groups()] if found else None
        if ends is None or None in ends or not all(math.isfinite(e) for e in ends):
            raise ValueError("write a range as two numbers with two dots between them, low "
                             "first: 0.6..0.8" + _hint_of(value))
        if any(e < 0 for e in ends) or any(e > 1 for e in ends):
            hint = ""
            if all(0 <= e <= 100 for e in ends) and max(ends) > 1:
                hint = f"; it looks like percentages: write {ends[0] / 100:g}..{ends[1] / 100:g}"
            raise ValueError(f"{ends[0]:g}..{ends[1]:g} is out of range: both ends must be from 0 "
                             "to 1" + hint)
        return {"low": ends[0], "high": ends[1]}
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PydanticCustomError("float_type", "Input should be a valid number")
    if not math.isfinite(value):
        raise PydanticCustomError("finite_number", "Input should be a finite number")
    if value < 0:
        raise PydanticCustomError("greater_than_equal", "Input should be at least 0", {"ge": 0})
    if value > 1:
        raise PydanticCustomError("less_than_equal", "Input should be at most 1", {"le": 1})
    return {"low": value, "high": value}


def _hint_of(text: str) -> str:
    if "," in text:
        return "; use decimal points, not commas"
    if "%" in text:
        return "; write probabilities from 0 to 1, not percentages"
    return ""


#: A probability or a range of them, as a ``Rates`` field: a number (``0.7``) or ``0.6..0.8``.
ProbabilityRange = Annotated[
    Range,
    BeforeValidator(_range_of),
    WithJsonSchema({"anyOf": [
        {"type": "number", "minimum": 0, "maximum": 1},
        {"type": "string", "pattern": RANGE_PATTERN,
         "description": "A range of probabilities, low..high, e.g. 0.6..0.8."}]}),
]


class Rates(_Strict):
    """The response probabilities for one engagement level and one question difficulty."""

    # ``relevant`` and ``irrelevant`` are each a number or a range (``0.6..0.8``); ``none`` is a
    # number, only beside two numbers. As attributes, ``relevant``, ``irrelevant`` and
    # ``no_response`` are the point every command but ``pwdsim recommend`` runs: the number
    # itself, or for ranges the midpoints (scaled down together if they sum over 1), none the
    # rest. ``relevant_range`` and ``irrelevant_range`` are the ranges as written.

    relevant_range: ProbabilityRange = Field(
        alias="relevant", description="Probability of a relevant response: a number, or a range "
        "such as 0.6..0.8.")
    irrelevant_range: ProbabilityRange = Field(
        alias="irrelevant", description="Probability of an irrelevant response: a number, or a "
        "range such as 0.1..0.2.")
    none: Probability | None = Field(
        default=None,
        description="Probability of no response. Optional: it is 1 - relevant - irrelevant, "
        "and when given it must equal that. Not with ranges (it is then the rest).",
    )

    @model_validator(mode="after")
    def _sums_to_one(self) -> Rates:
        if self.is_range:
            if self.none is not None:
                raise ValueError("leave none out when relevant or irrelevant is a range: no "
                                 "response is then the rest, 1 - relevant - irrelevant")
            low = _rest(self.relevant_range.low, self.irrelevant_range.low)
            if low < -SUM_TOLERANCE:
                raise ValueError(
                    f"the lowest relevant and irrelevant rates sum to {1 - low:g}, more than 1, "
                    "so no point of these ranges is a probability; lower one of the lows")
            return self
        rest = _rest(self.relevant, self.irrelevant)
        if rest < -SUM_TOLERANCE:
            raise ValueError(
                f"relevant + irrelevant is {1 - rest:g}, more than 1; "
                "lower one of them so that they sum to at most 1"
            )
        if self.none is not None and abs(Decimal(repr(self.none)) - rest) > SUM_TOLERANCE:
            raise ValueError(
                f"relevant + irrelevant + none is {1 - rest + Decimal(repr(self.none)):g}, not 1; "
                f"none should be {max(rest, Decimal(0)):g} (or leave it out and it is computed)"
            )
        return self

    @model_serializer(mode="wrap")
    def _as_written(self, handler: Any) -> dict[str, Any]:
        """Dumped as a profile writes it: ``relevant: 0.7`` or ``relevant: 0.6..0.8``."""
        dumped = handler(self)
        out: dict[str, Any] = {key: written.written() for key, written in
                               (("relevant", self.relevant_range),
                                ("irrelevant", self.irrelevant_range))}
        if "none" in dumped:
            out["none"] = dumped["none"]
        return out

    @property
    def is_range(self) -> bool:
        """Whether ``relevant`` or ``irrelevant`` is a range of width above 0."""
        return self.relevant_range.width > 0 or self.irrelevant_range.width > 0

    def _point(self) -> tuple[float, float]:
        r, i = self.relevant_range.mid, self.irrelevant_range.mid
        if self.is_range and r + i > 1:
            return r / (r + i), i / (r + i)
        return r, i

    @property
    def relevant(self) -> float:
        """The relevant rate: the number, or the point of the ranges (see the class)."""
        return self._point()[0]

    @property
    def irrelevant(self) -> float:
        """The irrelevant rate: the number, or the point of the ranges (see the class)."""
        return self._point()[1]

    @property
    def no_response(self) -> float:
        """The probability of no response, given or computed as 1 - relevant - irrelevant."""
        if self.none is not None:
            return float(self.none)
        return max(0.0, float(_rest(self.relevant, self.irrelevant)))

    def triple(self) -> tuple[float, float, float]:
        """``(relevant, irrelevant, none)`` as floats, ``none`` filled in."""
        return (float(self.relevant), float(self.irrelevant), self.no_response)


class Level(_Strict):
    """One engagement level: the rates for each of the three question difficulties."""

    easy: Rates
    moderate: Rates
    difficult: Rates

    def rates(self, difficulty: Difficulty) -> Rates:
        return getattr(self, difficulty)


class Responses(_Strict):
    """The engagement levels a profile covers: one or more of high, medium and low."""

    high: Level | None = None
    medium: Level | None = None
    low: Level | None = None

    @model_validator(mode="after")
    def _at_least_one(self) -> Responses:
        if all(getattr(self, level) is None for level in ENGAGEMENT_LEVELS):
            raise ValueError("give at least one engagement level: high, medium or low")
        return self


class Clinical(_Strict):
    """Optional clinical description of the person the profile stands for. Not simulated."""

    mmse: Annotated[StrictInt, Field(ge=0, le=30)] | None = Field(
        default=None, description="Mini-Mental State Examination score, 0-30."
    )
    moca: Annotated[StrictInt, Field(ge=0, le=30)] | None = Field(
        default=None, description="Montreal Cognitive Assessment score, 0-30."
    )
    cdr: Literal[0, 0.5, 1, 2, 3] | None = Field(
        default=None, description="Clinical Dementia Rating global score: 0, 0.5, 1, 2 or 3."
    )
    notes: str | None = Field(default=None, description="Free-text clinical notes.")


def _exact_sum(values) -> Decimal:
    """The sum of probabilities as written (their shortest decimal forms), exactly."""
    return sum((Decimal(repr(float(v))) for v in values), Decimal(0))


class LevelDistribution(_Strict):
    """A distribution over engagement levels; levels left out are 0. Sums to 1."""

    high: Probability | None = None
    medium: Probability | None = None
    low: Probability | None = None

    def given(self) -> dict[str, float]:
        """The levels written, with their probabilities."""
        return {lvl: float(getattr(self, lvl)) for lvl in ENGAGEMENT_LEVELS
                if getattr(self, lvl) is not None}

    def vector(self, levels: tuple[str, ...]) -> tuple[float, ...]:
        """The probabilities of ``levels``, in that order (0 for a level left out)."""
        given = self.given()
        return tuple(given.get(lvl, 0.0) for lvl in levels)

    @model_validator(mode="after")
    def _sums_to_one(self):
        if type(self) is LevelDistribution:
            _check_distribution(self.given())
        return self


def _check_distribution(given: dict[str, float]) -> None:
    if not given:
        raise ValueError("give the probability of at least one engagement level (high, medium, "
                         "low); they must sum to 1")
    total = _exact_sum(given.values())
    if abs(total - 1) > SUM_TOLERANCE:
        raise ValueError(f"the probabilities sum to {total:g}, not 1; change them so that they "
                         "sum to 1 (a level left out counts as 0)")


class RangeDistribution(_Strict):
    """A distribution over engagement levels whose probabilities may be ranges (``0.6..0.8``,
    as in a response row); levels left out are 0. Single numbers sum to 1; with ranges, the
    lows sum to at most 1 and the highs to at least 1, so that some point inside sums to 1.

    ``given()`` is the point every command but ``pwdsim recommend`` runs: each level
    ``low + t (high - low)`` with the one ``t`` in [0, 1] that makes them sum to 1 (the
    midpoints when those sum to 1; the numbers themselves without ranges). ``ranges()`` is the
    ranges as written."""

    high: ProbabilityRange | None = None
    medium: ProbabilityRange | None = None
    low: ProbabilityRange | None = None

    def ranges(self) -> dict[str, Range]:
        """The levels written, with their ranges (width 0 for a number)."""
        return {lvl: getattr(self, lvl) for lvl in ENGAGEMENT_LEVELS
                if getattr(self, lvl) is not None}

    @property
    def is_range(self) -> bool:
        """Whether any level is a range of width above 0."""
        return any(r.width > 0 for r in self.ranges().values())

    def given(self) -> dict[str, float]:
        """The levels written, with their probabilities (the point, for ranges: see the class)."""
        ranges = self.ranges()
        if not any(r.width > 0 for r in ranges.values()):
            return {lvl: float(r.low) for lvl, r in ranges.items()}
        low = sum(float(r.low) for r in ranges.values())
        width = sum(r.width for r in ranges.values())
        t = min(1.0, max(0.0, (1.0 - low) / width))
        return {lvl: float(r.low) + t * r.width for lvl, r in ranges.items()}

    def vector(self, levels: tuple[str, ...]) -> tuple[float, ...]:
        """The probabilities of ``levels``, in that order (0 for a level left out)."""
        given = self.given()
        return tuple(given.get(lvl, 0.0) for lvl in levels)

    def written(self) -> dict[str, float | str]:
        """As a profile writes it: ``{"high": 0.9, "medium": "0.05..0.15"}``."""
        return {lvl: r.written() for lvl, r in self.ranges().items()}

    @model_serializer(mode="wrap")
    def _as_written(self, handler: Any) -> dict[str, Any]:
        """Dumped as a profile writes it: ``high: 0.9`` or ``high: 0.8..0.95``."""
        dumped = handler(self)
        out: dict[str, Any] = {k: v for k, v in dumped.items() if k not in ENGAGEMENT_LEVELS}
        return {**self.written(), **out}

    @model_validator(mode="after")
    def _sums_to_one(self):
        if type(self) is RangeDistribution:
            _check_range_distribution(self.ranges())
        return self


def _check_range_distribution(ranges: dict[str, Range]) -> None:
    if not any(r.width > 0 for r in ranges.values()):
        _check_distribution({lvl: float(r.low) for lvl, r in ranges.items()})
        return
    low = _exact_sum(r.low for r in ranges.values())
    high = _exact_sum(r.high for r in ranges.values())
    if low > 1 + SUM_TOLERANCE:
        raise ValueError(f"the low ends sum to {low:g}, more than 1, so no numbers inside these "
                         "ranges sum to 1; lower one of the low ends (a level left out counts "
                         "as 0)")
    if high < 1 - SUM_TOLERANCE:
        raise ValueError(f"the high ends sum to {high:g}, less than 1, so no numbers inside these "
                         "ranges sum to 1; raise one of the high ends (a level left out counts "
                         "as 0)")


class OutcomeRow(RangeDistribution):
    """The next engagement after one outcome: a distribution over levels, or one per
    difficulty asked (all three of easy, moderate and difficult). Each probability a number or
    a range (``0.6..0.8``)."""

    easy: RangeDistribution | None = None
    moderate: RangeDistribution | None = None
    difficult: RangeDistribution | None = None

    @model_validator(mode="after")
    def _one_form(self) -> OutcomeRow:
        by_difficulty = {d: getattr(self, d) for d in DIFFICULTIES if getattr(self, d) is not None}
        if by_difficulty:
            if self.ranges():
                raise ValueError("give either a distribution over levels or one per difficulty "
                                 "(easy, moderate, difficult), not both")
            missing = [d for d in DIFFICULTIES if d not in by_difficulty]
            if missing:
                raise ValueError(f"a row by difficulty needs all three; add {', '.join(missing)}")
        else:
            _check_range_distribution(self.ranges())
        return self

    @property
    def is_range(self) -> bool:
        """Whether any probability of the row (of any difficulty) is a range of width above 0."""
        if self.easy is not None:
            return any(getattr(self, d).is_range for d in DIFFICULTIES)
        return super().is_range

    def after(self, difficulty: Difficulty) -> RangeDistribution:
        """The distribution of the next level after a question of ``difficulty``."""
        by = getattr(self, difficulty)
        return self if by is None else by


class LevelDynamics(_Strict):
    """From one engagement level: the next level after each outcome of a turn."""

    no_follow_up: OutcomeRow = Field(description="After the robot answered without a follow-up.")
    relevant: OutcomeRow = Field(description="After a relevant response to the follow-up.")
    irrelevant: OutcomeRow = Field(description="After an irrelevant response.")
    none: OutcomeRow = Field(description="After no response.")


class EngagementDynamics(_Strict):
    """The rows of every engagement level the profile has."""

    high: LevelDynamics | None = None
    medium: LevelDynamics | None = None
    low: LevelDynamics | None = None


class Progression(_Strict):
    """Cognition declining across sessions, toward another profile's responses."""

    toward: Annotated[str, Field(min_length=1)] = Field(
        description="A built-in user or a profile file (relative to this one) to decline toward.")
    sessions: Annotated[StrictInt, Field(ge=1, le=1_000_000)] = Field(
        description="Sessions until the responses equal the target's (linear mix before).")


class Dynamics(_Strict):
    """Sessions of several turns, in which engagement changes with what happens."""

    source: str | None = Field(default=None, description="Where these numbers come from.")
    turns: Annotated[StrictInt, Field(ge=1, le=10_000)] = Field(
        description="Repetitive questions (turns) per session.")
    start: LevelDistribution = Field(description="Engagement at a session's first turn.")
    engagement: EngagementDynamics = Field(
        description="For each level: the next level after each outcome of a turn.")
    progression: Progression | None = None


#: A sensor's name as a profile writes it: letters, digits and ``-``.
SENSOR_NAME = r"^[A-Za-z0-9][A-Za-z0-9-]*$"

#: When a sensor is read: at the start of every turn, or when the robot decides to look.
SENSOR_WHEN = ("every-turn", "on-request")


class SensorReads(_Strict):
    """What a sensor reads when the person is at each engagement level: one distribution over
    the levels per level (levels left out are 0)."""

    high: LevelDistribution | None = None
    medium: LevelDistribution | None = None
    low: LevelDistribution | None = None


class Sensor(_Strict):
    """One sensor of engagement (a camera, a heart-rate band, an EEG headset): its reading's
    distribution given the true level, what a reading costs, and when it is read
    (docs/sensing.md)."""

    source: str | None = Field(default=None, description="Where these numbers come from.")
    reads: SensorReads = Field(
        description="For each engagement level of the profile: what the sensor reads when the "
        "person is at that level, a distribution over the levels (levels left out are 0).")
    cost: Annotated[float, Field(strict=True, ge=0, allow_inf_nan=False)] = Field(
        default=0, description="Reward points each reading costs (subtracted from that turn's "
        "reward). Default 0.")
    when: Literal["every-turn", "on-request"] = Field(
        default="every-turn", description="every-turn: read at the start of every turn, before "
        "the robot chooses; on-request: read only when the robot decides to look (after the "
        "every-turn readings, one sensor at a time).")

    def rows(self, levels: tuple[str, ...]) -> tuple[tuple[float, ...], ...]:
        """The reading rows over ``levels``: (E, E), row e the reading's distribution when
        the person is at level e (0 for a level left out)."""
        return tuple(getattr(self.reads, lvl).vector(levels) for lvl in levels)
#: A non-negative number of reward points, or of expected turns or calls: strict, finite.
NonNegative = Annotated[StrictInt | StrictFloat, Field(ge=0, allow_inf_nan=False)]


class Caregiver(_Strict):
    """A caregiver the robot can call instead of a follow-up (docs/caregiver.md): the robot
    answers, calls and pays ``cost``; with probability ``comes`` the caregiver comes (the
    turn's outcome is ``caregiver``, the next engagement drawn from ``after``), else the
    outcome is ``no_follow_up`` and the next engagement is drawn from ``otherwise`` (the
    level's ``no_follow_up`` row when it is left out)."""

    source: str | None = Field(default=None, description="Where these numbers come from.")
    cost: NonNegative = Field(description="Reward points a call costs (the caregiver's time).")
    comes: Probability = Field(description="The chance the caregiver comes when called.")
    after: LevelDistribution = Field(description="The person's engagement after a visit.")
    otherwise: LevelDistribution | None = Field(
        default=None, description="Optional: the engagement after a call nobody answered "
        "(default: the no_follow_up row of the level the turn started at).")


class Safety(_Strict):
    """Limits on a session, in expectation (docs/caregiver.md): constraints on the robot's
    policy, not penalties in its reward."""

    low_turns: NonNegative = Field(
        description="At most this many turns a session start at the lowest engagement level "
        "(the level the profile lists last; every turn counts, undiscounted), in expectation.")
    calls: NonNegative | None = Field(
        default=None, description="Optional: at most this many caregiver calls a session, in "
        "expectation.")


#: An observed count: a whole number, or, for a fit over hidden engagement (EM), an expected
#: count, which may be fractional. Never negative.
Count = Annotated[StrictInt | StrictFloat, Field(ge=0, allow_inf_nan=False)]


class Provenance(_Strict):
    """Where a fitted profile's numbers come from (``pwdsim fit``): the log, its checksum, the
    date, the pwdsim version, the prior and the counts the numbers were fitted to."""

    log: Annotated[str, Field(min_length=1)] = Field(description="The log's file name, as given.")
    sha256: Annotated[str, Field(pattern=r"^[0-9a-f]{64}$")] = Field(
        description="The SHA-256 of the log's bytes, in hex.")
    date: datetime.date = Field(description="The date of the fit (YYYY-MM-DD, UTC).")
    pwdsim: Annotated[str, Field(min_length=1)] = Field(description="The pwdsim version.")
    prior: Annotated[StrictInt | StrictFloat, Field(ge=0, allow_inf_nan=False)] = Field(
        description="The Dirichlet pseudo-count added to each response of each cell.")
    sessions: Annotated[StrictInt, Field(ge=1)] | None = Field(
        default=None, description="Optional: how many sessions the log holds (exchanges, for a "
        "one-step log), so that `pwdsim recommend` can say how many more would settle it.")
    sensors: Annotated[str, Field(min_length=1)] | None = Field(
        default=None, description="Optional: the profile whose sensors' rows the fit took the "
        "log's readings with, as evidence of engagement (pwdsim fit --sensors).")
    counts: dict[Engagement, dict[Difficulty, dict[Outcome, Count]]] = Field(
        description="Observed responses per engagement level and difficulty (expected counts, "
        "possibly fractional, for a fit over hidden engagement).")
    readings: dict[Annotated[str, Field(pattern=SENSOR_NAME)],
                   dict[Engagement, dict[Engagement, Count]]] | None = Field(
        default=None, description="Optional: for each sensor whose rows the fit estimated "
        "(pwdsim fit --estimate-sensors), the count of each reading at each engagement level "
        "(expected counts where engagement was blank); its rows are their posterior means "
        "with the prior.")


#: A profile's name: what ``name:`` allows, and what ``pwdsim new``, ``fit`` and ``import``
#: and the page accept (the name is also a file name, NAME.yaml).
NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.-]*"
NAME_RULE = "use letters, digits, '-', '_' and '.', starting with a letter or digit"


def check_name(name: str, option: str | None = "--name") -> str:
    """``name`` if it is a valid profile name; else ``SettingsError``, saying the rule
    (after ``option``, the option that gave it, when there is one)."""
    if not re.fullmatch(NAME_PATTERN, name):
        from pwdsim.errors import SettingsError

        where = f"{option}: " if option else ""
        raise SettingsError(f"{where}'{name[:40]}' is not a valid profile name; {NAME_RULE}")
    return name


class Profile(_Strict):
    """One simulated user: who they are, and how they respond to follow-up questions."""

    name: Annotated[str, Field(min_length=1, pattern=rf"^{NAME_PATTERN}$")] = Field(
        description="Short identifier: letters, digits, '-', '_' or '.'."
    )
    cognition: Cognition = Field(
        description="Cognitive capability: unimpaired, mci, moderate or severe."
    )
    description: str | None = Field(default=None, description="One line about this user.")
    source: str | None = Field(default=None, description="Where the numbers come from.")
    clinical: Clinical | None = None
    waivers: dict[RuleName, Annotated[str, Field(min_length=10)]] = Field(
        default_factory=dict,
        description="Modelling rules this profile knowingly breaks, each with the reason "
        "(at least a sentence).",
    )
    responses: Responses
    dynamics: Dynamics | None = Field(
        default=None, description="Optional: sessions of several turns with changing engagement "
        "(docs/sessions.md). Without it, every episode is the paper's single exchange.")
    caregiver: Caregiver | None = Field(
        default=None, description="Optional, session profiles: a caregiver the robot can call "
        "instead of a follow-up (docs/caregiver.md).")
    safety: Safety | None = Field(
        default=None, description="Optional, session profiles: limits a session must keep in "
        "expectation (docs/caregiver.md).")
    provenance: Provenance | None = Field(
        default=None, description="Optional: for a profile fitted from logs (pwdsim fit), where "
        "its numbers come from and the counts they were fitted to (docs/data.md).")
    sensors: dict[str, Sensor] | None = Field(
        default=None, description="Optional, with dynamics: sensors that read the person's "
        "engagement, each noisy and each with a cost (docs/sensing.md). A sensor's name: "
        "letters, digits and '-'.", json_schema_extra={"propertyNames": {"pattern": SENSOR_NAME}})
    _folder: Path | None = PrivateAttr(default=None)
    _target: Profile | None = PrivateAttr(default=None)

    @property
    def folder(self) -> Path | None:
        """The folder of the file this profile was read from (None when made in Python or
        from recorded text): where a relative ``dynamics.progression.toward`` is looked up."""
        return self._folder

    def __eq__(self, other: object) -> bool:
        """Equal fields make equal profiles, wherever they were read from."""
        if not isinstance(other, Profile):
            return NotImplemented
        return self.__dict__ == other.__dict__

    def set_folder(self, folder: Path | None) -> None:
        """Record the folder of the file this profile was read from (not a field: two equal
        profiles in different folders are equal)."""
        self._folder = folder

    @property
    def target(self) -> Profile | None:
        """The profile ``dynamics.progression.toward`` named, as it was loaded when this one was
        checked (None without a progression, or before it was checked): the one a run uses, so
        that a run and its record read the target once."""
        return self._target

    def set_target(self, target: Profile | None) -> None:
        """Record the loaded target of this profile's progression (not a field)."""
        self._target = target

    @property
    def levels(self) -> tuple[Engagement, ...]:
        """The engagement levels this profile covers, most engaged first."""
        return tuple(lvl for lvl in ENGAGEMENT_LEVELS if getattr(self.responses, lvl) is not None)

    def level(self, engagement: Engagement) -> Level:
        """The rates at one engagement level; ``KeyError`` if the profile lacks it."""
        found = getattr(self.responses, engagement, None)
        if found is None:
            raise KeyError(engagement)
        return found

    def table(self, engagement: Engagement) -> tuple[tuple[float, float, float], ...]:
        """Response probabilities at one level: rows easy, moderate, difficult; columns
        relevant, irrelevant, none. Shape (3, 3), each row summing to 1."""
        lvl = self.level(engagement)
        return tuple(lvl.rates(d).triple() for d in DIFFICULTIES)


Profile.model_rebuild()
