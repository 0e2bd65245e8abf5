"""The registry of learners: the agents a run can train, each a small module of this package.

The registry itself imports nothing heavy (no numba), so that ``pwdsim.sim.settings`` can take the
learners' names from it; a learner's module, which holds compiled code, is imported only when a
run simulates (``load``).

A learner module defines (see ``q_learning`` for the model to copy):

- ``Params``: a ``NamedTuple`` class of its hyperparameters, its own class: the compiled kernel
  finds the learner's functions by the type of the parameters it is given;
- ``params(settings, model=None) -> Params``: its hyperparameters, read from the settings,
  and what it may know of the compiled model (``pwdsim.sim.model.mdp.DialogueModel``): the rewards, the
  structure of the actions; never the response probabilities it is to learn. It raises
  ``SettingsError`` for a model it cannot learn;
- ``N_STATS``: how many floats of private memory it keeps per (state, action) besides its
  value estimates ``q`` (0 for Q-learning; counts or posterior parameters for UCB or Thompson
  sampling); or, instead, ``memory(params, model) -> (q, stats)``, its memory before the first
  episode (a prior, with ``q`` its mean, and any known constants it wants at hand);
- ``Params`` should hold numbers only: the kernel passes it to every inlined ``select`` and
  ``update``, and an array inside it costs two atomic reference counts per call (measured:
  they nearly doubled a Thompson sampler's decision time); put arrays into ``stats`` instead;
- a learner of sessions with hidden engagement (``belief``, ``psrl-belief``) sets
  ``SESSIONS = True``: its ``params(settings, session)`` and ``memory(params, session)`` are
  given the whole ``pwdsim.sim.model.session.SessionModel`` (and raise ``SettingsError`` for a
  one-step model); ``stats`` is then its memory in any shape (one flat block, read through
  ``stats.reshape(-1)``), since what it keeps (a belief, a turn, alpha-vectors, a posterior)
  is not per observed state; and ``robot(params, q, stats, session) -> (BeliefRobot,
  expected return or None)`` is what ``pwdsim session`` plays after training;
- ``select(q, stats, s, params, rng) -> int`` and
  ``update(q, stats, s, a, r, s2, done, params) -> float``, compiled with
  ``numba.njit(cache=True, inline="always")``. ``q``: (S, A), ``stats``: (S, A, N_STATS);
  ``update`` changes ``q`` and ``stats`` in place and returns the change it made to
  ``q[s, a]`` (the paper's "Q-value update"). Every random draw comes from ``rng``.

- a learner that can use a caregiver's advice (docs/caregiver.md) sets ``ADVICE = True``
  and defines ``select_advised(q, stats, s, suggestion, consistency, params, rng) -> int``,
  compiled like ``select``: the action it takes when the caregiver suggests ``suggestion``,
  which it trusts to be the best action with probability ``consistency`` (policy shaping:
  ``pwdsim.sim.learners.tabular.shaped_epsilon_greedy``).

Adding a learner: write its module and add a ``LearnerSpec`` below; ``pwdsim.sim.learners.
dispatch`` finds it from here. (The kernel cannot take the functions as arguments: numba does
not cache a function that takes functions, and recompiling in every worker costs seconds.)
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType


@dataclass(frozen=True)
class LearnerSpec:
    """One registered learner: its name in settings, its module, a line about it, and the
    models it runs on (``one-step``: the paper's exchange; ``sessions``: a profile with
    dynamics). A learner refuses the others with a ``SettingsError``; ``models`` is what
    the commands' defaults read, so that the default set of learners runs everywhere."""

    name: str
    module: str
    description: str
    models: tuple[str, ...] = ("one-step", "sessions")


LEARNERS: dict[str, LearnerSpec] = {
    spec.name: spec
    for spec in (
        LearnerSpec(
            "q-learning",
            "pwdsim.sim.learners.q_learning",
            "Off-policy Q-learning, epsilon-greedy (the paper's agent).",
        ),
        LearnerSpec(
            "random",
            "pwdsim.sim.learners.uniform",
            "Uniformly random actions with the same Q update (the paper's baseline).",
        ),
        LearnerSpec(
            "sarsa",
            "pwdsim.sim.learners.sarsa",
            "On-policy SARSA, epsilon-greedy, constant step (Q-learning on one step).",
        ),
        LearnerSpec(
            "expected-sarsa",
            "pwdsim.sim.learners.expected_sarsa",
            "Expected SARSA, epsilon-greedy, constant step (Q-learning on one step).",
        ),
        LearnerSpec(
            "epsilon-decay",
            "pwdsim.sim.learners.epsilon_decay",
            "Epsilon-greedy with epsilon = min(1, c / t) and sample-average estimates.",
        ),
        LearnerSpec(
            "ucb1",
            "pwdsim.sim.learners.ucb1",
            "UCB1: sample averages plus a confidence bonus scaled to the reward range.",
        ),
        LearnerSpec(
            "ucb-discounted",
            "pwdsim.sim.learners.ucb_discounted",
            "Discounted UCB: UCB1 whose counts fade, for a person who changes.",
        ),
        LearnerSpec(
            "thompson",
            "pwdsim.sim.learners.thompson",
            "Thompson sampling, a Dirichlet posterior over each action's outcomes.",
            models=("one-step",),
        ),
        LearnerSpec(
            "thompson-structured",
            "pwdsim.sim.learners.thompson_structured",
            "Thompson sampling of the responses per difficulty, shared by all rates.",
            models=("one-step",),
        ),
        LearnerSpec(
            "thompson-ordered",
            "pwdsim.sim.learners.thompson_ordered",
            "Structured Thompson sampling that keeps the paper's difficulty order.",
            models=("one-step",),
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
        ),
        LearnerSpec(
            "shielded",
            "pwdsim.sim.learners.shielded",
            "Sessions with a safety limit: Q-learning inside a shield that tracks the hidden "
            "engagement and calls the caregiver before the low-turn limit could be broken.",
            models=(),
        ),
    )
}

#: The learners' names, in registry order.
LEARNER_NAMES: tuple[str, ...] = tuple(LEARNERS)


def names_for(kind: str) -> tuple[str, ...]:
    """The learners that run on models of ``kind`` (``one-step`` or ``sessions``)."""
    return tuple(n for n, spec in LEARNERS.items() if kind in spec.models)


#: The names as a sentence lists them, for help texts: "q-learning, random, ... or the last".
NAMES_TEXT = ", ".join(LEARNER_NAMES[:-1]) + " or " + LEARNER_NAMES[-1]


def load(name: str) -> ModuleType:
    """The module of the learner called ``name``; ``KeyError`` if there is none."""
    return importlib.import_module(LEARNERS[name].module)
