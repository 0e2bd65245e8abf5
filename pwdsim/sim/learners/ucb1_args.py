"""UCB1's hyperparameter (``ucb1``), and discounted UCB's, which extends it
(``ucb_discounted``)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from pwdsim.sim.learners.args import Args, Number


class UCB1Args(Args):
    """The confidence bonus's scale."""

    ucb_c: Annotated[Number, Field(ge=0)] = Field(
        default=2.0, description="ucb1: the bonus of an action tried n times after t decisions "
        "is (reward range) x sqrt(ucb_c ln t / n); 2 is Auer et al.'s UCB1."
    )


class DiscountedUCBArgs(UCB1Args):
    """UCB1's bonus, and how fast the counts fade."""

    ucb_discount: Annotated[Number, Field(gt=0, lt=1)] = Field(
        default=0.999, description="ucb-discounted: every decision in a state multiplies its "
        "counts by this, so outcomes are forgotten over about 1 / (1 - ucb_discount) decisions."
    )
