"""Decaying epsilon-greedy's hyperparameter (``epsilon_decay``)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from pwdsim.sim.learners.args import Args, Number


class EpsilonDecayArgs(Args):
    """How fast exploration fades: the t-th decision in a state explores with probability
    ``min(1, epsilon_decay_scale / t)``."""

    epsilon_decay_scale: Annotated[Number, Field(gt=0)] = Field(
        default=150.0, description="epsilon-decay: the t-th decision in a state explores with "
        "probability min(1, epsilon_decay_scale / t); with 150, every action of the first epoch "
        "is uniform and 1% of the last epoch's are."
    )
