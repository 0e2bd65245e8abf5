"""The user-profile format: pydantic models of one simulated person's response probabilities.

A profile gives, for each engagement level it covers and each question difficulty, the
probabilities that the person answers a follow-up question relevantly, irrelevantly, or not at
all. These models check what one cell or one key can show on its own (types, ranges, sums,
unknown keys); the paper's modelling rules, which compare cells, live in ``pwdsim.profiles.check``.
"""

from __future__ import annotations

from decimal import Decimal
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, model_validator

from pwdsim.vocab import (
    DIFFICULTIES,
    ENGAGEMENT_LEVELS,
    Cognition,
    Difficulty,
    Engagement,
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


class Rates(_Strict):
    """The response probabilities for one engagement level and one question difficulty."""

    relevant: Probability = Field(description="Probability of a relevant response.")
    irrelevant: Probability = Field(description="Probability of an irrelevant response.")
    none: Probability | None = Field(
        default=None,
        description="Probability of no response. Optional: it is 1 - relevant - irrelevant, "
        "and when given it must equal that.",
    )

    @model_validator(mode="after")
    def _sums_to_one(self) -> Rates:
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


class Profile(_Strict):
    """One simulated user: who they are, and how they respond to follow-up questions."""

    name: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")] = Field(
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
