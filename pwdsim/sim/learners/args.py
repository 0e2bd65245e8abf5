"""The base of every learner's hyperparameters: a strict, frozen pydantic model.

Each learner keeps the model of its hyperparameters beside its code (``q_learning_args``
beside ``q_learning``, as CleanRL keeps an algorithm's arguments in its file), in a module of
its own because the learner's code imports numba and its hyperparameters must not:
``pwdsim.sim.settings.Settings`` composes every learner's fields into the one object a run
is configured by, and reading settings (``pwdsim validate``, ``--help``, an experiment
file's mistakes) must stay quick. ``LearnerSpec.args`` names the model
(``pwdsim.sim.learners``).

A field belongs to one model: learners that share a hyperparameter share the model that
defines it (SARSA reads Q-learning's ``epsilon`` and ``alpha``), or extend it (discounted
UCB's model extends UCB1's). Its name is the setting's name in experiment files, sweeps and
``Settings(...)``, so it carries its learner's prefix (``ucb_c``, ``psrl_grid``) unless it
is the paper's (``epsilon``, ``alpha``).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

#: A real number as a file writes it: strict, so that text or a boolean never becomes one.
Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]


class Args(BaseModel):
    """A learner's hyperparameters: unknown names refused, values frozen. Its validator is
    built when it is first used (``defer_build``): ``Settings`` only reads its fields, and
    building a validator for each learner at import cost every command's start-up."""

    model_config = ConfigDict(extra="forbid", frozen=True, defer_build=True)

    @classmethod
    def of(cls, settings) -> Args:
        """This model's fields read from ``settings`` (a ``Settings``, which holds them all)."""
        return cls(**{name: getattr(settings, name) for name in cls.model_fields})
