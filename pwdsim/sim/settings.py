"""The experiment settings: one typed object holding every default of a run.

The defaults are the paper's (Yuan et al., sections II.A and II.C). ``experiments/paper.yaml``
writes the same settings out as an experiment file; a test keeps the two equal.
An experiment file holds any subset of these fields; ``load_settings`` overlays it with the
options a command line gives, in that order, and reports every mistake with its line.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, model_validator

from pwdsim.sim.defaults import DEFAULTS
from pwdsim.sim.learners import LEARNER_NAMES, NAMES_TEXT
from pwdsim.vocab import DIFFICULTIES, Difficulty

#: The learners a run can use: the names in ``pwdsim.sim.learners.LEARNERS``.
Agent = Literal[LEARNER_NAMES]  # type: ignore[valid-type]
AGENTS: tuple[str, ...] = LEARNER_NAMES

#: A real number as a file writes it: strict, so that text or a boolean never becomes one.
Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]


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


class Settings(_Strict):
    """Every setting of an experiment. Defaults are the paper's, except ``seeds`` (the paper
    shows one run; pwdsim runs 100 replicas by default so that every result has an interval)."""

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
    observe: Literal["outcome", "engagement", "readings"] = Field(
        default=DEFAULTS["observe"], description="Sessions only (docs/sessions.md): what the "
        "learner sees at each turn: 'outcome', the last outcome (the paper's five states; "
        "engagement hidden), or 'engagement', the turn and the engagement level (the "
        "visible-state reference), or 'readings', the last outcome and the latest every-turn "
        "sensor readings (the default on a profile with every-turn sensors; docs/sensing.md)."
    )
    epsilon: Annotated[Number, Field(ge=0, le=1)] = Field(
        default=DEFAULTS["epsilon"], description="Exploration rate of epsilon-greedy: a uniform action with "
        "this probability."
    )
    alpha: Annotated[Number, Field(gt=0, le=1)] = Field(
        default=DEFAULTS["alpha"], description="Learning rate of the Q update."
    )
    epsilon_decay_scale: Annotated[Number, Field(gt=0)] = Field(
        default=150.0, description="epsilon-decay: the t-th decision in a state explores with "
        "probability min(1, epsilon_decay_scale / t); with 150, every action of the first epoch "
        "is uniform and 1% of the last epoch's are."
    )
    ucb_c: Annotated[Number, Field(ge=0)] = Field(
        default=2.0, description="ucb1: the bonus of an action tried n times after t decisions "
        "is (reward range) x sqrt(ucb_c ln t / n); 2 is Auer et al.'s UCB1."
    )
    ucb_discount: Annotated[Number, Field(gt=0, lt=1)] = Field(
        default=0.999, description="ucb-discounted: every decision in a state multiplies its "
        "counts by this, so outcomes are forgotten over about 1 / (1 - ucb_discount) decisions."
    )
    thompson_prior: Annotated[Number, Field(gt=0)] = Field(
        default=1.0, description="thompson, thompson-structured, thompson-ordered: the "
        "Dirichlet prior's concentration on each outcome (1: uniform over the outcome "
        "probabilities)."
    )
    thompson_exact_below: Annotated[Number, Field(ge=0)] = Field(
        default=50.0, description="thompson, thompson-structured, thompson-ordered: a posterior "
        "with fewer pseudo-counts (prior plus observations) is drawn exactly, by gamma variates; "
        "from this many on, from the normal with its moments, which it approaches, for one or "
        "two standard normals (0: always the normal; a huge value: always exact)."
    )
    psrl_prior_strength: Annotated[Number, Field(ge=0)] = Field(
        default=DEFAULTS["psrl_prior_strength"], description="psrl-belief (docs/hidden.md): "
        "each response row's prior is Dirichlet(1 + psrl_prior_strength x the built-in user "
        "of the person's stated cognition), as many pseudo-answers as this; 0: flat (then the "
        "hidden levels are alike and never told apart)."
    )
    psrl_resample: Annotated[Number, Field(ge=1)] = Field(
        default=DEFAULTS["psrl_resample"], description="psrl-belief: it draws a new model at "
        "a session's start once the turns seen have grown by this factor since its last draw "
        "(2: the doubling schedule; 1: every session)."
    )
    psrl_count_resample: Annotated[Number, Field(ge=0)] = Field(
        default=DEFAULTS["psrl_count_resample"], description="psrl-belief: it also draws a new "
        "model at a session's start once the turns that asked some difficulty exceed this "
        "factor times their number at its last draw (2: the count doubling of Ouyang et al. "
        "2017's TSDE; 0: never)."
    )
    psrl_sweeps: Annotated[StrictInt, Field(ge=0, le=100)] = Field(
        default=DEFAULTS["psrl_sweeps"], description="psrl-belief: before each draw, this many "
        "sweeps of variational Bayes over the sessions so far re-count each one under the "
        "current posterior (0: each session is counted once, as it ends)."
    )
    psrl_grid: Annotated[StrictInt, Field(ge=1, le=64)] = Field(
        default=DEFAULTS["psrl_grid"], description="psrl-belief: the resolution of the grid of "
        "beliefs its planner backs up at (points whose coordinates are multiples of 1 / this)."
    )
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
