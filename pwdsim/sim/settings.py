"""The experiment settings: one typed object holding every default of a run.

The defaults are the paper's (Yuan et al., sections II.A and II.C). ``experiments/paper.yaml``
writes the same settings out as an experiment file; a test keeps the two equal.
An experiment file holds any subset of these fields; ``load_settings`` overlays it with the
options a command line gives, in that order, and reports every mistake with its line.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, create_model, model_validator

from pwdsim.sim.defaults import DEFAULTS
from pwdsim.sim.learners import LEARNER_NAMES, NAMES_TEXT, args_models
from pwdsim.sim.learners.args import Number
from pwdsim.vocab import DIFFICULTIES, Difficulty

#: The learners a run can use: the names in ``pwdsim.sim.learners.LEARNERS``.
Agent = Literal[LEARNER_NAMES]  # type: ignore[valid-type]
AGENTS: tuple[str, ...] = LEARNER_NAMES

__all__ = ["AGENTS", "Agent", "Number", "OutcomeReward", "Rewards", "Settings"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class OutcomeReward(_Strict):
    """The reward of one outcome: ``base + per_difficulty * value of the question's difficulty``."""

    base: Annotated[Number, Field(allow_inf_nan=False)] = 0.0
    per_difficulty: Annotated[Number, Field(allow_inf_nan=False)] = 0.0

    def of(self, difficulty_value: float) -> float:
        return float(self.base) + float(self.per_difficulty) * difficulty_value


class Rewards(_Strict):
    """Rewards of the four ways an episode can end (the paper's reward function)."""

    no_follow_up: OutcomeReward = Field(
        default=OutcomeReward(), description="Q -> NF: the robot answers and asks nothing (0)."
    )
    relevant: OutcomeReward = Field(
        default=OutcomeReward(per_difficulty=1.0),
        description="Q -> RR: a relevant response (+1 x difficulty).",
    )
    irrelevant: OutcomeReward = Field(
        default=OutcomeReward(base=0.5), description="Q -> IR: an irrelevant response (+0.5)."
    )
    none: OutcomeReward = Field(
        default=OutcomeReward(per_difficulty=-0.2),
        description="Q -> NR: no response (-0.2 x difficulty).",
    )


class _Dialogue(_Strict):
    """The settings of the dialogue and of who learns it: the first fields of ``Settings``.
    It, ``_WithLearners`` and ``Settings`` build their validators when first used
    (``defer_build``): only ``Settings`` is ever validated, and building the two steps to it
    cost every command's start-up."""

    model_config = ConfigDict(extra="forbid", frozen=True, defer_build=True)

    rates: tuple[Annotated[Number, Field(gt=0, le=1, allow_inf_nan=False)], ...] = Field(
        default=(0.1, 0.4, 0.7, 1.0),
        min_length=1,
        description="Follow-up rates the robot chooses from: the probability of asking a "
        "follow-up question after answering.",
    )
    difficulties: tuple[Difficulty, ...] = Field(
        default=DIFFICULTIES,
        min_length=1,
        description="Question difficulties the robot chooses from.",
    )
    difficulty_values: dict[Difficulty, Annotated[Number, Field(allow_inf_nan=False)]] = Field(
        default={"easy": 1, "moderate": 2, "difficult": 3},
        description="The number each difficulty stands for in the reward (QuestionDifficulty).",
    )
    rewards: Rewards = Field(default=Rewards(), description="Reward of each outcome.")
    agent: Agent = Field(
        default=DEFAULTS["agent"],
        description=f"The learner (docs/learners.md): {NAMES_TEXT}; q-learning is the paper's "
        "(epsilon-greedy), random its baseline (uniform actions, same Q update).",
    )
    observe: Literal["outcome", "engagement"] = Field(
        default=DEFAULTS["observe"], description="Sessions only (docs/sessions.md): what the "
        "learner sees at each turn: 'outcome', the last outcome (the paper's five states; "
        "engagement hidden), or 'engagement', the turn and the engagement level (the "
        "visible-state reference)."
    )
def _learner_fields() -> dict[str, tuple]:
    """Every registered learner's hyperparameters (``LearnerSpec.args``), as ``create_model``
    takes fields, in registry order. A field is defined by one model (and the models that
    extend it): two unrelated models defining one name are refused here, at import."""
    fields: dict[str, tuple] = {}
    owner: dict[str, type] = {}
    for model in args_models():
        for name, info in model.model_fields.items():
            if name in owner:
                if not (issubclass(model, owner[name]) or issubclass(owner[name], model)):
                    raise TypeError(f"the setting {name!r} is defined by both "
                                    f"{owner[name].__name__} and {model.__name__}")
                continue
            if name in _Dialogue.model_fields:
                raise TypeError(f"{model.__name__}'s {name!r} is already a setting")
            owner[name] = model
            fields[name] = (info.annotation, info)
    return fields


#: ``_Dialogue`` and every learner's hyperparameters.
_WithLearners = create_model("_WithLearners", __base__=_Dialogue, __module__=__name__,
                             **_learner_fields())


class Settings(_WithLearners):
    """Every setting of an experiment: the dialogue's and the learner's (``_Dialogue``), every
    registered learner's hyperparameters (each defined beside its learner, in
    ``pwdsim.sim.learners.*_args``, and taken in here), and the run's (below). Defaults are
    the paper's, except ``seeds`` (the paper shows one run; pwdsim runs 100 replicas by
    default so that every result has an interval)."""

    gamma: Annotated[Number, Field(ge=0, le=1)] = Field(
        default=DEFAULTS["gamma"], description="Discount factor (no effect on the paper's one-step episodes)."
    )
    # The upper bounds keep a run's arrays allocatable and its counters inside 64 bits:
    # per replica the engine keeps epochs x metrics floats, per run 24 bytes a replica.
    episodes_per_epoch: Annotated[StrictInt, Field(ge=1, le=10**9)] = Field(
        default=DEFAULTS["episodes_per_epoch"], description="Episodes in one epoch; metrics are reported per epoch "
        "(at most 10^9)."
    )
    epochs: Annotated[StrictInt, Field(ge=1, le=10**6)] = Field(
        default=DEFAULTS["epochs"], description="Epochs in one replica (at most 10^6)."
    )
    seeds: Annotated[StrictInt, Field(ge=1, le=10**7)] = Field(
        default=DEFAULTS["seeds"], description="Independent replicas of the experiment (at most 10^7)."
    )
    seed: Annotated[StrictInt, Field(ge=0, lt=2**128)] = Field(
        default=DEFAULTS["seed"], description="Root seed; replica k uses the k-th child of this seed."
    )

    @model_validator(mode="after")
    def _consistent(self) -> Settings:
        if len(set(self.rates)) != len(self.rates):
            raise ValueError("rates must not repeat a value")
        if len(set(self.difficulties)) != len(self.difficulties):
            raise ValueError("difficulties must not repeat a value")
        missing = [d for d in self.difficulties if d not in self.difficulty_values]
        if missing:
            raise ValueError(f"difficulty_values lacks {', '.join(missing)}")
        return self
