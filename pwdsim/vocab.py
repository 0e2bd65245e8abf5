"""The fixed vocabulary of the dialogue model: engagement levels, difficulties, outcomes, cognition.

Every tuple is ordered from the most favourable to the least (most engaged, easiest, most
capable), so that "lower" in the paper's rules means "later in the tuple".
"""

from typing import Literal

Engagement = Literal["high", "medium", "low"]
Difficulty = Literal["easy", "moderate", "difficult"]
Outcome = Literal["relevant", "irrelevant", "none"]
Cognition = Literal["unimpaired", "mci", "moderate", "severe"]

ENGAGEMENT_LEVELS: tuple[Engagement, ...] = ("high", "medium", "low")
DIFFICULTIES: tuple[Difficulty, ...] = ("easy", "moderate", "difficult")
OUTCOMES: tuple[Outcome, ...] = ("relevant", "irrelevant", "none")
COGNITION_LEVELS: tuple[Cognition, ...] = ("unimpaired", "mci", "moderate", "severe")

#: How the paper writes a difficulty in a policy such as ``[1.0, D]``.
DIFFICULTY_LETTERS: dict[Difficulty, str] = {"easy": "E", "moderate": "M", "difficult": "D"}

#: The caregiver call, a choice instead of a follow-up (docs/caregiver.md), as an action pair
#: (no follow-up rate, no difficulty), and the outcome a visit gives (``CG`` in a state's name).
CALL_ACTION: tuple[float, str] = (0.0, "call")
CAREGIVER_OUTCOME = "CG"
