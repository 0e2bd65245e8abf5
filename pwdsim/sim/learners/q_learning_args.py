"""Q-learning's hyperparameters (``q_learning``), read too by SARSA and Expected SARSA
(``epsilon``, ``alpha``) and by the random baseline (``alpha``): the paper's section II.C."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from pwdsim.sim.defaults import DEFAULTS
from pwdsim.sim.learners.args import Args, Number


class QLearningArgs(Args):
    """Epsilon-greedy exploration and a constant learning rate."""

    epsilon: Annotated[Number, Field(ge=0, le=1)] = Field(
        default=DEFAULTS["epsilon"], description="Exploration rate of epsilon-greedy: a "
        "uniform action with this probability."
    )
    alpha: Annotated[Number, Field(gt=0, le=1)] = Field(
        default=DEFAULTS["alpha"], description="Learning rate of the Q update."
    )
