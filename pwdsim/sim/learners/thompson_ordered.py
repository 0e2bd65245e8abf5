"""Thompson sampling with the dialogue's structure and the paper's difficulty order.

Assumes what ``thompson_structured`` assumes (responses depend on the difficulty only; a
follow-up happens at the chosen rate) and, besides, the paper's third rule, which a profile
must keep unless it waives it (``difficulty-order`` in ``pwdsim.profiles.check``): a harder question
is never answered relevantly more often, nor left unanswered less often, than an easier one,
``theta_R`` non-increasing and ``theta_N`` non-decreasing in difficulty. So what a person
answers to easy questions bounds what they can answer to harder ones: for a person who leaves
nine easy questions in ten unanswered, no difficult question can be worth asking, and the
learner never has to ask one to find that out.

**It fails when a person breaks the order** (a profile that waives ``difficulty-order``: say
someone who leaves moderate questions unanswered but talks about difficult ones): what it
learns of the easier question caps what it expects of the harder one, and it can settle on
the wrong question. A test builds such a person: it ends wrong in every replica of a trial of
400, where ``thompson-structured`` is right in every one. It also
inherits ``thompson-structured``'s failure when responses depend on the rate.

Prior: independent ``Dirichlet(alpha0, alpha0, alpha0)`` per difficulty (``alpha0 =
thompson_prior``) restricted to the order. Posterior: the product of the difficulties'
``Dirichlet(alpha0 + counts_d)``, restricted to the order.

Behaviour: as ``thompson_structured``, but each draw of the three ``theta_d`` is a joint draw
from the restricted posterior: independent draws (exact or normal, ``pwdsim.sim.learners.
responses``), accepted when they are in order, tried up to ``ORDER_TRIES`` (8) times; if none
is, the last is projected onto the order (weighted isotonic regression, each difficulty
weighing its pseudo-counts), an approximation needed only where the posterior sits on the
order's boundary (two difficulties answered alike). ``Q[Question, a]`` holds the value of the
isotonic regression of the posterior means (the restricted maximum-likelihood estimate, with
the prior's pseudo-counts), from which the engine reports the recommended action.

Only the paper's one-step dialogue, with its difficulties listed from easier to harder, has
this structure: ``params`` refuses anything else with a ``SettingsError``.
"""

from __future__ import annotations

from typing import NamedTuple

from pwdsim.sim.jit import njit
from pwdsim.sim.learners import responses

N_STATS = responses.N_STATS


class Params(NamedTuple):
    """As ``thompson_structured.Params`` (its own class: the kernel dispatches on it)."""

    prior: float
    exact_below: float
    n_rates: int
    n_difficulties: int


def params(settings, model=None) -> Params:
    """The prior and ``thompson_exact_below`` from the settings, the grid from ``model``
    (``SettingsError`` unless it is the paper's one-step dialogue with its difficulties from
    easier to harder)."""
    n_rates, n_difficulties, difficulties = responses.grid(model)
    responses.check_difficulty_order(difficulties)
    return Params(float(settings.thompson_prior), float(settings.thompson_exact_below),
                  n_rates, n_difficulties)


def memory(params: Params, model):
    """The prior as ``(q, stats)``: see ``pwdsim.sim.learners.responses.memory`` (the prior means
    are equal across difficulties, so already in order)."""
    return responses.memory(params.prior, model)


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """The action of the current joint draw. ``q``: (S, A), ``stats``: (S, A, N_STATS)."""
    return responses.select(stats, s, params.n_difficulties, params.exact_below, True, rng)


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """Count the response ``s2`` (if there was a follow-up) for every action of a's
    difficulty and set every ``q`` to the isotonic estimate's value; returns the sum of the
    changes."""
    return responses.update(q, stats, s, a, s2, params.n_rates, params.n_difficulties,
                            params.exact_below, True)
