"""Thompson sampling's hyperparameters (``thompson``), shared by its structured versions
(``thompson_structured``, ``thompson_ordered``)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from pwdsim.sim.learners.args import Args, Number


class ThompsonArgs(Args):
    """The Dirichlet prior, and when a posterior draw switches from exact to normal."""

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
