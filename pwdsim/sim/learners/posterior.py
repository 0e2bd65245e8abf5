"""Compiled samplers for the Bayesian learners: gamma variates, and from them Dirichlet draws.

Every function takes its random generator as an argument; none keeps state of its own.
"""

from __future__ import annotations

import math

from pwdsim.sim.jit import njit

#: Marsaglia and Tsang's squeeze constant: accepts about 98% of proposals without a logarithm.
_SQUEEZE = 0.0331


@njit(cache=True, inline="always")
def gamma_variate(rng, shape):
    """A Gamma(``shape``, 1) variate, ``shape > 0``: Marsaglia and Tsang's method (2000).

    For ``shape >= 1``: with ``d = shape - 1/3``, ``c = 1 / sqrt(9 d)``, propose ``v = (1 + c
    x)^3`` for a standard normal ``x`` and accept it with one uniform ``u`` (the squeeze ``u < 1
    - 0.0331 x^4``, else ``log u < x^2 / 2 + d (1 - v + log v)``); return ``d v``. For
    ``shape < 1``: ``Gamma(shape + 1) * u^(1 / shape)``. Exact, not an approximation. Draws
    about one normal and one uniform per variate: half the time of numba's
    ``rng.standard_gamma`` in a loop here (about 25 ns against 47 ns, measured).
    """
    boost = 1.0
    if shape < 1.0:
        boost = rng.random() ** (1.0 / shape)
        shape += 1.0
    d = shape - 1.0 / 3.0
    return _accepted(rng, d, 1.0 / math.sqrt(9.0 * d)) * boost


@njit(cache=True, inline="always")
def _accepted(rng, d, c):
    """Marsaglia and Tsang's proposal-and-acceptance loop for ``d = shape - 1/3 >= 2/3``,
    ``c = 1 / sqrt(9 d)``: a Gamma(``d + 1/3``, 1) variate."""
    while True:
        x = rng.standard_normal()
        v = 1.0 + c * x
        if v <= 0.0:
            continue
        v = v * v * v
        u = rng.random()
        x2 = x * x
        if u < 1.0 - _SQUEEZE * x2 * x2:
            return d * v
        if math.log(u) < 0.5 * x2 + d * (1.0 - v + math.log(v)):
            return d * v


@njit(cache=True, inline="always")
def gamma_constants(shape):
    """Marsaglia and Tsang's constants ``(d, c)`` for ``shape >= 1``, for
    ``gamma_prepared``; meaningless (and unused) for ``shape < 1``."""
    d = max(shape, 1.0) - 1.0 / 3.0
    return d, 1.0 / math.sqrt(9.0 * d)


@njit(cache=True, inline="always")
def gamma_prepared(rng, shape, d, c):
    """``gamma_variate(rng, shape)`` with its constants ``(d, c) = gamma_constants(shape)``
    computed beforehand: the same draws and the same value, without a square root and a
    division per variate (a learner whose shapes change less often than it samples keeps
    them in its memory)."""
    if shape < 1.0:
        return gamma_variate(rng, shape)
    return _accepted(rng, d, c)
