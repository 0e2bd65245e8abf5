"""The registry of learners: the agents a run can train, each a small module of this package.

The registry itself imports nothing heavy (no numba, no pydantic), so that the command line
can list the learners' names from it; a learner's module, which holds compiled code, is
imported only when a run simulates (``load``), and the model of its hyperparameters only when
settings are built (``LearnerSpec.args_model``).

A learner is a ``LearnerSpec`` below and two modules (see ``q_learning`` and
``q_learning_args`` for the model to copy):

- its hyperparameters, in ``<module>_args.py`` beside its code: a ``pwdsim.sim.learners.args.
  Args`` (pydantic) model whose fields ``pwdsim.sim.settings.Settings`` takes in, so that
  they are settings like any other (experiment files, sweeps, ``Settings(ucb_c=1.0)``). It
  imports no numba. Learners sharing a hyperparameter share (or extend) the model defining
  it; a learner with none names no model;
- its code, ``<module>.py``, which defines:

  - ``Params``: a ``NamedTuple`` class of the numbers its compiled code reads, its own
    class: the compiled kernel finds the learner's functions by the type of the parameters
    it is given;
  - ``params(settings, model=None) -> Params``: its hyperparameters, read from the
    settings, and what it may know of the compiled model (``pwdsim.sim.model.mdp.
    DialogueModel``): the rewards, the structure of the actions; never the response
    probabilities it is to learn. It raises ``SettingsError`` for a model it cannot learn;
  - ``N_STATS``: how many floats of private memory it keeps per (state, action) besides
    its value estimates ``q`` (0 for Q-learning; counts or posterior parameters for UCB or
    Thompson sampling); or, instead, ``memory(params, model) -> (q, stats)``, its memory
    before the first episode (a prior, with ``q`` its mean, and any known constants it
    wants at hand);
  - ``Params`` should hold numbers only: the kernel passes it to every inlined ``select``
    and ``update``, and an array inside it costs two atomic reference counts per call
    (measured: they nearly doubled a Thompson sampler's decision time); put arrays into
    ``stats`` instead;
  - a learner of sessions with hidden engagement (``belief``, ``psrl-belief``) sets
    ``SESSIONS = True``: its ``params(settings, session)`` and ``memory(params, session)``
    are given the whole ``pwdsim.sim.model.session.SessionModel`` (and raise
    ``SettingsError`` for a one-step model); ``stats`` is then its memory in any shape (one
    flat block, read through ``stats.reshape(-1)``), since what it keeps (a belief, a turn,
    alpha-vectors, a posterior) is not per observed state; and ``robot(params, q, stats,
    session) -> (BeliefRobot, expected return or None)`` is what ``pwdsim session`` plays
    after training;
  - ``select(q, stats, s, params, rng) -> int`` and
    ``update(q, stats, s, a, r, s2, done, params) -> float``, declared with
    ``pwdsim.sim.jit.njit(cache=True, inline="always")`` (never numba's own ``njit``: see
    ``pwdsim.sim.jit``). ``q``: (S, A), ``stats``: (S, A, N_STATS); ``update`` changes
    ``q`` and ``stats`` in place and returns the change it made to ``q[s, a]`` (the paper's
    "Q-value update"). Every random draw comes from ``rng``.

Adding a learner: write its two modules and add a ``LearnerSpec`` below; ``pwdsim.sim.
learners.dispatch`` finds its code from here, ``Settings`` its hyperparameters. (The kernel
cannot take the functions as arguments: numba does not cache a function that takes
functions, and recompiling in every worker costs seconds.)
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType


@dataclass(frozen=True)
class LearnerSpec:
    """One registered learner: its name in settings, its module, a line about it, the models
    it runs on, the model of its hyperparameters and the kernel that runs it.

    ``models``: ``one-step`` (the paper's exchange), ``sessions`` (a profile with dynamics);
    a learner refuses the others with a ``SettingsError``, and ``models`` is what the
    commands' defaults read, so that the default set of learners runs everywhere. ``args``:
    ``"module:Class"`` of its ``pwdsim.sim.learners.args.Args`` model, or ``None`` when it
    has no hyperparameters of its own. ``kernel``: ``general`` (``pwdsim.sim.engine.kernel``,
    through ``select`` and ``update``) or ``q-learning`` (``pwdsim.sim.engine.q_kernel``, for a
    learner whose ``Params`` are Q-learning's ``epsilon``, ``alpha``, ``gamma`` and whose
    rule is Q-learning's; the general kernel gives the same numbers, slower)."""

    name: str
    module: str
    description: str
    models: tuple[str, ...] = ("one-step", "sessions")
    args: str | None = None
    kernel: str = "general"

    def args_model(self):
        """The class of its hyperparameters' model (``None`` if it has none)."""
        if self.args is None:
            return None
        module, name = self.args.split(":")
        return getattr(importlib.import_module(module), name)


_ARGS = "pwdsim.sim.learners."
_Q_ARGS = _ARGS + "q_learning_args:QLearningArgs"
_THOMPSON_ARGS = _ARGS + "thompson_args:ThompsonArgs"

LEARNERS: dict[str, LearnerSpec] = {
    spec.name: spec
    for spec in (
        LearnerSpec(
            "q-learning",
            "pwdsim.sim.learners.q_learning",
            "Off-policy Q-learning, epsilon-greedy (the paper's agent).",
            args=_Q_ARGS,
            kernel="q-learning",
        ),
        LearnerSpec(
            "random",
            "pwdsim.sim.learners.uniform",
            "Uniformly random actions with the same Q update (the paper's baseline).",
            args=_Q_ARGS,
        ),
        LearnerSpec(
            "sarsa",
            "pwdsim.sim.learners.sarsa",
            "On-policy SARSA, epsilon-greedy, constant step (Q-learning on one step).",
            args=_Q_ARGS,
        ),
        LearnerSpec(
            "expected-sarsa",
            "pwdsim.sim.learners.expected_sarsa",
            "Expected SARSA, epsilon-greedy, constant step (Q-learning on one step).",
            args=_Q_ARGS,
        ),
        LearnerSpec(
            "epsilon-decay",
            "pwdsim.sim.learners.epsilon_decay",
            "Epsilon-greedy with epsilon = min(1, c / t) and sample-average estimates.",
            args=_ARGS + "epsilon_decay_args:EpsilonDecayArgs",
        ),
        LearnerSpec(
            "ucb1",
            "pwdsim.sim.learners.ucb1",
            "UCB1: sample averages plus a confidence bonus scaled to the reward range.",
            args=_ARGS + "ucb1_args:UCB1Args",
        ),
        LearnerSpec(
            "ucb-discounted",
            "pwdsim.sim.learners.ucb_discounted",
            "Discounted UCB: UCB1 whose counts fade, for a person who changes.",
            args=_ARGS + "ucb1_args:DiscountedUCBArgs",
        ),
        LearnerSpec(
            "thompson",
            "pwdsim.sim.learners.thompson",
            "Thompson sampling, a Dirichlet posterior over each action's outcomes.",
            models=("one-step",),
            args=_THOMPSON_ARGS,
        ),
        LearnerSpec(
            "thompson-structured",
            "pwdsim.sim.learners.thompson_structured",
            "Thompson sampling of the responses per difficulty, shared by all rates.",
            models=("one-step",),
            args=_THOMPSON_ARGS,
        ),
        LearnerSpec(
            "thompson-ordered",
            "pwdsim.sim.learners.thompson_ordered",
            "Structured Thompson sampling that keeps the paper's difficulty order.",
            models=("one-step",),
            args=_THOMPSON_ARGS,
        ),
        LearnerSpec(
            "belief",
            "pwdsim.sim.learners.belief",
            "Sessions: a reference that knows the profile's numbers, filters the hidden "
            "engagement exactly and plays the certified belief-space policy.",
            models=("sessions",),
        ),
        LearnerSpec(
            "psrl-belief",
            "pwdsim.sim.learners.psrl_belief",
            "Sessions: posterior sampling (PSRL) of the responses and dynamics with engagement "
            "hidden, planned on each sampled model's beliefs.",
            models=("sessions",),
            args=_ARGS + "psrl_belief_args:PSRLBeliefArgs",
        ),
    )
}

#: The learners' names, in registry order.
LEARNER_NAMES: tuple[str, ...] = tuple(LEARNERS)


def names_for(kind: str) -> tuple[str, ...]:
    """The learners that run on models of ``kind`` (``one-step`` or ``sessions``)."""
    return tuple(n for n, spec in LEARNERS.items() if kind in spec.models)


def names_text(names: tuple[str, ...]) -> str:
    """``names`` as a sentence lists them: "a, b or c"."""
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]


#: The names as a sentence lists them, for help texts: "q-learning, random, ... or the last".
NAMES_TEXT = names_text(LEARNER_NAMES)


def args_models() -> list:
    """The hyperparameters' models of the registered learners, each once, in registry order
    (``pwdsim.sim.settings.Settings`` takes in their fields)."""
    models = []
    for spec in LEARNERS.values():
        model = spec.args_model()
        if model is not None and model not in models:
            models.append(model)
    return models


def load(name: str) -> ModuleType:
    """The module of the learner called ``name``; ``KeyError`` if there is none."""
    return importlib.import_module(LEARNERS[name].module)
