"""Posterior sampling's hyperparameters (``psrl_belief``, docs/hidden.md)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, StrictInt

from pwdsim.sim.defaults import DEFAULTS
from pwdsim.sim.learners.args import Args, Number


class PSRLBeliefArgs(Args):
    """The prior, when to draw a new model, the variational sweeps, the planner's grid and
    the every-turn sensors' rows."""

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
    psrl_readings: Literal["given", "learned"] = Field(
        default=DEFAULTS["psrl_readings"], description="psrl-belief on a profile with every-turn "
        "sensors (docs/sensing.md): given: it knows the sensors' rows (what each reads at each "
        "level) as the profile states them, as it knows its own questions' rates (a sensor "
        "is the robot's own instrument, calibrated before use); learned: it learns them with "
        "the person, from a Dirichlet prior (psrl_reading_strength)."
    )
    psrl_reading_strength: Annotated[Number, Field(ge=0)] = Field(
        default=DEFAULTS["psrl_reading_strength"], description="psrl-belief, psrl_readings: "
        "learned: each level's row of the joint reading has the prior Dirichlet(1 + this at "
        "the reading that names the level, 1 elsewhere): as many pseudo-readings of a sensor "
        "that reads the level right (0: flat)."
    )
