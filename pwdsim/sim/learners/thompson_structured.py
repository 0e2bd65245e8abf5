"""Thompson sampling that uses the dialogue's structure: responses depend on the difficulty.

Assumes (the paper's model, ``pwdsim.sim.model.mdp``): after a follow-up question of difficulty d the
person responds relevantly, irrelevantly or not at all with probabilities ``theta_d`` that
depend on d only, not on how often the robot follows up; a follow-up happens with the chosen
rate, which the robot knows (it decides it). So the value of action (rate, d) is ``(1 - rate)
R_NF + rate * sum_o theta_d[o] R_o(d)``, and every response to a question of difficulty d
informs all the actions of that difficulty, whatever their rate: three unknown distributions
instead of twelve.

**It fails when responses depend on the rate** (a person who tires of frequent questions, or
warms to them): it keeps learning one ``theta_d`` from responses at different rates, and can
never recommend an intermediate rate, since its value model is linear in the rate (the best
rate is always the highest or the lowest). A test builds such a person and shows it settle on
the wrong action in every seed, where ``thompson`` finds the right one. Use ``thompson`` when
this assumption is in doubt.

Prior: ``theta_d ~ Dirichlet(alpha0, alpha0, alpha0)`` over (relevant, irrelevant, none),
``alpha0 = thompson_prior`` (default 1). Posterior: ``Dirichlet(alpha0 + counts_d)``, the
responses seen to questions of difficulty d; a step without a follow-up teaches nothing.

Behaviour: draw ``theta_d`` for each difficulty (exactly below ``thompson_exact_below``
pseudo-counts, for the difficulties that can still win; from that many on, the value of a
response under it, from its normal approximation, first), take the action maximising its
value under the draw (the lowest index of any ties), and keep it until a response arrives:
one draw per response (``pwdsim.sim.learners.responses`` says why). ``Q[Question, a]`` holds
the posterior mean value of every action (the prior mean before any data); the engine
reports the recommended action from it.

Only the paper's one-step dialogue (``pwdsim.sim.model.mdp.compile_model``, actions rate-major) has
this structure: ``params`` refuses any other model with a ``SettingsError``.
"""

from __future__ import annotations

from typing import NamedTuple

from pwdsim.sim.jit import njit
from pwdsim.sim.learners import responses

N_STATS = responses.N_STATS


class Params(NamedTuple):
    """The prior, when draws stop being exact, and the shape of the action grid (actions
    rate-major: action ``i_rate * n_difficulties + i_difficulty``)."""

    prior: float
    exact_below: float
    n_rates: int
    n_difficulties: int


def params(settings, model=None) -> Params:
    """The prior and ``thompson_exact_below`` from the settings, the grid from ``model``
    (``SettingsError`` unless it is the paper's one-step dialogue)."""
    n_rates, n_difficulties, _ = responses.grid(model)
    return Params(float(settings.thompson_prior), float(settings.thompson_exact_below),
                  n_rates, n_difficulties)


def memory(params: Params, model):
    """The prior as ``(q, stats)``: see ``pwdsim.sim.learners.responses.memory``."""
    return responses.memory(params.prior, model)


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """The action of the current posterior draw. ``q``: (S, A), ``stats``: (S, A, N_STATS)."""
    return responses.select(stats, s, params.n_difficulties, params.exact_below, False, rng)


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    """Count the response ``s2`` (if there was a follow-up) for every action of a's
    difficulty and set their ``q`` to the posterior mean; returns the sum of the changes."""
    return responses.update(q, stats, s, a, s2, params.n_rates, params.n_difficulties,
                            params.exact_below, False)
